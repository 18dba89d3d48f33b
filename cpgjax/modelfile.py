"""Params files for the models other than ``phase``.

A params file names its model in ``"model"``; a file without it is a phase-model
file (:mod:`cpgjax.params`, unchanged). Files of the other models are written as
``cpgjax.params/2`` (/1 is read too) and have no drive maps. They hold the same
``format``, ``joints``, ``T``, ``name`` and ``meta`` keys, one top-level key per
field of the model's ``Params`` and an ``init`` object with its ``State`` fields,
for example::

    {"format": "cpgjax.params/2", "model": "hopf", "joints": ["a", "b"],
     "mu": [1, 1], "omega": [6.28, 6.28], "gamma": 5, "w": [[0, 1], [1, 0]],
     "phi": [[0, 3.14], [-3.14, 0]], "T": 0.001, "init": {"x": [0.1, 0], "y": [0, 0]}}

Shapes come from the model module's ``PARAM_SHAPES`` (every State field is (N,)),
fields in its ``POSITIVE`` must be > 0, and every number must be finite.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cpgjax.errors import ParamsError
from cpgjax.errors import short_repr as _short

_COMMON = ("format", "model", "joints", "T", "init", "name", "meta")


def _module(model: Any, source: str):
    from cpgjax.oscillators import MODELS

    if not isinstance(model, str) or model not in MODELS:
        raise ParamsError(f"{source}: field 'model' must be one of {', '.join(MODELS)}, got {_short(model)}")
    return MODELS[model]


def _shape(code: str, n: int) -> tuple[int, ...]:
    return {"n": (n,), "nn": (n, n), "": ()}[code]


def validate(config, source: str = "params"):
    """Check a non-phase config's joints, shapes, finiteness and signs; float64 copies."""
    from cpgjax.params import MAX_STATE, MAX_T, CPGConfig, _array, _check_range, check_joints

    m = _module(config.model, source)
    joints = check_joints(config.joints, source)
    n = len(joints)
    params = m.Params(**{f: _array(getattr(config.params, f), f, _shape(code, n), source) for f, code in m.PARAM_SHAPES.items()})
    init = m.State(*(_array(getattr(config.init, f), f"init.{f}", (n,), source) for f in m.State._fields))
    for f, arr in zip(m.State._fields, init):
        _check_range(arr, f"init.{f}", -MAX_STATE, MAX_STATE, source, "(the model's units)")
    for f in m.POSITIVE:
        arr = getattr(params, f)
        if np.any(arr <= 0):
            raise ParamsError(f"{source}: field '{f}' must be > 0, got {arr[arr <= 0].flat[0]:g}")
    T = _array(config.T, "T", (), source)
    _check_range(T, "T", 1e-6, MAX_T, source, "s")
    if config.name is not None and not isinstance(config.name, str):
        raise ParamsError(f"{source}: field 'name' must be a string")
    if config.meta is not None and not isinstance(config.meta, dict):
        raise ParamsError(f"{source}: field 'meta' must be an object")
    return CPGConfig(joints, params, init, float(T), config.name, config.meta, model=config.model)


def from_dict(data: dict, source: str = "params"):
    from cpgjax.params import FORMATS, CPGConfig

    m = _module(data.get("model"), source)
    if data.get("format") not in FORMATS:
        raise ParamsError(f"{source}: field 'format' must be one of {', '.join(FORMATS)}, got {_short(data.get('format'))}")
    fields = tuple(m.PARAM_SHAPES)
    for key in data:
        if key not in _COMMON and key not in fields:
            raise ParamsError(f"{source}: unknown field '{key}' for model '{data['model']}'")
    for key in ("joints", "T", "init", *fields):
        if key not in data:
            raise ParamsError(f"{source}: missing field '{key}' (model '{data['model']}')")
    init = data["init"]
    if not isinstance(init, dict):
        raise ParamsError(f"{source}: field 'init' must be an object with keys {', '.join(m.State._fields)}")
    for key in init:
        if key not in m.State._fields:
            raise ParamsError(f"{source}: unknown field 'init.{key}' for model '{data['model']}'")
    for key in m.State._fields:
        if key not in init:
            raise ParamsError(f"{source}: missing field 'init.{key}'")
    if not isinstance(data["joints"], list):
        raise ParamsError(f"{source}: field 'joints' must be a list of names")
    config = CPGConfig(tuple(data["joints"]), m.Params(**{f: data[f] for f in fields}), m.State(**init), data["T"],
                       data.get("name"), data.get("meta"), model=data["model"])
    return validate(config, source)


def to_dict(config) -> dict:
    from cpgjax.params import FORMAT_DRIVE

    m = _module(config.model, "params")
    # Written as /2, the format that adds optional keys (a /1 reader refuses "model" by name).
    out: dict[str, Any] = {"format": FORMAT_DRIVE, "model": config.model}
    if config.name is not None:
        out["name"] = config.name
    out["joints"] = list(config.joints)
    for f in m.PARAM_SHAPES:
        v = np.asarray(getattr(config.params, f), float)
        out[f] = v.tolist() if v.ndim else float(v)
    out["T"] = float(config.T)
    out["init"] = {f: np.asarray(getattr(config.init, f), float).tolist() for f in m.State._fields}
    if config.meta is not None:
        out["meta"] = config.meta
    return out
