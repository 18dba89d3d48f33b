"""Parameters and state of a CPG network, and the params file that carries them.

Two pytrees, following evosax's split between what is set and what evolves:

* :class:`CPGParams` -- what a person or an optimiser sets, and what the exporter
  writes to firmware: natural frequencies, couplings, phase biases, target
  amplitudes and offsets, and the two convergence gains.
* :class:`CPGState` -- what the ODE integrates: phases, amplitudes, offsets and the
  amplitude and offset velocities.

A :class:`CPGConfig` bundles both with what is not traced: joint names and the
integration step ``T``. It is what a params file (``"format": "cpgjax.params/1"``)
holds. Units are radians and seconds throughout.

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

from cpgjax._io import atomic_write_text
from cpgjax.errors import ParamsError
from cpgjax.errors import short_repr as _short

FORMAT = "cpgjax.params/1"

# Keys a params file may hold; anything else is a typo worth reporting.
_REQUIRED = ("format", "joints", "omega", "w", "phi", "R", "X", "a_r", "a_x", "T", "init")
_OPTIONAL = ("name", "meta", "model")  # "model" absent or "phase": this module's fields
_INIT_KEYS = ("phi", "r", "dr", "x", "dx")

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
    """

    omega: Any
    w: Any
    phi: Any
    R: Any
    X: Any
    a_r: Any
    a_x: Any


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
      joints: oscillator names, one per joint, in network order.
      params: the :class:`CPGParams`.
      init: the :class:`CPGState` at t = 0.
      T: integration step, s.
      name: optional label (a gait name).
      meta: optional free-form provenance (for example what an optimiser found).
      model: the oscillator model (:data:`cpgjax.oscillators.MODELS`); for any but
        ``"phase"``, params and init are that model's pytrees (:mod:`cpgjax.modelfile`).
    """

    joints: tuple[str, ...]
    params: CPGParams
    init: CPGState
    T: float
    name: str | None = None
    meta: dict | None = None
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
            f"{source}: field '{field}' = {bad:g} is outside [{lo:g}, {hi:g}] {unit}"
        )


def validate(config: CPGConfig, source: str = "params") -> CPGConfig:
    """Check shapes, finiteness and ranges; return a copy holding float64 numpy arrays.

    Raises:
      ParamsError: naming the first field that is wrong.
    """
    if config.model != "phase":
        from cpgjax import modelfile

        return modelfile.validate(config, source)
    joints = tuple(config.joints)
    if not joints:
        raise ParamsError(f"{source}: field 'joints' must list at least one joint")
    for j in joints:
        if not isinstance(j, str) or not j:
            raise ParamsError(f"{source}: field 'joints' must hold non-empty strings, got {_short(j)}")
    if len(set(joints)) != len(joints):
        dup = next(j for j in joints if joints.count(j) > 1)
        raise ParamsError(f"{source}: field 'joints' names '{dup}' twice")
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
    return CPGConfig(joints, params, init, float(T), config.name, config.meta)


# --------------------------------------------------------------------------- files


def to_dict(config: CPGConfig) -> dict:
    """The params-file form of a config (JSON-ready, plain lists and floats)."""
    if config.model != "phase":
        from cpgjax import modelfile

        return modelfile.to_dict(config)
    p, s = config.params, config.init
    out: dict[str, Any] = {"format": FORMAT}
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
    if fmt != FORMAT:
        raise ParamsError(f"{source}: field 'format' must be \"{FORMAT}\", got {_short(fmt)}")
    for key in data:
        if key not in _REQUIRED and key not in _OPTIONAL:
            raise ParamsError(f"{source}: unknown field '{key}'")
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
    config = CPGConfig(
        joints=tuple(joints),
        params=CPGParams(*(data[k] for k in CPGParams._fields)),
        init=CPGState(*(init[k] for k in _INIT_KEYS)),
        T=data["T"],
        name=data.get("name"),
        meta=data.get("meta"),
    )
    return validate(config, source)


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
