"""Which servo each actuator is, and how a joint angle becomes its pulse.

Two facts meet here, from two places:

* the robot registry (cpgjax/robots/, the simulator's map): the joint angle the
  simulator commands, ``q = clip(sign * theta + offset, lo, hi)`` with ``[lo, hi]``
  the MJCF joint range intersected with the ctrlrange and the map's clamp
  (:func:`cpgjax.robots.resolve`, the function the simulator uses);
* the servo's mounting on this robot (an optional small TOML file, ``--servos``):
  its pin, its direction against the MJCF joint's positive sense, its centre trim,
  its scale and its safe pulse range:
  ``us = clip(round(center_us + direction * us_per_rad * q), min_us, max_us)``.

The firmware evaluates both per servo (cpg_servo_us). Reads MuJoCo's C model for
the joint ranges, never MJX.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Sequence
from pathlib import Path

from cpgjax.errors import ExportError, short_repr

NOMINAL_CENTER_US = 1500
DEFAULT_PINS = (9, 10, 11, 3, 5, 6, 12, 13)  # Uno pins, the first three the seed's
SERVO_PIN_RANGE = range(2, 20)  # ATmega328P Arduino pins: 0 and 1 are the serial port
MIN_PULSE_US = 100  # the Timer1 driver needs 16 us between edges; servos take 500 or more
MAX_SERVOS = 8  # pulses one after another on Timer1: 8 x 2.4 ms fit one 20 ms frame


@dataclasses.dataclass(frozen=True)
class Mounting:
    """How one servo sits on the robot (the ``--servos`` file's defaults are these).

    Attributes:
      pin: Arduino pin (None: the next default pin, 9, 10, 11, ...).
      direction: +1 if the pulse grows as the MJCF joint angle grows, -1 if the servo
        is mounted the other way round.
      trim_us: added to the nominal 1500 us centre: the pulse at joint angle 0.
      us_per_rad: the servo's scale (SG90-class: about 2000 us per pi rad).
      min_us, max_us: the pulses the servo takes without hitting its end stops.
    """

    pin: int | None = None
    direction: int = 1
    trim_us: int = 0
    us_per_rad: float = 2000.0 / math.pi
    min_us: int = 544
    max_us: int = 2400

    @property
    def center_us(self) -> int:
        return NOMINAL_CENTER_US + self.trim_us


@dataclasses.dataclass(frozen=True)
class Servo:
    """One servo as the firmware drives it.

    ``q = clip(sign * theta[oscillator] + offset, lo, hi)`` (rad, the simulator's
    actuator control), then ``us = clip(round(center_us + direction * us_per_rad * q),
    min_us, max_us)``.

    Attributes:
      name: the actuator's name (``CPG_SERVO_<NAME>`` in the header).
      oscillator: index of the oscillator that drives it.
      pin: Arduino pin.
      sign, offset, lo, hi: the registry's map, resolved (rad).
      direction, center_us, us_per_rad, min_us, max_us: the mounting.
    """

    name: str
    oscillator: int
    pin: int
    sign: float = 1.0
    offset: float = 0.0
    lo: float = -1.4  # rad: 1500 -+ 891 us, inside the default pulse range
    hi: float = 1.4
    direction: int = 1
    center_us: int = NOMINAL_CENTER_US
    us_per_rad: float = 2000.0 / math.pi
    min_us: int = 544
    max_us: int = 2400

    def pulse_us(self, q: float) -> float:
        """The pulse for joint angle ``q`` before rounding and the pulse clamp."""
        return self.center_us + self.direction * self.us_per_rad * q

    def angle(self, us):
        """The joint angle a pulse commands (the inverse of :meth:`pulse_us`), rad."""
        return self.direction * (us - self.center_us) / self.us_per_rad


# --------------------------------------------------------------------------- the file

_INT_KEYS = ("pin", "direction", "trim_us", "min_us", "max_us")
_SERVO_KEYS = frozenset(f.name for f in dataclasses.fields(Mounting))
_DEFAULT_KEYS = _SERVO_KEYS - {"pin"}


def _number(value, where: str, key: str, integer: bool):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        kind = "an integer" if integer else "a number"
        raise ExportError(f"{where}: '{key}' must be {kind}, got {short_repr(value)}")
    if not math.isfinite(value):
        raise ExportError(f"{where}: '{key}' must be finite, got {value}")
    if integer and not isinstance(value, int):
        raise ExportError(f"{where}: '{key}' must be an integer, got {value!r}")
    return value


def _mounting(table: dict, base: Mounting, where: str, allowed: frozenset) -> Mounting:
    values = {}
    for key, value in table.items():
        if key not in allowed:
            raise ExportError(f"{where}: unknown key '{key}' (allowed: {', '.join(sorted(allowed))})")
        values[key] = _number(value, where, key, key in _INT_KEYS)
    m = dataclasses.replace(base, **values)
    if m.direction not in (-1, 1):
        raise ExportError(f"{where}: 'direction' must be 1 or -1, got {m.direction}")
    if not 0 < m.us_per_rad < 4000:
        raise ExportError(f"{where}: 'us_per_rad' = {m.us_per_rad:g} must be in (0, 4000)")
    if not MIN_PULSE_US <= m.min_us < m.max_us < 10000:
        raise ExportError(f"{where}: the pulse range must satisfy {MIN_PULSE_US} <= min_us < max_us < 10000, got {m.min_us}..{m.max_us}")
    if m.pin is not None and m.pin not in SERVO_PIN_RANGE:
        raise ExportError(f"{where}: pin {m.pin} is not an Arduino pin from 2 to 19 (0 and 1 are the serial port)")
    return m


def parse_mounting(text: str, actuators: Sequence[str], source: str = "servos file") -> dict[str, Mounting]:
    """A ``--servos`` TOML file: top-level keys are defaults for every servo, and one
    table per actuator (named as in the robot registry) overrides them.

    Raises:
      ExportError: not TOML, an unknown key or actuator, a wrong type, a non-finite
        number, a direction other than +-1, a bad pin or pulse range. One line each.
    """
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ExportError(f"{source}: not valid TOML ({err})") from None
    defaults = {k: v for k, v in raw.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in raw.items() if isinstance(v, dict)}
    for name in tables:
        if name not in actuators:
            raise ExportError(f"{source}: unknown joint '{name}' (the robot's servos are {', '.join(actuators)})")
    base = _mounting(defaults, Mounting(), source, _DEFAULT_KEYS)
    out = {name: _mounting(tables.get(name, {}), base, f"{source} [{name}]", _SERVO_KEYS) for name in actuators}
    named = [n for n, m in out.items() if m.pin is not None]
    if named and len(named) != len(out):
        missing = next(n for n, m in out.items() if m.pin is None)
        raise ExportError(f"{source}: servo '{missing}' has no pin; give every servo a pin, or none for pins {', '.join(map(str, DEFAULT_PINS[:len(out)]))} in the robot's order")
    return out


def load_mounting(path, actuators: Sequence[str]) -> dict[str, Mounting]:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ExportError(f"{path}: cannot read the servos file ({err.strerror})") from None
    except UnicodeDecodeError:
        raise ExportError(f"{path}: not a text file") from None
    return parse_mounting(text, actuators, str(path))


# --------------------------------------------------------------------------- servos


def _with_pins(mountings: Sequence[Mounting]) -> list[Mounting]:
    return [m if m.pin is not None else dataclasses.replace(m, pin=DEFAULT_PINS[k]) for k, m in enumerate(mountings)]


def _servo(name: str, oscillator: int, m: Mounting, sign: float, offset: float, lo: float, hi: float) -> Servo:
    return Servo(name=name, oscillator=oscillator, pin=m.pin, sign=sign, offset=offset, lo=lo, hi=hi,
                 direction=m.direction, center_us=m.center_us, us_per_rad=m.us_per_rad, min_us=m.min_us, max_us=m.max_us)


def robot_servos(robot, joints: Sequence[str], mounting: dict[str, Mounting] | None = None) -> list[Servo]:
    """One servo per actuator of a registry robot, with the simulator's sign, offset
    and clamp (resolved against the robot's MJCF) and the mounting (default: pins 9,
    10, 11, ..., direction +1, no trim).

    Args:
      robot: a :class:`cpgjax.robots.Robot`.
      joints: the params file's oscillator names (must be the robot's).
      mounting: from :func:`load_mounting`, keyed by actuator name.
    """
    from cpgjax import robots

    for jm in robot.joints:
        if not jm.single:
            raise ExportError(f"robot '{robot.name}': actuator '{jm.actuator}' is driven by {jm.describe()}; the firmware "
                              "drives each servo from one oscillator's output (export supports one-oscillator maps only)")
    actuators = [jm.actuator for jm in robot.joints]
    mounting = mounting or {}
    ranges = robots.resolve_robot(robot)
    mounts = _with_pins([mounting.get(a, Mounting()) for a in actuators])
    out = []
    for jm, r, m in zip(robot.joints, ranges, mounts):
        if jm.oscillator not in joints:
            raise ExportError(f"robot '{robot.name}': oscillator '{jm.oscillator}' of actuator '{jm.actuator}' is not in the params joints {list(joints)}")
        if not (math.isfinite(r.lo) and math.isfinite(r.hi)):
            raise ExportError(f"robot '{robot.name}': actuator '{jm.actuator}' has no finite range (joint range, ctrlrange or the registry's clamp); the firmware needs one")
        out.append(_servo(jm.actuator, list(joints).index(jm.oscillator), m, float(jm.sign), float(jm.offset), r.lo, r.hi))
    return out


def plain_servos(joints: Sequence[str], pins: Sequence[int] | None = None, mounting: Mounting = Mounting()) -> list[Servo]:
    """Without a robot: oscillator k drives servo k with sign +1 and no offset, and
    the joint clamp is what the pulse range allows (so only the pulse clamp acts,
    as before there was a registry). ``pins``: one per servo (default 9, 10, 11 for
    the first three oscillators)."""
    pins = list(pins) if pins is not None else list(DEFAULT_PINS[: min(len(joints), 3)])
    if len(pins) > min(len(joints), MAX_SERVOS):
        raise ExportError(f"{len(pins)} servo pins for {len(joints)} oscillators (at most {min(len(joints), MAX_SERVOS)})")
    out = []
    for k, pin in enumerate(pins):
        m = dataclasses.replace(mounting, pin=pin)
        ends = sorted(m.direction * (u - m.center_us) / m.us_per_rad for u in (m.min_us, m.max_us))
        out.append(_servo(joints[k], k, m, 1.0, 0.0, ends[0], ends[1]))
    return out


def check_servos(servos: Sequence[Servo], n: int, fixed_point: bool) -> list[Servo]:
    """What the firmware can hold, and a joint range the servo can reach: the pulses
    at both ends of ``[lo, hi]`` must lie in the servo's safe range, so that the
    pulse clamp never changes what the simulator would command."""
    servos = list(servos)
    if len(servos) > MAX_SERVOS:
        raise ExportError(f"{len(servos)} servos (at most {MAX_SERVOS} fit one 20 ms frame)")
    pins = [s.pin for s in servos]
    for s in servos:
        where = f"servo '{s.name}'"
        if isinstance(s.pin, bool) or not isinstance(s.pin, int) or s.pin not in SERVO_PIN_RANGE:
            raise ExportError(f"{where}: pin {s.pin!r} is not an Arduino pin from 2 to 19 (0 and 1 are the serial port)")
        if pins.count(s.pin) > 1:
            raise ExportError(f"servo pins {pins} name pin {s.pin} twice")
        if not 0 <= s.oscillator < n:
            raise ExportError(f"{where}: oscillator {s.oscillator} is not one of the network's {n}")
        if s.sign not in (-1.0, 1.0):
            raise ExportError(f"{where}: sign must be +1 or -1, got {s.sign!r}")
        if s.direction not in (-1, 1):
            raise ExportError(f"{where}: direction must be +1 or -1, got {s.direction!r}")
        numbers = {"offset": s.offset, "lo": s.lo, "hi": s.hi, "us_per_rad": s.us_per_rad}
        for key, v in numbers.items():
            if not math.isfinite(v):
                raise ExportError(f"{where}: {key} = {v} is not finite")
        if not s.lo <= s.hi:
            raise ExportError(f"{where}: joint clamp [{s.lo:g}, {s.hi:g}] rad is empty")
        if not 0 < s.us_per_rad < 4000:
            raise ExportError(f"{where}: us_per_rad = {s.us_per_rad:g} must be in (0, 4000)")
        if not MIN_PULSE_US <= s.min_us < s.max_us < 10000:
            raise ExportError(f"{where}: the pulse range must satisfy {MIN_PULSE_US} <= min_us < max_us < 10000, got {s.min_us}..{s.max_us}")
        if not s.min_us <= s.center_us <= s.max_us:
            raise ExportError(f"{where}: centre {s.center_us} us (1500 + trim) is outside its safe range {s.min_us}..{s.max_us} us")
        if fixed_point and max(abs(s.lo), abs(s.hi), abs(s.offset)) >= 8.0:
            raise ExportError(f"{where}: fixed point holds joint angles below 8 rad, the clamp is [{s.lo:g}, {s.hi:g}] rad")
        ends = sorted(s.pulse_us(q) for q in (s.lo, s.hi))
        if ends[0] < s.min_us - 0.5 or ends[1] > s.max_us + 0.5:
            raise ExportError(
                f"{where}: its joint range [{s.lo:.4g}, {s.hi:.4g}] rad needs pulses {ends[0]:.0f}..{ends[1]:.0f} us, "
                f"outside its safe range {s.min_us}..{s.max_us} us (check trim_us, us_per_rad, min_us, max_us)"
            )
    return servos


def as_dict(s: Servo) -> dict:
    """For the manifest (what firmware-check rebuilds the pulses from)."""
    return dataclasses.asdict(s)


def from_dict(d: dict) -> Servo:
    return Servo(**d)
