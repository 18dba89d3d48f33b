"""Parameters and state of a CPG network, and the params file that carries them.

Two pytrees, following evosax's split between what is set and what evolves:

* :class:`CPGParams` -- what a person or an optimiser sets, and what the exporter
  writes to firmware: natural frequencies, couplings, phase biases, target
  amplitudes and offsets, and the two convergence gains.
* :class:`CPGState` -- what the ODE integrates: phases, amplitudes, offsets and the
  amplitude and offset velocities.

A :class:`CPGConfig` bundles both with what is not traced: joint names and the
integration step ``T``. It is what a params file holds. Units are radians and seconds
throughout.

Params files: ``"format": "cpgjax.params/1"`` holds a network whose omega, R and X
are constants. ``"cpgjax.params/2"`` may add a ``"drive"`` object: drive maps
(:mod:`cpgjax.drive`) that make omega, R and X functions of one drive signal, and the
drive used when a command gives none, and a ``"feedback"`` list: sensory feedback
terms (:mod:`cpgjax.feedback`) with their gains. A /1 file loads with neither (its
meaning is unchanged), and a config without them is written as /1, byte for byte what
earlier versions wrote; one with either is written as /2.

Index convention (the seed's): ``w[i][j]`` and ``phi[i][j]`` say how oscillator
``j`` influences oscillator ``i``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from cpgjax import drive as drive_mod
from cpgjax import feedback as feedback_mod
from cpgjax._io import atomic_write_text
from cpgjax.errors import ParamsError
from cpgjax.errors import short_repr as _short

FORMAT = "cpgjax.params/1"  # written for configs without drive maps
FORMAT_DRIVE = "cpgjax.params/2"  # written for configs with them; reads /1 too
FORMATS = (FORMAT, FORMAT_DRIVE)

# Keys a params file may hold; anything else is a typo worth reporting.
_REQUIRED = ("format", "joints", "omega", "w", "phi", "R", "X", "a_r", "a_x", "T", "init")
_OPTIONAL = ("name", "meta", "model")  # "model" absent or "phase": this module's fields
_OPTIONAL_2 = _OPTIONAL + ("drive", "feedback")
_INIT_KEYS = ("phi", "r", "dr", "x", "dx")
# The params file's "drive" object: the maps' fields plus the default drive. The
# thresholds and the default are required; a missing *_hi holds the low value (no
# change with the drive), a missing off_* 0 (saturate), a missing width 0 (sharp).
_DRIVE_REQUIRED = ("default", "d_lo", "d_hi")
_DRIVE_KEYS = ("default",) + drive_mod.FIELDS

# Sanity bounds: a params file outside these is almost certainly a unit mistake
# (degrees for radians, milliseconds for seconds), so we refuse it by name.
MAX_T = 1.0  # s
MAX_OMEGA = 200.0  # rad/s, about 32 Hz: far beyond any servo
MAX_ANGLE = 2 * math.pi  # rad, for R and X
# Couplings (1/s) and phase biases (rad), the bounds a job's [[vary]] may use; and any
# initial state value: beyond these float32 (the simulator's and the firmware's)
# resolves a phase no better than 1e-4 rad, so such a value is a mistake, not a gait.
MAX_COUPLING = 1e3
MAX_STATE = 1e3


class CPGParams(NamedTuple):
    """What is set, optimised and exported. Shapes for a network of N oscillators.

    Attributes:
      omega: (N,) natural frequencies, rad/s.
      w: (N, N) coupling weights, 1/s; ``w[i, j]`` is the influence of j on i.
      phi: (N, N) phase biases, rad.
      R: (N,) target amplitudes, rad.
      X: (N,) target offsets, rad.
      a_r: () amplitude convergence gain, rad/s.
      a_x: () offset convergence gain, rad/s.
      drive: None, or a :class:`cpgjax.drive.DriveMap` that makes omega, R and X
        functions of a drive signal (omega, R, X are then their values at the low
        threshold). The rollouts evaluate the maps at each step's drive.
      feedback: None (open loop), or a :class:`cpgjax.feedback.Feedback`: sensory
        feedback terms and their gains (the simulator's rollout closes the loop).
    """

    omega: Any
    w: Any
    phi: Any
    R: Any
    X: Any
    a_r: Any
    a_x: Any
    drive: Any = None
    feedback: Any = None


# Every parameter a job can name: CPGParams' arrays, then the drive maps' (unique
# names), then the feedback gains ("gain", one entry per feedback term).
PARAM_FIELDS = CPGParams._fields[:-2]
NAMES = PARAM_FIELDS + drive_mod.FIELDS + ("gain",)


def arrays(params: CPGParams) -> dict[str, Any]:
    """The parameter arrays by name, the drive maps' and feedback gains included when
    there are any (another model's Params: its fields)."""
    if not isinstance(params, CPGParams):
        return params._asdict()
    out = {f: getattr(params, f) for f in PARAM_FIELDS}
    if params.drive is not None:
        out.update(params.drive._asdict())
    if getattr(params, "feedback", None) is not None:
        out["gain"] = params.feedback.gain
    return out


def with_arrays(params: CPGParams, **changes) -> CPGParams:
    """A copy with some arrays (by the names of :func:`arrays`) replaced."""
    if not isinstance(params, CPGParams):
        return params._replace(**changes)
    mine = {k: v for k, v in changes.items() if k in PARAM_FIELDS}
    maps = {k: v for k, v in changes.items() if k in drive_mod.FIELDS}
    if maps and params.drive is None:
        raise ParamsError(f"these params have no drive maps to set {', '.join(maps)} in")
    drive = params.drive if not maps else params.drive._replace(**maps)
    fb = params.feedback
    if "gain" in changes:
        if fb is None:
            raise ParamsError("these params have no feedback terms to set gains of")
        fb = feedback_mod.with_gain(fb, changes["gain"])
    return params._replace(**mine, drive=drive, feedback=fb)


class CPGState(NamedTuple):
    """What evolves: phases, amplitudes and offsets with their velocities, each (N,)."""

    phi: Any
    r: Any
    dr: Any
    x: Any
    dx: Any


@dataclasses.dataclass(frozen=True)
class CPGConfig:
    """A whole network as a params file describes it.

    Attributes:
      joints: oscillator names in network order (a robot's actuated ones first, then
        any hidden ones: see :meth:`cpgjax.robots.Robot.check_config`).
      params: the :class:`CPGParams`.
      init: the :class:`CPGState` at t = 0.
      T: integration step, s.
      name: optional label (a gait name).
      meta: optional free-form provenance (for example what an optimiser found).
      default_drive: the drive a rollout runs at when no command gives one; set
        exactly when ``params.drive`` is.
      model: the oscillator model (:data:`cpgjax.oscillators.MODELS`); for any but
        ``"phase"``, params and init are that model's pytrees (:mod:`cpgjax.modelfile`).
    """

    joints: tuple[str, ...]
    params: CPGParams
    init: CPGState
    T: float
    name: str | None = None
    meta: dict | None = None
    default_drive: float | None = None
    model: str = "phase"

    @property
    def n(self) -> int:
        return len(self.joints)

    def replace(self, **changes) -> CPGConfig:
        return dataclasses.replace(self, **changes)

    def with_params(self, **changes) -> CPGConfig:
        """A copy with some parameter arrays replaced (validated again)."""
        return validate(self.replace(params=self.params._replace(**changes)))


def zero_state(n: int) -> CPGState:
    z = np.zeros(n)
    return CPGState(phi=z.copy(), r=z.copy(), dr=z.copy(), x=z.copy(), dx=z.copy())


# --------------------------------------------------------------------------- validation


def numbers_only(value: Any) -> bool:
    """No strings or booleans where numbers belong: numpy would read "1.5" and true as
    numbers, so a typo in a file would pass unnoticed (a null becomes NaN, which the
    finiteness check names)."""
    if isinstance(value, (list, tuple)):
        return all(numbers_only(v) for v in value)
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "iuf"
    return not isinstance(value, (str, bytes, bool, np.bool_, dict))


def _array(value: Any, field: str, shape: tuple[int, ...], source: str) -> np.ndarray:
    try:
        if not numbers_only(value):
            raise TypeError
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise ParamsError(f"{source}: field '{field}' must be numbers, got {_short(value)}") from None
    if arr.shape != shape:
        want = "x".join(map(str, shape)) or "a scalar"
        got = "x".join(map(str, arr.shape)) or "a scalar"
        raise ParamsError(f"{source}: field '{field}' must be {want}, got {got}")
    if not np.all(np.isfinite(arr)):
        raise ParamsError(f"{source}: field '{field}' has a non-finite value")
    return arr


def _check_range(arr: np.ndarray, field: str, lo: float, hi: float, source: str, unit: str) -> None:
    if np.any(arr < lo) or np.any(arr > hi):
        bad = arr[(arr < lo) | (arr > hi)].flat[0]
        raise ParamsError(
            f"{source}: field '{field}' = {bad:g} is outside [{lo:g}, {hi:g}]" + (f" {unit}" if unit else "")
        )


def check_joints(joints, source: str = "params") -> tuple[str, ...]:
    """A params file's ``joints``, whatever its model: non-empty, distinct strings."""
    joints = tuple(joints)
    if not joints:
        raise ParamsError(f"{source}: field 'joints' must list at least one joint")
    for j in joints:
        if not isinstance(j, str) or not j:
            raise ParamsError(f"{source}: field 'joints' must hold non-empty strings, got {_short(j)}")
    if len(set(joints)) != len(joints):
        dup = next(j for j in joints if joints.count(j) > 1)
        raise ParamsError(f"{source}: field 'joints' names '{dup}' twice")
    return joints


def validate(config: CPGConfig, source: str = "params") -> CPGConfig:
    """Check shapes, finiteness and ranges; return a copy holding float64 numpy arrays.

    Raises:
      ParamsError: naming the first field that is wrong.
    """
    if config.model != "phase":
        from cpgjax import modelfile

        return modelfile.validate(config, source)
    joints = check_joints(config.joints, source)
    n = len(joints)
    p, s = config.params, config.init
    params = CPGParams(
        omega=_array(p.omega, "omega", (n,), source),
        w=_array(p.w, "w", (n, n), source),
        phi=_array(p.phi, "phi", (n, n), source),
        R=_array(p.R, "R", (n,), source),
        X=_array(p.X, "X", (n,), source),
        a_r=_array(p.a_r, "a_r", (), source),
        a_x=_array(p.a_x, "a_x", (), source),
        drive=None if p.drive is None else _drive_maps(p.drive, n, joints, source),
        feedback=None if p.feedback is None else feedback_mod.validate(p.feedback, joints, source),
    )
    init = CPGState(*(_array(getattr(s, k), f"init.{k}", (n,), source) for k in _INIT_KEYS))
    T = _array(config.T, "T", (), source)
    _check_range(params.omega, "omega", -MAX_OMEGA, MAX_OMEGA, source, "rad/s")
    _check_range(params.R, "R", 0.0, MAX_ANGLE, source, "rad")
    _check_range(params.X, "X", -MAX_ANGLE, MAX_ANGLE, source, "rad")
    _check_range(params.w, "w", -MAX_COUPLING, MAX_COUPLING, source, "1/s")
    _check_range(params.phi, "phi", -MAX_COUPLING, MAX_COUPLING, source, "rad")
    for k, arr in zip(_INIT_KEYS, init):
        _check_range(arr, f"init.{k}", -MAX_STATE, MAX_STATE, source, "rad/s" if k.startswith("d") else "rad")
    _check_range(params.a_r, "a_r", 1e-6, 1e3, source, "rad/s")
    _check_range(params.a_x, "a_x", 1e-6, 1e3, source, "rad/s")
    _check_range(T, "T", 1e-6, MAX_T, source, "s")
    if config.name is not None and not isinstance(config.name, str):
        raise ParamsError(f"{source}: field 'name' must be a string")
    if config.meta is not None and not isinstance(config.meta, dict):
        raise ParamsError(f"{source}: field 'meta' must be an object")
    default = config.default_drive
    if params.drive is None:
        if default is not None:
            raise ParamsError(f"{source}: field 'drive.default' is set but there are no drive maps")
    else:
        if default is None:
            raise ParamsError(f"{source}: missing field 'drive.default' (the drive used when no command gives one)")
        default = float(_array(default, "drive.default", (), source))
        _check_range(np.asarray(default), "drive.default", -drive_mod.MAX_DRIVE, drive_mod.MAX_DRIVE, source, "")
    return CPGConfig(joints, params, init, float(T), config.name, config.meta, default)


def _drive_maps(maps: Any, n: int, joints: tuple[str, ...], source: str) -> drive_mod.DriveMap:
    if not isinstance(maps, drive_mod.DriveMap):
        raise ParamsError(f"{source}: field 'drive' must be drive maps (cpgjax.drive.DriveMap)")
    m = drive_mod.DriveMap(*(_array(getattr(maps, f), f"drive.{f}", (n,) if f in drive_mod.VECTOR_FIELDS else (), source)
                             for f in drive_mod.FIELDS))
    big = drive_mod.MAX_DRIVE
    _check_range(m.d_lo, "drive.d_lo", -big, big, source, "")
    _check_range(m.d_hi, "drive.d_hi", -big, big, source, "")
    bad = np.flatnonzero(m.d_hi - m.d_lo < drive_mod.MIN_SPAN)
    if bad.size:
        i = int(bad[0])
        raise ParamsError(f"{source}: field 'drive.d_hi' = {m.d_hi[i]:g} of '{joints[i]}' must be above its 'drive.d_lo' = {m.d_lo[i]:g}")
    _check_range(m.omega_hi, "drive.omega_hi", -MAX_OMEGA, MAX_OMEGA, source, "rad/s")
    _check_range(m.R_hi, "drive.R_hi", 0.0, MAX_ANGLE, source, "rad")
    _check_range(m.X_hi, "drive.X_hi", -MAX_ANGLE, MAX_ANGLE, source, "rad")
    _check_range(m.off_lo, "drive.off_lo", 0.0, 1.0, source, "")
    _check_range(m.off_hi, "drive.off_hi", 0.0, 1.0, source, "")
    _check_range(m.width, "drive.width", 0.0, big, source, "")
    return m


# --------------------------------------------------------------------------- files


def to_dict(config: CPGConfig) -> dict:
    """The params-file form of a config (JSON-ready, plain lists and floats)."""
    if config.model != "phase":
        from cpgjax import modelfile

        return modelfile.to_dict(config)
    p, s = config.params, config.init
    out: dict[str, Any] = {"format": FORMAT if p.drive is None and p.feedback is None else FORMAT_DRIVE}
    if config.name is not None:
        out["name"] = config.name
    out.update(
        joints=list(config.joints),
        omega=np.asarray(p.omega, float).tolist(),
        w=np.asarray(p.w, float).tolist(),
        phi=np.asarray(p.phi, float).tolist(),
        R=np.asarray(p.R, float).tolist(),
        X=np.asarray(p.X, float).tolist(),
        a_r=float(p.a_r),
        a_x=float(p.a_x),
        T=float(config.T),
        init={k: np.asarray(getattr(s, k), float).tolist() for k in _INIT_KEYS},
    )
    if p.drive is not None:
        out["drive"] = {"default": float(config.default_drive),
                        **{f: np.asarray(getattr(p.drive, f), float).tolist() for f in drive_mod.FIELDS}}
    if p.feedback is not None:
        out["feedback"] = feedback_mod.to_list(p.feedback, tuple(config.joints))
    if config.meta is not None:
        out["meta"] = config.meta
    return out


def from_dict(data: Any, source: str = "params") -> CPGConfig:
    """Parse and validate the params-file form.

    Raises:
      ParamsError: for a wrong format string, a missing or unknown key, or any field
        that :func:`validate` rejects.
    """
    if not isinstance(data, dict):
        raise ParamsError(f"{source}: expected a JSON object at the top level")
    if data.get("model", "phase") != "phase":
        from cpgjax import modelfile

        return modelfile.from_dict(data, source)
    fmt = data.get("format")
    if fmt not in FORMATS:
        raise ParamsError(f"{source}: field 'format' must be \"{FORMAT}\" or \"{FORMAT_DRIVE}\", got {_short(fmt)}")
    optional = _OPTIONAL if fmt == FORMAT else _OPTIONAL_2
    for key in data:
        if key not in _REQUIRED and key not in optional:
            what = {"drive": "drive maps", "feedback": "feedback terms"}.get(key)
            hint = f" ({FORMAT} has no {what}: use \"{FORMAT_DRIVE}\")" if what else ""
            raise ParamsError(f"{source}: unknown field '{key}'{hint}")
    for key in _REQUIRED:
        if key not in data:
            raise ParamsError(f"{source}: missing field '{key}'")
    init = data["init"]
    if not isinstance(init, dict):
        raise ParamsError(f"{source}: field 'init' must be an object with keys {', '.join(_INIT_KEYS)}")
    for key in init:
        if key not in _INIT_KEYS:
            raise ParamsError(f"{source}: unknown field 'init.{key}'")
    for key in _INIT_KEYS:
        if key not in init:
            raise ParamsError(f"{source}: missing field 'init.{key}'")
    joints = data["joints"]
    if not isinstance(joints, list):
        raise ParamsError(f"{source}: field 'joints' must be a list of names")
    maps, default = (None, None) if "drive" not in data else _drive_from_dict(data["drive"], data, source)
    fb = None
    if "feedback" in data:
        fb = feedback_mod.from_list(data["feedback"], check_joints(joints, source), source)
    config = CPGConfig(
        joints=tuple(joints),
        params=CPGParams(*(data[k] for k in PARAM_FIELDS), drive=maps, feedback=fb),
        init=CPGState(*(init[k] for k in _INIT_KEYS)),
        T=data["T"],
        name=data.get("name"),
        meta=data.get("meta"),
        default_drive=default,
    )
    return validate(config, source)


def _drive_from_dict(section: Any, data: dict, source: str) -> tuple[drive_mod.DriveMap, Any]:
    if not isinstance(section, dict):
        raise ParamsError(f"{source}: field 'drive' must be an object with keys {', '.join(_DRIVE_KEYS)}")
    for key in section:
        if key not in _DRIVE_KEYS:
            raise ParamsError(f"{source}: unknown field 'drive.{key}' (allowed: {', '.join(_DRIVE_KEYS)})")
    for key in _DRIVE_REQUIRED:
        if key not in section:
            raise ParamsError(f"{source}: missing field 'drive.{key}'")
    n = len(section["d_lo"]) if isinstance(section["d_lo"], list) else 0
    defaults = {"omega_hi": data["omega"], "R_hi": data["R"], "X_hi": data["X"],
                "off_lo": [0.0] * n, "off_hi": [0.0] * n, "width": 0.0}
    maps = drive_mod.DriveMap(*(section.get(f, defaults.get(f)) for f in drive_mod.FIELDS))
    if isinstance(section["default"], bool) or not isinstance(section["default"], (int, float)):
        raise ParamsError(f"{source}: field 'drive.default' must be a number, got {_short(section['default'])}")
    return maps, section["default"]


def _reject_constant(token: str) -> float:
    # json accepts NaN and Infinity by default; a params file must not.
    raise ValueError(f"non-finite number {token}")


def loads(text: str, source: str = "params") -> CPGConfig:
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except ValueError as err:
        raise ParamsError(f"{source}: not valid JSON ({err})") from None
    return from_dict(data, source)


def load(path: str | os.PathLike) -> CPGConfig:
    """Read and validate a params file. Raises ParamsError naming the file and field."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ParamsError(f"{path}: cannot read ({err.strerror})") from None
    except UnicodeDecodeError:
        raise ParamsError(f"{path}: not a params file (not UTF-8 text)") from None
    return loads(text, str(path))


def dumps(config: CPGConfig) -> str:
    return json.dumps(to_dict(validate(config)), indent=2) + "\n"


def save(config: CPGConfig, path: str | os.PathLike) -> None:
    """Validate and write a params file atomically (a reader never sees half a file)."""
    atomic_write_text(Path(path), dumps(config))
