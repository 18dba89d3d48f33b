r"""Sensory feedback: terms of the CPG ODE fed by sensor readings (closed loop).

A network with feedback carries a :class:`Feedback` in ``CPGParams.feedback``: a
tuple of :class:`Spec` (static: which sensor, which oscillator, how it enters) and
one gain per spec (traced: jit, vmap, grad and jobs' ``[[vary]] param = "gain"``
see them like any other parameter). Each CPG step, the simulator reads every spec's
sensor from its ``mjx.Data`` (:mod:`cpgjax.sensors`) into a vector ``s`` of K
numbers, and :func:`increment` turns ``gain * s`` into rates added to the model's
derivative (held over the step, like the drive):

=============  ============================================  =====================================
term           added to the phase model's ODE                 use
=============  ============================================  =====================================
``tegotae``    :math:`\dot\phi_i \mathrel{+}= g\,s\cos\phi_i`  Owaki's Tegotae rule (s: foot force)
``frequency``  :math:`\dot\phi_i \mathrel{+}= g\,s`            omega_i + g s (light, stretch)
``amplitude``  :math:`\ddot r_i \mathrel{+}= a_r^2/4\,g\,s`    R_i + g s (light: Braitenberg)
``offset``     :math:`\ddot x_i \mathrel{+}= a_x^2/4\,g\,s`    X_i + g s (vestibular posture)
=============  ============================================  =====================================

(``amplitude`` and ``offset`` move the target that r and x converge to, exactly as
changing R or X would.) Sensors (:data:`SENSORS`, read by :mod:`cpgjax.sensors`):

* ``contact``: normal force of foot geoms, N (the robot registry's ``feet``);
* ``joint``: measured angle of an actuated oscillator's joint, rad, in set-point
  units (sign and offset of the registry's map undone): stretch feedback;
* ``imu``: ``roll`` or ``pitch`` of the registry's ``imu`` site, rad: vestibular;
* ``light``: intensity at a light-sensor site of the registry, dimensionless.

A spec's ``source`` lists names of its sensor's kind; their readings are summed, a
leading ``-`` subtracts one (``["foot_ml", "-foot_mr"]``: left minus right middle foot).

Open loop is ``feedback = None``: the rollout's program is then exactly what it was
without this module, and gains of 0 give the same numbers bit for bit (every term is
``gain * reading * ...`` added to the derivative). The warm-up (CPG alone, no
physics) runs open loop, as do CPG-only rollouts (:func:`cpgjax.network.simulate`):
there is nothing to sense there.

Adding a sensor: name it in :data:`SENSORS` (with the names its sources may take in
:func:`check_sources`' table in :meth:`cpgjax.robots.Robot.feedback_names`), and give
:mod:`cpgjax.sensors` a reader ``(plant, names, signs) -> (model, data) -> scalar``
in its ``_READERS``. Adding a term: a branch in :func:`increment` (and
:data:`TERMS`). Nothing else changes: params files, jobs and the rollout carry specs
generically.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax.errors import ParamsError
from cpgjax.errors import short_repr as _short

SENSORS = ("contact", "joint", "imu", "light")
TERMS = ("tegotae", "frequency", "amplitude", "offset")
IMU_AXES = ("roll", "pitch")
# A gain past this is a unit mistake (contact forces are newtons, angles radians).
MAX_GAIN = 1e4
_KEYS = ("name", "sensor", "source", "target", "term", "gain")
_REQUIRED = ("sensor", "source", "target", "term", "gain")


@dataclasses.dataclass(frozen=True)
class Spec:
    """One feedback term (static: part of the compiled program's shape).

    Attributes:
      name: unique label (jobs' ``[[vary]] entries`` name it).
      sensor: one of :data:`SENSORS`.
      source: names the sensor reads, summed; ``-name`` subtracts.
      target: index of the oscillator the term acts on.
      term: one of :data:`TERMS`.
    """

    name: str
    sensor: str
    source: tuple[str, ...]
    target: int
    term: str

    def sources(self) -> tuple[tuple[str, float], ...]:
        """(name, sign) pairs of ``source``."""
        return tuple((s[1:].strip(), -1.0) if s.startswith("-") else (s.strip(), 1.0) for s in self.source)


@jax.tree_util.register_pytree_node_class
@dataclasses.dataclass(frozen=True, eq=False)
class Feedback:
    """Feedback terms of a network: static ``specs`` and traced ``gain`` (K,)."""

    specs: tuple[Spec, ...]
    gain: Any

    def tree_flatten(self):
        return (self.gain,), self.specs

    @classmethod
    def tree_unflatten(cls, specs, leaves):
        return cls(specs, leaves[0])

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.specs)


def channels(specs) -> list[tuple[str, str]]:
    """(sensor, source name) of every single sensor the specs read, in order of first
    use: the channels a board reads (cpgjax.export.feedback_c) and a rollout records
    (``rollout(record_sensors=True)``); each spec's reading is a signed sum of them."""
    out: list[tuple[str, str]] = []
    for spec in specs:
        for name, _ in spec.sources():
            if (spec.sensor, name) not in out:
                out.append((spec.sensor, name))
    return out


def increment(fb: Feedback, readings, params, state):
    """The rates the feedback adds to the phase model's derivative: a state of the
    same type as ``state``, zeros where no term acts. ``readings``: (K,), one per spec."""
    s = jnp.asarray(fb.gain) * readings
    n = state.phi.shape[-1]
    zero = jnp.zeros(n, state.phi.dtype)
    dphi = ddr = ddx = zero
    for k, spec in enumerate(fb.specs):  # K is small and static: one scatter each
        i = spec.target
        if spec.term == "tegotae":
            dphi = dphi.at[i].add(s[k] * jnp.cos(state.phi[i]))
        elif spec.term == "frequency":
            dphi = dphi.at[i].add(s[k])
        elif spec.term == "amplitude":
            ddr = ddr.at[i].add(params.a_r * params.a_r / 4 * s[k])
        elif spec.term == "offset":
            ddx = ddx.at[i].add(params.a_x * params.a_x / 4 * s[k])
        else:  # validate() keeps this from happening
            raise ParamsError(f"unknown feedback term '{spec.term}'")
    return state._replace(phi=dphi, r=zero, dr=ddr, x=zero, dx=ddx)


def closed(derivative, fb: Feedback, readings, params):
    """``derivative`` (state -> rates) with the feedback's rates added."""

    def f(state):
        return jax.tree.map(jnp.add, derivative(state), increment(fb, readings, params, state))

    return f


# --------------------------------------------------------------------------- files and validation


def _name_list(value, key: str, source: str) -> tuple[str, ...]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, (list, tuple)) or not value or not all(isinstance(v, str) and v.strip("- ") for v in value):
        raise ParamsError(f"{source}: field '{key}' must be a name or a non-empty list of names, got {_short(value)}")
    return tuple(v.strip() for v in value)


def spec_from_dict(item: Any, joints: tuple[str, ...], k: int, source: str) -> tuple[Spec, float]:
    """One entry of a params file's (or job's) ``feedback`` list: (spec, gain)."""
    key = f"feedback[{k}]"
    if not isinstance(item, dict):
        raise ParamsError(f"{source}: field '{key}' must be an object with keys {', '.join(_REQUIRED)}")
    for name in item:
        if name not in _KEYS:
            raise ParamsError(f"{source}: unknown field '{key}.{name}' (allowed: {', '.join(_KEYS)})")
    for name in _REQUIRED:
        if name not in item:
            raise ParamsError(f"{source}: missing field '{key}.{name}'")
    sensor, term, target = item["sensor"], item["term"], item["target"]
    if sensor not in SENSORS:
        raise ParamsError(f"{source}: field '{key}.sensor' = {_short(sensor)} is not one of {', '.join(SENSORS)}")
    if term not in TERMS:
        raise ParamsError(f"{source}: field '{key}.term' = {_short(term)} is not one of {', '.join(TERMS)}")
    if target not in joints:
        raise ParamsError(f"{source}: field '{key}.target' = {_short(target)} is not an oscillator ({', '.join(joints)})")
    src = _name_list(item["source"], f"{key}.source", source)
    name = item.get("name", f"{sensor}>{target}" if k == 0 else f"{sensor}>{target}#{k}")
    if not isinstance(name, str) or not name:
        raise ParamsError(f"{source}: field '{key}.name' must be a non-empty string, got {_short(name)}")
    gain = item["gain"]
    if isinstance(gain, bool) or not isinstance(gain, (int, float, np.floating, np.integer)):
        raise ParamsError(f"{source}: field '{key}.gain' must be a number, got {_short(gain)}")
    return Spec(name, sensor, src, joints.index(target), term), float(gain)


def from_list(items: Any, joints: tuple[str, ...], source: str = "params") -> Feedback:
    """A ``feedback`` list (params file or job) as validated :class:`Feedback`."""
    if not isinstance(items, list) or not items:
        raise ParamsError(f"{source}: field 'feedback' must be a non-empty list of objects")
    pairs = [spec_from_dict(item, tuple(joints), k, source) for k, item in enumerate(items)]
    return validate(Feedback(tuple(p[0] for p in pairs), np.array([p[1] for p in pairs])), tuple(joints), source)


def to_list(fb: Feedback, joints: tuple[str, ...]) -> list[dict]:
    gain = np.asarray(fb.gain, float)
    return [{"name": s.name, "sensor": s.sensor, "source": list(s.source), "target": joints[s.target],
             "term": s.term, "gain": float(g)} for s, g in zip(fb.specs, gain)]


def validate(fb: Any, joints: tuple[str, ...], source: str = "params") -> Feedback:
    """Check specs and gains; return a copy with float64 gains. Raises ParamsError."""
    if not isinstance(fb, Feedback):
        raise ParamsError(f"{source}: field 'feedback' must be feedback terms (cpgjax.feedback.Feedback)")
    names = [s.name for s in fb.specs]
    for s in fb.specs:
        if s.sensor not in SENSORS or s.term not in TERMS or not 0 <= s.target < len(joints):
            raise ParamsError(f"{source}: feedback '{s.name}' has an unknown sensor, term or target")
        if names.count(s.name) > 1:
            raise ParamsError(f"{source}: feedback name '{s.name}' is used twice (names must be unique: jobs vary gains by name)")
        if s.sensor == "imu":
            bad = [n for n, _ in s.sources() if n not in IMU_AXES]
            if bad:
                raise ParamsError(f"{source}: feedback '{s.name}': imu source '{bad[0]}' is not one of {', '.join(IMU_AXES)}")
    try:
        gain = np.asarray(fb.gain, float)
    except (TypeError, ValueError):
        raise ParamsError(f"{source}: field 'feedback.gain' must be numbers") from None
    if gain.shape != (len(fb.specs),):
        raise ParamsError(f"{source}: field 'feedback.gain' must hold {len(fb.specs)} numbers, one per term")
    for s, g in zip(fb.specs, gain):
        if not np.isfinite(g) or abs(g) > MAX_GAIN:
            raise ParamsError(f"{source}: feedback '{s.name}' gain = {g:g} must be finite and within +-{MAX_GAIN:g}")
    return Feedback(fb.specs, gain)


def with_gain(fb: Feedback, gain) -> Feedback:
    return Feedback(fb.specs, gain)
