"""Sensory feedback in the exported firmware (the phase model, float).

A gait's feedback terms (:mod:`cpgjax.feedback`) read *sensor channels*: one channel
per (sensor, source name) the gaits use, e.g. ``contact/foot_lf`` or ``imu/roll``,
in the units cpgjax's sensors give (:data:`UNITS`). Each term reads a signed sum of
channels (its ``source`` list, ``-name`` subtracts), as :mod:`cpgjax.sensors` sums
its readings. Before each ``cpg_step`` the sketch writes the channels into
``cpg.sensor`` with ``cpg_read_sensors`` (generated from the wiring: an analog pin
``(analogRead - zero) * scale``, or a digital pin ``high`` / ``low``); the user edits
that function for other sensors. The update then adds each term's rate exactly as
:func:`cpgjax.feedback.increment` does.

Also here: the wiring file (``--sensors``), the tables in ``cpg_gaits.h``, the check's
recorded sensor table and the JAX reference that is fed the same channels each step.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import tomllib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from cpgjax import feedback
from cpgjax.errors import ExportError, short_repr
from cpgjax.export import _c

UNITS = {"contact": "N", "joint": "rad", "imu": "rad", "light": "1 (dimensionless)"}
TERM_CODES = {"tegotae": 0, "frequency": 1, "amplitude": 2, "offset": 3}
# Default scale of an analog channel (reading = (analogRead - zero) * scale): guesses
# until someone calibrates a sensor, each giving a plausible full range over 0..1023:
# a foot force sensor of 1 N (the hexapod weighs 0.46 N), a 300-degree potentiometer
# centred at mid-scale, a tilt of +-90 degrees centred, a light sensor 0..1.
DEFAULT_ANALOG = {
    "contact": (0.0, 1.0 / 1023),
    "joint": (511.5, math.radians(300.0) / 1023),
    "imu": (511.5, math.pi / 1023),
    "light": (0.0, 1.0 / 1023),
}
ANALOG_PINS = {f"A{k}": 14 + k for k in range(6)}  # the ATmega328P's A0..A5 (A6, A7 exist on TQFP boards only)
DIGITAL_PINS = range(2, 20)  # 0 and 1 are the serial port
MAX_CHANNELS = 16
MAX_TERMS = 255
# Rows of the recorded sensor table in the check firmware's flash: at most this many bytes.
CHECK_TABLE_BYTES = 12 * 1024
_KEYS = ("pin", "zero", "scale", "high", "low", "pullup")


@dataclasses.dataclass(frozen=True)
class Wiring:
    """Where one sensor channel comes from on the board.

    Attributes:
      sensor, name: the channel (a :data:`cpgjax.feedback.SENSORS` kind and a source name).
      pin: Arduino pin number (A0..A5 are 14..19).
      analog: True: ``(analogRead(pin) - zero) * scale``; False: ``digitalRead(pin)``
        gives ``high`` or ``low``.
      pullup: a digital pin's internal pull-up (a switch to ground).
    """

    sensor: str
    name: str
    pin: int
    analog: bool = True
    zero: float = 0.0
    scale: float = 1.0 / 1023
    high: float = 1.0
    low: float = 0.0
    pullup: bool = False

    @property
    def channel(self) -> str:
        return f"{self.sensor}/{self.name}"

    def pin_name(self) -> str:
        return f"A{self.pin - 14}" if self.analog else str(self.pin)

    def reading(self, value) -> np.ndarray:
        """What cpg_read_sensors stores for an analogRead count or a digital level."""
        v = np.asarray(value, np.float64)
        return (v - self.zero) * self.scale if self.analog else np.where(v != 0, self.high, self.low)


def has_feedback(configs) -> bool:
    return any(getattr(c.params, "feedback", None) is not None for c in configs)


def channels(configs) -> list[tuple[str, str]]:
    """(sensor, source name) of every channel the gaits read, in order of first use."""
    specs = [s for cfg in configs if getattr(cfg.params, "feedback", None) is not None for s in cfg.params.feedback.specs]
    return feedback.channels(specs)


def _weights(spec, chans) -> np.ndarray:
    """Signed count of each channel in the spec's source list: reading = weights @ channels."""
    w = np.zeros(len(chans))
    for name, sign in spec.sources():
        w[chans.index((spec.sensor, name))] += sign
    return w


def terms(cfg, chans) -> list[tuple[int, str, np.ndarray, float]]:
    """(target, term, channel weights, gain) of one gait's non-zero terms: a zero gain
    adds exactly zero (cpgjax.feedback), so the board skips it."""
    fb = getattr(cfg.params, "feedback", None)
    if fb is None:
        return []
    gains = np.asarray(fb.gain, float)
    return [(s.target, s.term, _weights(s, chans), float(g)) for s, g in zip(fb.specs, gains) if g != 0.0]


def check(configs, names, mode: str) -> None:
    """What the firmware's feedback can run; ExportError otherwise (nothing written)."""
    if not has_feedback(configs):
        return
    chans = channels(configs)
    if mode == "fixed":
        for cfg, nm in zip(configs, names):
            for _, term, _, k in fixed_terms(cfg, chans):
                if not abs(k) < 3e38:
                    raise ExportError(f"gait '{nm}': a {term} feedback gain does not fit the fixed-point update's float")
    if len(chans) > MAX_CHANNELS:
        raise ExportError(f"the gaits read {len(chans)} sensor channels; the firmware takes at most {MAX_CHANNELS}")
    if sum(len(terms(c, chans)) for c in configs) > MAX_TERMS:
        raise ExportError(f"more than {MAX_TERMS} feedback terms over all gaits: the firmware indexes them with uint8_t")
    for cfg, nm in zip(configs, names):
        for _, _, w, _ in terms(cfg, chans):
            if np.any(np.abs(w) > 127):
                raise ExportError(f"gait '{nm}': a feedback source is listed more than 127 times")
    _enum_names(chans)


def _enum_names(chans) -> list[str]:
    names = [re.sub(r"[^A-Za-z0-9_]", "_", f"{s}_{n}").upper() for s, n in chans]
    for (s, n), c in zip(chans, names):
        if names.count(c) > 1:
            raise ExportError(f"sensor channels give the same C name CPG_SENSOR_{c} (one is {s} '{n}'): rename a source")
    return names


# --------------------------------------------------------------------------- wiring


def default_wiring(chans, taken: Sequence[int] = ()) -> list[Wiring]:
    """Channel k on the k-th free analog pin (A0, A1, ...), with :data:`DEFAULT_ANALOG`'s scale."""
    free = [p for p in ANALOG_PINS.values() if p not in set(taken)]
    if len(chans) > len(free):
        raise ExportError(f"{len(chans)} sensor channels and {len(free)} free analog pins: give their pins in a --sensors file")
    return [Wiring(s, n, free[k], True, *DEFAULT_ANALOG[s]) for k, (s, n) in enumerate(chans)]


def _number(v, what: str, source: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ExportError(f"{source}: '{what}' must be a finite number, got {short_repr(v)}")
    return float(v)


def load_wiring(path: str | Path, chans, taken: Sequence[int] = ()) -> list[Wiring]:
    """The ``--sensors`` TOML file: one table per channel, ``[contact.foot_lf]``,
    ``[imu.roll]``, with ``pin = "A0"`` (analog: ``zero``, ``scale``) or ``pin = 4``
    (digital: ``high``, ``low``, ``pullup``). Channels it omits take the defaults."""
    source = str(path)
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as err:
        raise ExportError(f"{source}: cannot read ({err.strerror})") from None
    except tomllib.TOMLDecodeError as err:
        raise ExportError(f"{source}: not valid TOML ({err})") from None
    return wiring_from_dict(data, chans, taken, source)


def wiring_from_dict(data: dict, chans, taken: Sequence[int] = (), source: str = "sensors") -> list[Wiring]:
    given: dict[tuple[str, str], Wiring] = {}
    for sensor, table in data.items():
        if not isinstance(table, dict):
            raise ExportError(f"{source}: '{sensor}' must be a table of channels ([{sensor}.NAME])")
        for name, keys in table.items():
            what = f"{sensor}.{name}"
            if (sensor, name) not in chans:
                have = ", ".join(f"{s}.{n}" for s, n in chans)
                raise ExportError(f"{source}: '{what}' is not a sensor channel of these gaits (they read {have})")
            if not isinstance(keys, dict):
                raise ExportError(f"{source}: '{what}' must be a table with keys {', '.join(_KEYS)}")
            for k in keys:
                if k not in _KEYS:
                    raise ExportError(f"{source}: unknown key '{what}.{k}' (allowed: {', '.join(_KEYS)})")
            if "pin" not in keys:
                raise ExportError(f"{source}: '{what}' needs a 'pin' (\"A0\"..\"A5\" analog, 2..19 digital)")
            pin = keys["pin"]
            if isinstance(pin, str) and pin in ANALOG_PINS:
                bad = [k for k in ("high", "low", "pullup") if k in keys]
                if bad:
                    raise ExportError(f"{source}: '{what}.{bad[0]}' is for a digital pin; {pin} is read with analogRead")
                zero0, scale0 = DEFAULT_ANALOG[sensor]
                zero = _number(keys.get("zero", zero0), f"{what}.zero", source)
                scale = _number(keys.get("scale", scale0), f"{what}.scale", source)
                w = Wiring(sensor, name, ANALOG_PINS[pin], True, zero, scale)
            elif isinstance(pin, int) and not isinstance(pin, bool) and pin in DIGITAL_PINS:
                bad = [k for k in ("zero", "scale") if k in keys]
                if bad:
                    raise ExportError(f"{source}: '{what}.{bad[0]}' is for an analog pin; pin {pin} is read with digitalRead")
                pullup = keys.get("pullup", False)
                if not isinstance(pullup, bool):
                    raise ExportError(f"{source}: '{what}.pullup' must be true or false, got {short_repr(pullup)}")
                w = Wiring(sensor, name, pin, False, high=_number(keys.get("high", 1.0), f"{what}.high", source),
                           low=_number(keys.get("low", 0.0), f"{what}.low", source), pullup=pullup)
            else:
                raise ExportError(f"{source}: '{what}.pin' must be \"A0\"..\"A5\" (analog) or 2..19 (digital), got {short_repr(pin)}")
            given[(sensor, name)] = w
    rest = [c for c in chans if c not in given]
    used = list(taken) + [w.pin for w in given.values()]
    defaults = dict(zip(rest, default_wiring(rest, used))) if rest else {}
    out = [given.get(c) or defaults[c] for c in chans]
    check_pins(out, taken)
    return out


def check_pins(wiring: Sequence[Wiring], taken: Sequence[int]) -> None:
    """No pin twice, none a servo's."""
    seen: dict[int, str] = {}
    for w in wiring:
        if w.pin in taken:
            raise ExportError(f"sensor {w.channel}: pin {w.pin_name()} drives a servo")
        if w.pin in seen:
            raise ExportError(f"sensors {seen[w.pin]} and {w.channel} both read pin {w.pin_name()}")
        seen[w.pin] = w.channel


def wiring_dict(w: Wiring) -> dict:
    return dataclasses.asdict(w)


# --------------------------------------------------------------------------- C


def fixed_terms(cfg, chans) -> list[tuple[int, str, np.ndarray, float]]:
    """:func:`terms` with each gain times the fixed-point state's change per step per
    unit of rate: phase units (T 2^32 / 2 pi per rad/s) for tegotae and frequency,
    Q26 dr, dx (stored as T * rate) for amplitude and offset: (T a)^2 / 4 * 2^26."""
    from cpgjax.export.fixed import PHASE_UNIT, Q_STATE

    T = float(cfg.T)
    unit = {"tegotae": T * PHASE_UNIT, "frequency": T * PHASE_UNIT,
            "amplitude": (T * float(cfg.params.a_r)) ** 2 / 4 * 2.0**Q_STATE,
            "offset": (T * float(cfg.params.a_x)) ** 2 / 4 * 2.0**Q_STATE}
    return [(t, term, w, g * unit[term]) for t, term, w, g in terms(cfg, chans)]


def header_types(configs, mode: str = "float") -> str:
    """Defines and the term type for cpg_gaits.h (every export: 0 sensors open loop)."""
    chans = channels(configs)
    if not chans:
        return "#define CPG_N_SENSORS 0 /* open loop: no feedback terms */\n#define CPG_N_FEEDBACK 0"
    n_terms = sum(len(terms(c, chans)) for c in configs)
    enum = _c.comment(", ".join(f"{s} {n} ({UNITS[s]})" for s, n in chans))
    items = ",\n".join(f"    CPG_SENSOR_{e} = {k}" for k, e in enumerate(_enum_names(chans)))
    gain = ("gain x the state's change per step per unit of rate (fixed point: phase units, Q26 T dr, T dx)"
            if mode == "fixed" else "rad/s per unit of reading (amplitude, offset: rad per unit)")
    return f"""/* Sensory feedback (cpgjax.feedback; docs/firmware.md "Feedback"): the sketch writes
 * CPG_N_SENSORS readings to cpg.sensor before each cpg_step, in cpgjax's units:
 * {enum}.
 * Each term of the running gait reads reading = sum w[ch] * sensor[ch] and adds to its
 * target oscillator, s = gain * reading: tegotae dphi += s cos(phi), frequency
 * dphi += s, amplitude ddr += a_r^2/4 s, offset ddx += a_x^2/4 s. */
#define CPG_N_SENSORS {len(chans)}
#define CPG_N_FEEDBACK {n_terms}
#define CPG_N_FEEDBACK_ALLOC {max(n_terms, 1)}
enum {{
{items}
}};
#define CPG_FB_TEGOTAE {TERM_CODES['tegotae']}
#define CPG_FB_FREQUENCY {TERM_CODES['frequency']}
#define CPG_FB_AMPLITUDE {TERM_CODES['amplitude']}
#define CPG_FB_OFFSET {TERM_CODES['offset']}
typedef struct {{
    uint8_t target;            /* the oscillator it acts on */
    uint8_t term;              /* CPG_FB_TEGOTAE, _FREQUENCY, _AMPLITUDE, _OFFSET */
    int8_t w[CPG_N_SENSORS];   /* how often each channel is in its source (-: subtracted) */
    float gain;                /* {gain} */
}} cpg_fb_term_t;"""


def header_data(configs, names, mode: str = "float") -> str:
    """The terms of every gait (``cpg_fb_row[g]`` .. ``cpg_fb_row[g + 1] - 1``), for the
    CPG_GAITS_DATA section; empty open loop."""
    chans = channels(configs)
    if not chans:
        return ""
    rows, lines = [0], []
    for cfg, name in zip(configs, names):
        for target, term, w, gain in (fixed_terms if mode == "fixed" else terms)(cfg, chans):
            ws = ", ".join(str(int(v)) for v in w)
            lines.append(f"    /* CPG_GAIT_{name.upper()}: {term} on {cfg.joints[target]} */ "
                         f"{{ {target}, CPG_FB_{term.upper()}, {{ {ws} }}, {_c.float32(gain)} }}")
        rows.append(len(lines))
    if not lines:
        lines = ["    { 0, 0, { " + ", ".join("0" for _ in chans) + " }, 0.0f }"]  # C has no empty arrays; no row reaches it
    return ("\n\n/* Feedback terms, each gait's in its params file's order. */\n"
            f"static const uint8_t cpg_fb_row[CPG_N_GAITS + 1] CPG_ROM = {_c.array(rows, str, per_line=32)};\n"
            "static const cpg_fb_term_t cpg_fb_terms[CPG_N_FEEDBACK_ALLOC] CPG_ROM = {\n" + ",\n".join(lines) + "\n};\n"
            + _INPUT_C)


# One term's input, for the float and the fixed-point update alike (both read it in float).
_INPUT_C = """
/* A term's input: its gain times the signed sum of the channels in its source. */
static float cpg_fb_input(const cpg_fb_term_t *t, const float *sensor)
{
    float s = 0.0f;
    uint8_t ch;
    for (ch = 0; ch < CPG_N_SENSORS; ch++) {
        const int8_t w = (int8_t)CPG_ROM_BYTE(&t->w[ch]);
        if (w != 0)
            s += (float)w * sensor[ch];
    }
    return CPG_ROM_FLOAT(&t->gain) * s;
}"""


def sketch_block(wiring: Sequence[Wiring]) -> str:
    """cpg_sensors_begin and cpg_read_sensors for the sketch, from the wiring; empty open loop."""
    if not wiring:
        return ""
    enum = _enum_names([(w.sensor, w.name) for w in wiring])
    begin, read = [], []
    for w, e in zip(wiring, enum):
        unit = UNITS[w.sensor].split(" ")[0]
        if w.analog:
            read.append(f"    s[CPG_SENSOR_{e}] = ((float)analogRead({w.pin_name()}) - {_c.float32(w.zero)}) * "
                        f"{_c.float32(w.scale)}; /* {unit} */")
        else:
            begin.append(f"    pinMode({w.pin}, {'INPUT_PULLUP' if w.pullup else 'INPUT'});")
            read.append(f"    s[CPG_SENSOR_{e}] = digitalRead({w.pin}) == HIGH ? {_c.float32(w.high)} : "
                        f"{_c.float32(w.low)}; /* {unit} */")
    return ("\n/* The feedback's sensors, in cpgjax's units (contact N, joint and imu rad, light 0..1;\n"
            " * cpg_gaits.h lists the channels). As exported (`cpgjax export --sensors`): analog\n"
            " * (analogRead - zero) * scale, digital high or low. Replace the body for other sensors\n"
            " * (an I2C IMU, a load cell); about 0.11 ms per analogRead. */\n"
            "static void cpg_sensors_begin()\n{\n" + "\n".join(begin) + ("\n" if begin else "") + "}\n\n"
            "static void cpg_read_sensors(float *s)\n{\n" + "\n".join(read) + "\n}\n")


# --------------------------------------------------------------------------- the check


def synthetic_trace(chans, rows: int, T: float) -> np.ndarray:
    """A recorded-looking sensor sequence (rows, channels), float32: each channel a
    sinusoid near the gaits' frequencies in its sensor's range (contact: a half-wave
    of 0.3 N like a foot's load in stance; joint 0.3 rad; imu 0.1 rad; light 0.5 +- 0.4)."""
    t = np.arange(rows) * T
    cols = []
    for k, (sensor, _) in enumerate(chans):
        wave = np.sin(2 * np.pi * (0.9 + 0.37 * k) * t + 0.7 * k)
        cols.append({"contact": 0.3 * np.maximum(wave, 0.0), "joint": 0.3 * wave, "imu": 0.1 * wave,
                     "light": 0.5 + 0.4 * wave}[sensor])
    return np.stack(cols, axis=1).astype(np.float32) if cols else np.zeros((rows, 0), np.float32)


def check_rows(n_channels: int, steps: int) -> int:
    """Rows of the recorded table the check firmware holds (it repeats them)."""
    return max(1, min(steps, CHECK_TABLE_BYTES // (4 * max(n_channels, 1))))


def check_table(trace: np.ndarray) -> str:
    """The recorded sensor table for the check firmware (check_plan.h): row k % rows feeds step k."""
    trace = np.asarray(trace, np.float32)
    body = ",\n".join("    " + _c.array(row, _c.float32, per_line=10**6) for row in trace)
    return (f"#define CHECK_SENSOR_ROWS {len(trace)}U\n"
            f"static const float check_sensor[CHECK_SENSOR_ROWS][CPG_N_SENSORS] CPG_ROM = {{\n{body}\n}};\n")


def validate_trace(trace, chans) -> np.ndarray:
    t = np.asarray(trace, np.float64)
    if t.ndim != 2 or t.shape[1] != len(chans) or len(t) < 1:
        raise ExportError(f"the sensor trace must be (rows, {len(chans)}) readings, one column per channel "
                          f"({', '.join(f'{s}/{n}' for s, n in chans)}), got shape {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.abs(t) > 3e38):
        raise ExportError("the sensor trace holds a non-finite number or one beyond float")
    return t.astype(np.float32)


@functools.cache
def _scan():
    import jax

    from cpgjax import network

    def run(params, init, dt, readings):
        def body(state, r):
            new = network.step(params, state, dt, readings=r)
            return new, network.output(new)

        return jax.lax.scan(body, init, readings)

    return jax.jit(run)


def reference(configs, runs, trace: np.ndarray) -> list[np.ndarray]:
    """float64 theta (steps + 1, N) of every run of the check's plan, the JAX step fed
    row ``k % rows`` of ``trace`` at the plan's k-th step (open loop in the sensors:
    the recorded channels, summed per term as the firmware does)."""
    import jax
    import jax.numpy as jnp

    from cpgjax import network

    chans = channels(configs)
    trace = np.asarray(trace, np.float32).astype(np.float64)
    k, out = 0, []
    with jax.enable_x64(True):
        for run in runs:
            segs = [(run["gaits"][0], run["steps"])] if run["kind"] == "gait" else [(g, run["segment"]) for g in run["gaits"]]
            first = configs[segs[0][0]]
            state = jax.tree.map(lambda a: jnp.asarray(a, jnp.float64), first.init)
            thetas = [np.asarray(network.output(state))[None]]
            for g, n in segs:
                cfg = configs[g]
                fb = getattr(cfg.params, "feedback", None)
                w = np.stack([_weights(s, chans) for s in fb.specs]) if fb is not None else np.zeros((0, len(chans)))
                readings = trace[(k + np.arange(n)) % len(trace)] @ w.T
                k += n
                params = jax.tree.map(lambda a: jnp.asarray(a, jnp.float64), cfg.params)
                state, theta = _scan()(params, state, cfg.T, jnp.asarray(readings))
                thetas.append(np.asarray(theta))
            out.append(np.concatenate(thetas))
    return out


# --------------------------------------------------------------------------- export's gates


# Cycles on the ATmega328P (avr-gcc 5.4 -Os), rounded up from simavr
# (benchmarks/feedback_firmware.py: one term of each kind on the hexapod cost 2,000-4,000
# over the open loop's 18,189, five terms on six channels 12,059): the scratch reset and
# row lookup, per term its channel sum and rate; a Tegotae term adds a cosf, an offset
# term the x update the open loop skips at rest.
COST = {"base": 1500, "per_term": 700, "per_channel": 250, "tegotae": 2000, "offset": 1500}


def estimate_cycles(cfg, configs) -> int:
    """Cycles the feedback adds to one update of gait ``cfg`` (0 open loop)."""
    chans = channels(configs)
    if not chans:
        return 0
    ts = terms(cfg, chans)
    return (COST["base"] + sum(COST["per_term"] + COST["per_channel"] * len(chans) for _ in ts)
            + COST["tegotae"] * sum(t[1] == "tegotae" for t in ts) + COST["offset"] * any(t[1] == "offset" for t in ts))


def estimate_ram(configs) -> int:
    """cpg_t's sensor readings and the three rate scratch arrays."""
    chans = channels(configs)
    return 4 * len(chans) + 12 * configs[0].n if chans else 0


def estimate_flash(configs) -> int:
    """Bytes of the term table and its row index (cpg_fb_terms, cpg_fb_row)."""
    chans = channels(configs)
    if not chans:
        return 0
    return len(configs) + 1 + (6 + len(chans)) * max(1, sum(len(terms(c, chans)) for c in configs))


def wiring(configs, sensors, taken: Sequence[int]) -> list[Wiring]:
    """The wiring of the gaits' channels from ``export(sensors=...)``; [] open loop."""
    chans = channels(configs)
    if not chans:
        if sensors is not None:
            raise ExportError("sensors were given but no gait has feedback terms to read them")
        return []
    if sensors is None:
        out = default_wiring(chans, taken)
    elif isinstance(sensors, (str, Path)):
        return load_wiring(sensors, chans, taken)
    elif isinstance(sensors, dict):
        return wiring_from_dict(sensors, chans, taken)
    else:
        out = list(sensors)
        if [(w.sensor, w.name) for w in out] != chans:
            raise ExportError(f"the sensor wiring must list the channels {', '.join(f'{s}/{n}' for s, n in chans)} in this order")
    check_pins(out, taken)
    return out


def manifest_wiring(manifest: dict) -> list[Wiring]:
    """The wiring an export's manifest records ([] open loop)."""
    try:
        return [Wiring(**w) for w in manifest.get("sensors", [])]
    except TypeError:
        raise ExportError("the export's manifest has a malformed 'sensors' list") from None


def write_trace(path: str | Path, chans, readings) -> None:
    """A sensor trace as :func:`load_trace` reads it: a header naming the channels
    (``contact/foot_lf,...``), then one row per CPG step in cpgjax's units (:data:`UNITS`),
    9 significant digits so that float32 readings read back exactly."""
    from cpgjax._io import atomic_write_text

    r = np.asarray(readings, np.float32)
    if r.ndim != 2 or r.shape[1] != len(chans):
        raise ExportError(f"a sensor trace must be (rows, {len(chans)}) readings, got shape {r.shape}")
    head = ",".join(f"{s}/{n}" for s, n in chans)
    atomic_write_text(Path(path), head + "\n" + "".join(",".join(f"{v:.9g}" for v in row) + "\n" for row in r))


def load_trace(path: str | Path) -> tuple[np.ndarray, list[str] | None]:
    """A recorded sensor trace: ``.npy`` (rows, channels), or CSV with one column per
    channel (an optional first line naming them, ``contact/foot_lf,...``). Returns the
    readings and the header's names (None without one)."""
    path = Path(path)
    try:
        if path.suffix == ".npy":
            return np.load(path, allow_pickle=False), None
        lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    except (OSError, ValueError) as err:
        raise ExportError(f"{path}: cannot read a sensor trace ({err})") from None
    names = None
    if lines and re.search(r"[A-Za-z_]", lines[0].split(",")[0].lstrip("+-").replace("e", "").replace("E", "")):
        names, lines = [c.strip() for c in lines[0].split(",")], lines[1:]
    try:
        return np.array([[float(v) for v in ln.split(",")] for ln in lines]), names
    except ValueError as err:
        raise ExportError(f"{path}: a sensor trace must be comma-separated numbers ({err})") from None
