"""Optimisation job files (TOML): schema, validation, defaults, and running one.

A job names a robot and an objective, the start gait, which parameters to vary
(with bounds and ties), the method and its settings, a budget in simulator steps,
a seed and an output folder. Every mistake is a :class:`~cpgjax.errors.JobError`
whose message names the file and the key. See ``optimize/`` for examples and the
README for the full schema.

Paths: ``start`` (a params file) is relative to the job file; ``output`` is
relative to the working directory.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Callable

from cpgjax import drive as drive_mod
from cpgjax import feedback as feedback_mod
from cpgjax import gaits
from cpgjax import params as params_mod
from cpgjax.errors import InputError, JobError
from cpgjax.errors import short_repr as _short
from cpgjax.network import MAX_SEED, check_seed
from cpgjax.params import CPGConfig, CPGParams, CPGState

# Methods that run as they are named; "auto" picks one of them (cpgjax.optim.auto).
METHODS = ("gradient", "cmaes", "random", "hybrid", "sep_cmaes")
CHOICES = (*METHODS, "auto")
_DRIVE_VECTOR = ("d_lo", "d_hi", "omega_hi", "R_hi", "X_hi", "off_lo", "off_hi")  # drive maps (cpgjax.drive)
_VECTOR = ("omega", "R", "X") + _DRIVE_VECTOR
_MATRIX = ("w", "phi")
_SCALAR = ("a_r", "a_x", "width")
_OUTPUT_ONLY = ("X", "X_hi")  # only the output map reads them: nothing for a hidden oscillator
# What a params file accepts, so that any point of the box is a valid best.json.
_LIMITS = {
    "omega": (-params_mod.MAX_OMEGA, params_mod.MAX_OMEGA),
    "R": (0.0, params_mod.MAX_ANGLE),
    "X": (-params_mod.MAX_ANGLE, params_mod.MAX_ANGLE),
    "a_r": (1e-6, 1e3),
    "a_x": (1e-6, 1e3),
    "w": (-params_mod.MAX_COUPLING, params_mod.MAX_COUPLING),
    "phi": (-params_mod.MAX_COUPLING, params_mod.MAX_COUPLING),
    "d_lo": (-drive_mod.MAX_DRIVE, drive_mod.MAX_DRIVE),
    "d_hi": (-drive_mod.MAX_DRIVE, drive_mod.MAX_DRIVE),
    "omega_hi": (-params_mod.MAX_OMEGA, params_mod.MAX_OMEGA),
    "R_hi": (0.0, params_mod.MAX_ANGLE),
    "X_hi": (-params_mod.MAX_ANGLE, params_mod.MAX_ANGLE),
    "off_lo": (0.0, 1.0),
    "off_hi": (0.0, 1.0),
    "width": (0.0, drive_mod.MAX_DRIVE),
    "gain": (-feedback_mod.MAX_GAIN, feedback_mod.MAX_GAIN),
}
# The other models' params files ask only for finite numbers (and > 0 for time
# constants and rates): their boxes are held to these, a unit mistake past them.
MODEL_LIMIT = 1e6
_MODEL_MIN_POSITIVE = 1e-6


def _model_fields(model: str) -> tuple[str, ...]:
    """What [[vary]] may name for ``model``: the phase model's fields and drive maps, or
    the model's Params fields."""
    from cpgjax.oscillators import MODELS

    return params_mod.NAMES if model == "phase" else tuple(MODELS[model].PARAM_SHAPES)


def _kind(model: str, field: str) -> str:
    """"vector" (one per oscillator), "matrix" (TO<FROM) or "scalar"."""
    from cpgjax.oscillators import MODELS

    if model == "phase":  # a feedback gain is one per term: "vector" over the terms' names
        return "vector" if field in _VECTOR or field == "gain" else "matrix" if field in _MATRIX else "scalar"
    return {"n": "vector", "nn": "matrix", "": "scalar"}[MODELS[model].PARAM_SHAPES[field]]


def _limits(model: str, field: str) -> tuple[float, float]:
    from cpgjax.oscillators import MODELS

    if model == "phase":
        return _LIMITS[field]
    return (_MODEL_MIN_POSITIVE if field in MODELS[model].POSITIVE else -MODEL_LIMIT, MODEL_LIMIT)

_TOP = {
    "name": str,
    "robot": str,
    "model": str,
    "objective": str,
    "start": str,
    "horizon": float,
    "method": str,
    "population": int,
    "seed": int,
    "output": str,
    "checkpoint_every": int,
    "cache_dir": str,
    "distributed": bool,
    "options": dict,
    "budget": dict,
    "gradient": dict,
    "cmaes": dict,
    "random": dict,
    "hybrid": dict,
    "sep_cmaes": dict,
    "early_stop": dict,
    "hidden": dict,
    "vary": list,
    "levels": list,
    "transition": dict,
    "feedback": list,
}
_REQUIRED = ("robot", "objective", "horizon", "budget", "vary")  # objective: unless every [[levels]] names its own
# An evaluation longer than an hour of simulated time, or a population past a million,
# is a unit or typing mistake; either would also exhaust memory before the first step.
MAX_HORIZON = 3600.0  # s
MAX_POPULATION = 1_000_000
_BUDGET = {"sim_steps": int, "iterations": int}
_GRADIENT = {
    "optimizer": str,
    "learning_rate": float,
    "schedule": str,
    "end_fraction": float,
    "warmup_steps": int,
    "clip_norm": float,
    "constrain": str,
    "options": dict,
    "population": int,
}
_CMAES = {"sigma": float, "constrain": str, "population": int}
# The hybrid's gradient phase takes [gradient]'s optimiser, schedule shape and clip; its
# own table sets what differs (it always searches the unit box, see cpgjax.optim.hybrid).
_HYBRID = {"population": int, "sigma": float, "switch_fraction": float, "learning_rate": float}
_EARLY_STOP = {"patience": int, "tolerance": float}
# How each method keeps bounds by default (measured on the hexapod, docs/optimize.md):
# projected gradient steps reach optima on a bound the sigmoid only nears; CMA-ES
# stalls on the clipped faces of the box and does well through the sigmoid.
CONSTRAIN_DEFAULT = {"gradient": "project", "cmaes": "reparam", "random": "reparam", "sep_cmaes": "reparam"}
_RANDOM: dict[str, type] = {"population": int}
# Each method's table and the keys it takes (benchmarks vary them: benchmarks/optim_compare.py).
METHOD_TABLES = {"gradient": _GRADIENT, "cmaes": _CMAES, "random": _RANDOM, "hybrid": _HYBRID, "sep_cmaes": _CMAES}
_VARY = {"param": str, "entries": list, "tied": bool, "bounds": list}
# Jobs over several drive levels (params with drive maps): each [[levels]] is a term
# weight x objective at a constant drive; [transition] ramps the drive from one level to
# another in `ramp` s and scores the `horizon` s after the ramp.
_LEVEL = {"drive": float, "objective": str, "weight": float, "options": dict}
_TRANSITION = {"from": float, "to": float, "ramp": float, "horizon": float, "objective": str, "weight": float, "options": dict}
MAX_LEVELS = 16  # terms of one job; each is a rollout per evaluation
# [hidden]: oscillators appended to the start gait that drive no actuator and only couple
# (cpgjax.robots.Robot.hidden). Each key but count is one number for all of them or a
# list with one per oscillator.
_HIDDEN = ("count", "omega", "R", "phase", "w")
MAX_HIDDEN = 64  # a network of ~70 oscillators is no CPG a servo controller runs; a typo
HIDDEN_PREFIX = "h"  # their names: h1, h2, ...


@dataclasses.dataclass(frozen=True)
class HiddenSpec:
    """``[hidden]``: ``count`` oscillators named h1..hk after the start's, each with its
    natural frequency ``omega`` (rad/s), amplitude ``R`` (rad: it scales the pull on the
    others) and initial phase ``phase`` (rad), pulling on each of the start's oscillators
    with weight ``w`` (1/s) and phase bias 0; nothing pulls on them at the start. With
    equal frequencies and the default phases (spread evenly) they run free in a splay
    state whose pulls sum to zero: the start gait is the start's own, yet their pull's
    weights and amplitudes do not start on a bound. Offsets are 0: a hidden
    oscillator's output drives nothing."""

    count: int
    omega: tuple[float, ...]
    R: tuple[float, ...]
    phase: tuple[float, ...]
    w: float

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f"{HIDDEN_PREFIX}{k + 1}" for k in range(self.count))


@dataclasses.dataclass(frozen=True)
class VarySpec:
    param: str
    entries: tuple[str, ...] | None
    tied: bool
    bounds: tuple[float, float]


@dataclasses.dataclass(frozen=True)
class Job:
    """A validated job file. ``raw`` is the parsed TOML (for the fingerprint and the copy)."""

    source: str
    name: str
    robot: str
    objective: str
    start: str
    model: str | None  # the oscillator model; None takes the start's
    horizon: float
    method: str
    population: int
    seed: int
    output: str
    checkpoint_every: int
    cache_dir: str | None
    distributed: bool
    options: dict
    budget_sim_steps: int | None
    budget_iterations: int | None
    gradient: dict
    cmaes: dict
    vary: tuple[VarySpec, ...]
    raw: dict
    folder: str  # the job file's folder, for relative paths
    terms: tuple = ()  # cpgjax.optim.objective.Term of [[levels]] and [transition]; () for one objective
    hidden: HiddenSpec | None = None


# --------------------------------------------------------------------------- parsing


def _type_name(t: type) -> str:
    return {str: "a string", int: "an integer", float: "a number", bool: "true or false", dict: "a table", list: "a list"}[t]


def _check_table(table: dict, schema: dict, source: str, prefix: str = "") -> None:
    for key, value in table.items():
        if key not in schema:
            raise JobError(f"{source}: unknown key '{prefix}{key}' (allowed: {', '.join(schema)})")
        want = schema[key]
        ok = isinstance(value, want) and not (want in (int, float) and isinstance(value, bool))
        if want is float and isinstance(value, int) and not isinstance(value, bool):
            ok = True
        if not ok:
            raise JobError(f"{source}: key '{prefix}{key}' must be {_type_name(want)}, got {_short(value)}")
        if want is float and not math.isfinite(value):
            raise JobError(f"{source}: key '{prefix}{key}' must be finite, got {value}")
        if want is int and not -(2**63) <= value < 2**63:  # TOML's integers are 64-bit
            raise JobError(f"{source}: key '{prefix}{key}' = {_short(value)} does not fit a 64-bit integer")


def _positive(value, key: str, source: str):
    if value <= 0:
        raise JobError(f"{source}: key '{key}' must be > 0, got {value}")
    return value


def _vary(items: list, source: str, model: str | None) -> tuple[VarySpec, ...]:
    from cpgjax.oscillators import MODELS

    # Without a model key the start file decides; make_space checks the name against it.
    names = _model_fields(model) if model is not None else tuple(dict.fromkeys(
        params_mod.NAMES + tuple(f for m in MODELS.values() if hasattr(m, "PARAM_SHAPES") for f in m.PARAM_SHAPES)))
    if not items:
        raise JobError(f"{source}: key 'vary' must list at least one parameter to optimise")
    out = []
    for k, item in enumerate(items):
        key = f"vary[{k}]"
        if not isinstance(item, dict):
            raise JobError(f"{source}: key '{key}' must be a table ([[vary]])")
        _check_table(item, _VARY, source, f"{key}.")
        if "param" not in item:
            raise JobError(f"{source}: missing key '{key}.param' (one of {', '.join(names)})")
        if item["param"] not in names:
            of = f" (model '{model}')" if model is not None else ""
            raise JobError(f"{source}: key '{key}.param' = '{item['param']}' is not one of {', '.join(names)}{of}")
        if "bounds" not in item:
            raise JobError(f"{source}: missing key '{key}.bounds' ([low, high])")
        b = item["bounds"]
        if len(b) != 2 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in b):
            raise JobError(f"{source}: key '{key}.bounds' must be two finite numbers [low, high], got {_short(b)}")
        lo, hi = float(b[0]), float(b[1])
        if not lo < hi:
            raise JobError(f"{source}: key '{key}.bounds' is inverted or empty: low {lo:g} must be below high {hi:g}")
        entries = item.get("entries")
        if entries is not None and (not entries or not all(isinstance(e, str) for e in entries)):
            raise JobError(f"{source}: key '{key}.entries' must be a non-empty list of strings")
        out.append(VarySpec(item["param"], None if entries is None else tuple(entries), bool(item.get("tied", False)), (lo, hi)))
    return tuple(out)


def loads(text: str, source: str = "job", folder: str = ".") -> Job:
    """Parse and validate a job from TOML text. Raises JobError naming ``source`` and the key."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise JobError(f"{source}: not valid TOML ({err})") from None
    return from_raw(raw, source, folder)


def from_raw(raw: dict, source: str = "job", folder: str = ".") -> Job:
    """Validate a job given as the table a job file parses to."""
    _check_table(raw, _TOP, source)
    for key in _REQUIRED:
        if key not in raw and not (key == "objective" and "levels" in raw):
            raise JobError(f"{source}: missing key '{key}'")
    budget = raw["budget"]
    _check_table(budget, _BUDGET, source, "budget.")
    if len(budget) != 1:
        raise JobError(f"{source}: key 'budget' must set exactly one of 'budget.sim_steps' or 'budget.iterations'")
    for key, value in budget.items():
        _positive(value, f"budget.{key}", source)
    grad = raw.get("gradient", {})
    _check_table(grad, _GRADIENT, source, "gradient.")
    _check_table(raw.get("cmaes", {}), _CMAES, source, "cmaes.")
    _check_table(raw.get("random", {}), _RANDOM, source, "random.")
    _check_table(raw.get("sep_cmaes", {}), _CMAES, source, "sep_cmaes.")
    _check_hybrid(raw.get("hybrid", {}), source)
    early_stop(raw, source)
    from cpgjax.oscillators import MODELS

    model = raw.get("model")
    if model is not None and model not in MODELS:
        raise JobError(f"{source}: key 'model' = '{model}' is not one of {', '.join(MODELS)}")
    method = raw.get("method", "gradient")
    if method not in CHOICES:
        raise JobError(f"{source}: key 'method' = '{method}' is not one of {', '.join(CHOICES)}")
    if raw["horizon"] > MAX_HORIZON:
        raise JobError(f"{source}: key 'horizon' = {raw['horizon']:g} s is more than {MAX_HORIZON:g} s of simulated time per evaluation")
    for table in ("", *METHODS):
        where = raw if not table else raw.get(table, {})
        if where.get("population", 0) > MAX_POPULATION:
            raise JobError(f"{source}: key '{table + '.' if table else ''}population' = {where['population']} is more than {MAX_POPULATION:,}")
    try:
        check_seed(raw.get("seed", 0))
    except InputError:
        raise JobError(f"{source}: key 'seed' must be an integer from 0 to {MAX_SEED}, got {_short(raw['seed'])}") from None
    name = raw.get("name", Path(source).stem)
    terms = _terms(raw, source)
    job = Job(
        source=source,
        name=name,
        robot=raw["robot"],
        objective=raw["objective"] if "objective" in raw else " + ".join(t.label for t in terms),
        start=raw.get("start", "forward"),
        model=model,
        horizon=float(_positive(raw["horizon"], "horizon", source)),
        method=method,
        population=_positive(raw.get("population", 16), "population", source),
        seed=raw.get("seed", 0),
        output=raw.get("output", str(Path("runs") / name)),
        checkpoint_every=_positive(raw.get("checkpoint_every", 1), "checkpoint_every", source),
        cache_dir=raw.get("cache_dir"),
        distributed=raw.get("distributed", False),
        options=raw.get("options", {}),
        budget_sim_steps=budget.get("sim_steps"),
        budget_iterations=budget.get("iterations"),
        gradient=grad,
        cmaes=raw.get("cmaes", {}),
        vary=_vary(raw["vary"], source, model),
        raw=raw,
        folder=folder,
        terms=terms,
        hidden=_hidden(raw.get("hidden"), source),
    )
    from cpgjax.optim.gradient import OPTIMIZERS, SCHEDULES
    from cpgjax.optim.space import MODES

    for table, default in CONSTRAIN_DEFAULT.items():
        mode = raw.get(table, {}).get("constrain", default)
        if mode not in MODES:
            raise JobError(f"{source}: key '{table}.constrain' = '{mode}' is not one of {', '.join(MODES)}")

    if grad.get("optimizer", "adam") not in OPTIMIZERS:
        raise JobError(f"{source}: key 'gradient.optimizer' = '{grad['optimizer']}' is not one of {', '.join(OPTIMIZERS)}")
    if grad.get("schedule", "cosine") not in SCHEDULES:
        raise JobError(f"{source}: key 'gradient.schedule' = '{grad['schedule']}' is not one of {', '.join(SCHEDULES)}")
    for table in ("cmaes", "sep_cmaes"):
        if "sigma" in raw.get(table, {}):
            _positive(raw[table]["sigma"], f"{table}.sigma", source)
    for table in METHODS:
        if "population" in raw.get(table, {}):
            _positive(raw[table]["population"], f"{table}.population", source)
    for key in ("learning_rate",):
        if key in grad:
            _positive(grad[key], f"gradient.{key}", source)
    return job


def _drive_value(value: float, key: str, source: str) -> float:
    if abs(value) > drive_mod.MAX_DRIVE:
        raise JobError(f"{source}: key '{key}' = {value:g} is beyond +-{drive_mod.MAX_DRIVE:g} (drive units)")
    return float(value)


def _terms(raw: dict, source: str) -> tuple:
    """[[levels]] and [transition] as objective terms (cpgjax.optim.objective.Term)."""
    from cpgjax.optim.objective import Term

    levels = raw.get("levels")
    if levels is None:
        if "transition" in raw:
            raise JobError(f"{source}: key 'transition' needs [[levels]] (the drive levels it ramps between)")
        return ()
    if not levels or len(levels) > MAX_LEVELS:
        raise JobError(f"{source}: key 'levels' must list from 1 to {MAX_LEVELS} drive levels ([[levels]] tables), got {len(levels)}")
    horizon = float(raw["horizon"])
    terms, seen = [], set()
    for k, item in enumerate(levels):
        key = f"levels[{k}]"
        if not isinstance(item, dict):
            raise JobError(f"{source}: key '{key}' must be a table ([[levels]])")
        _check_table(item, _LEVEL, source, f"{key}.")
        if "drive" not in item:
            raise JobError(f"{source}: missing key '{key}.drive' (the drive level this term runs at)")
        d = _drive_value(item["drive"], f"{key}.drive", source)
        if d in seen:
            raise JobError(f"{source}: key '{key}.drive' = {d:g} is listed twice in 'levels'")
        seen.add(d)
        objective = item.get("objective", raw.get("objective"))
        if objective is None:
            raise JobError(f"{source}: missing key '{key}.objective' (or a top-level 'objective' for every level)")
        weight = item.get("weight", 1.0)
        if weight <= 0:
            raise JobError(f"{source}: key '{key}.weight' must be > 0 (pick the objective's sign, e.g. backward), got {weight:g}")
        terms.append(Term(f"d={d:g} {objective}", float(weight), objective, horizon, drive_mod.constant_command(d),
                          0.0, item.get("options", {})))
    table = raw.get("transition")
    if table is not None:
        _check_table(table, _TRANSITION, source, "transition.")
        if "ramp" not in table:
            raise JobError(f"{source}: missing key 'transition.ramp' (seconds the drive takes from 'from' to 'to')")
        ramp = _positive(table["ramp"], "transition.ramp", source)
        if ramp > MAX_HORIZON:
            raise JobError(f"{source}: key 'transition.ramp' = {ramp:g} s is more than {MAX_HORIZON:g} s")
        lo = _drive_value(table.get("from", terms[0].drive.values[0]), "transition.from", source)
        hi = _drive_value(table.get("to", terms[-1].drive.values[0]), "transition.to", source)
        if lo == hi:
            raise JobError(f"{source}: key 'transition': 'from' and 'to' are both {lo:g}; a transition changes the drive")
        after = _positive(table.get("horizon", horizon), "transition.horizon", source)
        if after > MAX_HORIZON:
            raise JobError(f"{source}: key 'transition.horizon' = {after:g} s is more than {MAX_HORIZON:g} s of simulated time")
        same = [t.objective for t in terms if t.drive.values[0] == hi]
        objective = table.get("objective", same[0] if same else raw.get("objective"))
        if objective is None:
            raise JobError(f"{source}: missing key 'transition.objective' (no level at drive {hi:g} to take it from)")
        weight = table.get("weight", 1.0)
        if weight <= 0:
            raise JobError(f"{source}: key 'transition.weight' must be > 0, got {weight:g}")
        cmd = drive_mod.command([0.0, ramp], [lo, hi], "transition")
        terms.append(Term(f"{lo:g}->{hi:g} in {ramp:g} s, then {objective}", float(weight), objective, float(ramp + after),
                          cmd, float(ramp), table.get("options", {})))
    return tuple(terms)


def _hidden(table: dict | None, source: str) -> HiddenSpec | None:
    if table is None:
        return None
    for key in table:
        if key not in _HIDDEN:
            raise JobError(f"{source}: unknown key 'hidden.{key}' (allowed: {', '.join(_HIDDEN)})")
    count = table.get("count")
    if count is None:
        raise JobError(f"{source}: missing key 'hidden.count' (how many hidden oscillators)")
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_HIDDEN:
        raise JobError(f"{source}: key 'hidden.count' must be an integer from 1 to {MAX_HIDDEN}, got {_short(count)}")
    for key in ("omega", "R"):
        if key not in table:
            raise JobError(f"{source}: missing key 'hidden.{key}' (one number for all, or a list of {count})")
    # Default phases spread evenly over a turn: their pulls cancel (sum_k sin(a + 2 pi k / n)
    # = 0), and identical hidden oscillators would stay identical under any gradient step.
    spread = [2 * math.pi * k / count for k in range(count)]
    lim = {"omega": (-params_mod.MAX_OMEGA, params_mod.MAX_OMEGA, "rad/s"), "R": (0.0, params_mod.MAX_ANGLE, "rad"),
           "phase": (-params_mod.MAX_STATE, params_mod.MAX_STATE, "rad"), "w": (-params_mod.MAX_COUPLING, params_mod.MAX_COUPLING, "1/s")}
    out = {}
    for key in ("omega", "R", "phase", "w"):
        value = table.get(key, spread if key == "phase" else 0.0)
        many = isinstance(value, list) and key != "w"
        items = value if many else [value]
        if (many and len(items) != count) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in items):
            what = "a finite number" if key == "w" else f"a finite number or a list of {count}"
            raise JobError(f"{source}: key 'hidden.{key}' must be {what}, got {_short(value)}")
        lo, hi, unit = lim[key]
        bad = [x for x in items if not lo <= x <= hi]
        if bad:
            raise JobError(f"{source}: key 'hidden.{key}' = {bad[0]:g} is outside [{lo:g}, {hi:g}] {unit}")
        out[key] = tuple(float(x) for x in items) * (1 if many or key == "w" else count)
    return HiddenSpec(count, out["omega"], out["R"], out["phase"], out["w"][0])


def with_hidden(config: CPGConfig, hidden: HiddenSpec, source: str = "job") -> CPGConfig:
    """``config`` with the hidden oscillators appended (their initial amplitudes and
    offsets at rest, as the start's; constant drive maps if the start has maps)."""
    import numpy as np

    taken = [name for name in hidden.names if name in config.joints]
    if taken:
        raise JobError(f"{source}: key 'hidden': the start already has an oscillator named '{taken[0]}'")
    n, k = config.n, hidden.count
    p, s = config.params, config.init

    def grow(matrix, fill):
        # w[i, j] is j's pull on i: the hidden ones pull on the start's oscillators with
        # ``fill``; nothing pulls on a hidden one, so they keep their splay state (a pull
        # among them would make it unstable: in float32 it fell apart within the warm-up)
        out = np.zeros((n + k, n + k))
        out[:n, :n] = np.asarray(matrix, float)
        out[:n, n:] = fill
        return out

    def vec(a, extra):
        return np.concatenate([np.asarray(a, float), np.asarray(extra, float)])

    zeros = np.zeros(k)
    drive = p.drive
    if drive is not None:
        maps = drive_mod.constant(hidden.omega, hidden.R, zeros)
        drive = drive_mod.DriveMap(*(vec(getattr(drive, f), getattr(maps, f)) for f in drive_mod.VECTOR_FIELDS), drive.width)
    params = CPGParams(omega=vec(p.omega, hidden.omega), w=grow(p.w, hidden.w), phi=grow(p.phi, 0.0), R=vec(p.R, hidden.R),
                       X=vec(p.X, zeros), a_r=p.a_r, a_x=p.a_x, drive=drive,
                       feedback=p.feedback)  # targets index the start's oscillators, which keep their places
    init = CPGState(phi=vec(s.phi, hidden.phase), r=vec(s.r, zeros), dr=vec(s.dr, zeros), x=vec(s.x, zeros), dx=vec(s.dx, zeros))
    try:
        return params_mod.validate(config.replace(joints=config.joints + hidden.names, params=params, init=init), source)
    except InputError as err:
        raise JobError(f"{source}: key 'hidden': {err}") from None


def _check_hybrid(table: dict, source: str) -> None:
    _check_table(table, _HYBRID, source, "hybrid.")
    for key in ("sigma", "learning_rate"):
        if key in table:
            _positive(table[key], f"hybrid.{key}", source)
    frac = table.get("switch_fraction", 0.5)
    if not 0 < frac < 1:
        raise JobError(f"{source}: key 'hybrid.switch_fraction' must be between 0 and 1 (the share of the budget CMA-ES gets), got {frac}")


def early_stop(raw: dict, source: str = "job"):
    """The job's ``[early_stop]`` rule (cpgjax.optim.stopping.EarlyStop), None if it has none."""
    from cpgjax.optim.stopping import EarlyStop

    table = raw.get("early_stop")
    if table is None:
        return None
    _check_table(table, _EARLY_STOP, source, "early_stop.")
    if "patience" not in table:
        raise JobError(f"{source}: missing key 'early_stop.patience' (iterations without improvement before the run stops)")
    patience = _positive(table["patience"], "early_stop.patience", source)
    tolerance = float(table.get("tolerance", 0.0))
    if tolerance < 0:
        raise JobError(f"{source}: key 'early_stop.tolerance' must be >= 0 (in the objective's units), got {tolerance:g}")
    return EarlyStop(patience, tolerance)


def override(job: Job, *, population: int | None = None, sim_steps: int | None = None,
             seed: int | None = None, early_stop: bool | None = None) -> Job:
    """The job with its population (every method's: a method table's own population
    goes), budget in simulator steps or seed replaced, or (``early_stop=False``) its
    ``[early_stop]`` removed (benchmarks compare fixed budgets), validated again. The
    changes are in ``job.raw``, so they reach job.json and the resume fingerprint."""
    raw = dict(job.raw)
    if early_stop is False:
        raw.pop("early_stop", None)
    if population is not None:
        raw["population"] = population
        for table in METHODS:
            if isinstance(raw.get(table), dict) and "population" in raw[table]:
                raw[table] = {k: v for k, v in raw[table].items() if k != "population"}
    if sim_steps is not None:
        raw["budget"] = {"sim_steps": sim_steps}
    if seed is not None:
        raw["seed"] = seed
    return from_raw(raw, job.source, job.folder)


def load(path: str | Path) -> Job:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise JobError(f"{path}: cannot read ({err.strerror})") from None
    except UnicodeDecodeError:
        raise JobError(f"{path}: not a job file (not UTF-8 text)") from None
    return loads(text, str(path), str(path.parent))


# --------------------------------------------------------------------------- building


def start_config(job: Job) -> CPGConfig:
    """The start gait: a built-in gait name (the job's robot's, e.g. the salamander's
    ``walk``, phase model; else the hexapod's, as the job's model, default phase), or a
    params file relative to the job file (its model must be the job's, if it names one);
    with the job's ``[hidden]`` oscillators appended and its ``[[feedback]]`` terms (if
    any) added."""
    config = _start_file(job)
    if job.hidden is not None and config.model != "phase":
        raise JobError(f"{job.source}: key 'hidden' adds phase-model oscillators; the start is model '{config.model}'")
    config = config if job.hidden is None else with_hidden(config, job.hidden, job.source)
    items = job.raw.get("feedback")
    if items is None:
        return config
    if config.model != "phase":
        raise JobError(f"{job.source}: key 'feedback' adds terms to the phase model's equations; the start is model '{config.model}'")
    if config.params.feedback is not None:
        raise JobError(f"{job.source}: key 'feedback': the start '{job.start}' has feedback terms already; give them in one place")
    try:
        fb = feedback_mod.from_list(items, tuple(config.joints), job.source)
    except InputError as err:
        raise JobError(str(err).replace("field 'feedback", "key 'feedback", 1)) from None
    return params_mod.validate(config.replace(params=config.params._replace(feedback=fb)), job.source)


def _start_file(job: Job) -> CPGConfig:
    from cpgjax import robots

    try:
        robot = robots.get_robot(job.robot)
    except InputError:  # robot "cpg", or a typo the objective reports
        robot = None
    if robot is not None and job.start in robot.gaits and (job.model or "phase") == "phase":
        return robot.gait(job.start)
    if job.start in gaits.BUILTIN:
        try:
            return gaits.hexapod_gait(job.start, model=job.model or "phase")
        except InputError as err:
            raise JobError(f"{job.source}: key 'model': {err}") from None
    path = Path(job.folder) / job.start
    if not path.exists():
        names = robot.gaits if robot is not None else gaits.BUILTIN
        raise JobError(f"{job.source}: key 'start' = '{job.start}' is neither a built-in gait ({', '.join(names)}) nor a file")
    try:
        config = params_mod.load(path)
    except InputError as err:
        raise JobError(f"{job.source}: key 'start': {err}") from None
    if job.model is not None and config.model != job.model:
        raise JobError(f"{job.source}: key 'start': {path} is for model '{config.model}', the job's key 'model' says '{job.model}'")
    return config


def _entry_index(field: str, kind: str, entry: str, joints: tuple[str, ...], key: str, source: str) -> tuple[tuple[int, ...], float]:
    sign = 1.0
    text = entry.strip()
    if text.startswith("-"):
        sign, text = -1.0, text[1:].strip()
    where = {j: i for i, j in enumerate(joints)}
    if field == "gain":  # entries name feedback terms, not joints (make_space passes their names)
        if text not in where:
            raise JobError(f"{source}: key '{key}' names feedback term '{text}', not one of {', '.join(joints)}")
        return (where[text],), sign
    if kind == "vector":
        if text not in where:
            raise JobError(f"{source}: key '{key}' names joint '{text}', not one of {', '.join(joints)}")
        return (where[text],), sign
    if kind == "matrix":
        i, sep, j = text.partition("<")
        i, j = i.strip(), j.strip()
        if not sep or i not in where or j not in where:
            raise JobError(f"{source}: key '{key}' entry '{entry}' must be 'TO<FROM' with joints from {', '.join(joints)}")
        return (where[i], where[j]), sign
    raise JobError(f"{source}: key '{key}' is not allowed: '{field}' is a scalar")


def for_method(job: Job, method: str | None = None) -> Job:
    """The job as ``method`` (default the job's own) runs it: that method's table may set
    its own ``population`` (each method tuned separately, docs/optimize.md)."""
    method = job.method if method is None else method
    table = job.raw.get(method, {}) if method in METHODS else {}
    return dataclasses.replace(job, method=method, population=table.get("population", job.population))


def constrain(job: Job) -> str:
    """How the job's method keeps bounds: its table's ``constrain``, else the default."""
    if job.method == "hybrid":
        return "project"  # the hybrid searches the unit box (cpgjax.optim.hybrid)
    if job.method == "auto":  # not a method yet: the space's size is all auto asks of it
        return "reparam"
    table = job.raw.get(job.method, {})
    return table.get("constrain", CONSTRAIN_DEFAULT[job.method])


def hidden_oscillators(job: Job, start: CPGConfig) -> tuple[str, ...]:
    """The start's oscillators that drive nothing: after the robot's (cpgjax.robots), or
    for robot "cpg" after the target gait's (its objectives score those)."""
    if job.robot == "cpg":
        return tuple(start.joints[len(gaits.HEXAPOD_JOINTS):])
    from cpgjax import robots

    try:
        return robots.get_robot(job.robot).hidden(start)
    except InputError:  # an unknown robot: the objective names it
        return ()


def make_space(job: Job, start: CPGConfig):
    from cpgjax.optim.space import Variable, make_space as _make

    joints = start.joints
    n = len(joints)
    hidden = set(hidden_oscillators(job, start))
    variables = []
    seen: dict[tuple, str] = {}
    for k, v in enumerate(job.vary):
        key = f"vary[{k}]"
        lo, hi = v.bounds
        if v.param not in _model_fields(start.model):
            raise JobError(f"{job.source}: key '{key}.param' = '{v.param}' is not a parameter of model '{start.model}' "
                           f"(the start's; choose from {', '.join(_model_fields(start.model))})")
        kind = _kind(start.model, v.param)
        if v.param in drive_mod.FIELDS and start.params.drive is None:
            raise JobError(f"{job.source}: key '{key}.param' = '{v.param}' is a drive-map coefficient, but the start "
                           f"'{job.start}' has no drive maps (start from a cpgjax.params/2 file with a 'drive' object)")
        names = joints
        if v.param == "gain":
            if start.params.feedback is None:
                raise JobError(f"{job.source}: key '{key}.param' = 'gain' varies feedback gains, but the start "
                               f"'{job.start}' has no feedback terms (add [[feedback]] tables or start from a params file with them)")
            names = start.params.feedback.names
        lim_lo, lim_hi = _limits(start.model, v.param)
        if lo < lim_lo or hi > lim_hi:
            raise JobError(f"{job.source}: key '{key}.bounds' [{lo:g}, {hi:g}] leaves the valid range [{lim_lo:g}, {lim_hi:g}] of '{v.param}'")
        if v.entries is None:
            if v.param == "gain":
                entries = [((i,), 1.0, names[i]) for i in range(len(names))]
            elif kind == "scalar":
                entries = [((), 1.0, v.param)]
            elif v.param in _OUTPUT_ONLY:  # a hidden oscillator's offset drives nothing
                entries = [((i,), 1.0, joints[i]) for i in range(n) if joints[i] not in hidden]
            elif kind == "vector":
                entries = [((i,), 1.0, joints[i]) for i in range(n)]
            else:
                entries = [((i, j), 1.0, f"{joints[i]}<{joints[j]}") for i in range(n) for j in range(n) if i != j]
        else:
            entries = [(*_entry_index(v.param, kind, e, names, f"{key}.entries", job.source), e.strip()) for e in v.entries]
        for idx, sign, label in entries:
            if v.param in _OUTPUT_ONLY and joints[idx[0]] in hidden:
                raise JobError(f"{job.source}: key '{key}.entries' varies {v.param}[{joints[idx[0]]}], the offset of a hidden "
                               "oscillator: it drives no actuator, so the objective cannot depend on it")
            if sign < 0 and (-hi < lim_lo or -lo > lim_hi):
                raise JobError(f"{job.source}: key '{key}.bounds' negated for '{label}' leaves the valid range of '{v.param}'")
            if (v.param, idx) in seen:
                raise JobError(f"{job.source}: key '{key}.entries' sets {v.param}[{label}], which {seen[(v.param, idx)]} already sets")
            seen[(v.param, idx)] = key
        if v.tied:
            labels = ",".join(label for _, _, label in entries)
            variables.append(Variable(v.param, tuple(e[0] for e in entries), tuple(e[1] for e in entries), lo, hi, f"{v.param}[{labels}]" if kind != "scalar" else v.param))
        else:
            for idx, sign, label in entries:
                variables.append(Variable(v.param, (idx,), (sign,), lo, hi, f"{v.param}[{label}]" if kind != "scalar" else v.param))
    if getattr(start.params, "drive", None) is not None:
        _check_thresholds(job, start, variables)
    return _make(start.params, variables, constrain(job))


def _check_thresholds(job: Job, start: CPGConfig, variables) -> None:
    """Every point of the box must keep each oscillator's d_lo below its d_hi (else a
    search could end on a best.json that no params file accepts)."""
    import numpy as np

    lowest = {f: np.asarray(getattr(start.params.drive, f), float).copy() for f in ("d_lo", "d_hi")}
    highest = {f: a.copy() for f, a in lowest.items()}
    for var in variables:
        if var.field in lowest:
            for (i,), s in zip(var.index, var.sign):
                lowest[var.field][i], highest[var.field][i] = sorted((s * var.lo, s * var.hi))
    top_lo, bottom_hi = highest["d_lo"], lowest["d_hi"]
    for i in np.flatnonzero(top_lo > bottom_hi - drive_mod.MIN_SPAN):
        raise JobError(f"{job.source}: key 'vary': the bounds let d_lo of '{start.joints[i]}' reach {top_lo[i]:g}, "
                       f"not below the lowest d_hi {bottom_hi[i]:g}: the thresholds must stay ordered")


# --------------------------------------------------------------------------- running

# Files a run writes; --force removes exactly these, nothing else in the folder.
OUTPUTS = ("job.json", "log.jsonl", "checkpoint.npz", "best.json", "summary.json", "objective.png", "gait.png", "trajectory.png")
# Keys that change where or how often a run writes, not what it computes.
_NOT_FINGERPRINTED = ("name", "output", "cache_dir", "checkpoint_every", "distributed")


@dataclasses.dataclass(frozen=True)
class JobOutcome:
    out: Path
    best: CPGConfig
    best_value: float
    start_value: float | None
    iterations: int
    sim_steps: int
    resumed_from: int
    summary: dict


def locked_init(start: CPGConfig, params: CPGParams, warmup: float) -> "CPGState":
    """The start's initial state, with phases moved onto the pattern ``params`` locks into
    after ``warmup`` seconds of CPG alone (the search evaluated that pattern, so the
    exported gait should start on it). Phases are relative to the first oscillator;
    amplitudes and offsets stay at the start's (the robot ramps up from rest). A model
    without a phase variable keeps the start's state."""
    import jax
    import numpy as np

    from cpgjax import network
    from cpgjax.oscillators import MODELS, has_phase

    m = MODELS[start.model]
    if warmup <= 0 or not has_phase(m):
        return start.init
    traj = network.simulate(start.replace(params=params), warmup)
    phi = np.asarray(network.phase(traj.state)[-1], float)
    rel = np.mod(phi - phi[0] + np.pi, 2 * np.pi) - np.pi
    return jax.tree.map(lambda a: np.asarray(a, float), m.set_phase(start.init, rel))


def _metrics(rep: dict) -> dict:
    return {k: v for k, v in rep.items() if k != "xy" and isinstance(v, (int, float, bool, str))}


def fingerprint(job: Job) -> dict:
    return {k: v for k, v in job.raw.items() if k not in _NOT_FINGERPRINTED} | {"method": job.method}


def build(job: Job):
    """Start config, search space and objective of a job (no search yet)."""
    from cpgjax.optim import objective as objectives

    start = start_config(job)
    space = make_space(job, start)
    if job.terms:
        if start.params.drive is None:
            raise JobError(f"{job.source}: key 'levels' needs a start with drive maps, but '{job.start}' has none "
                           "(start from a cpgjax.params/2 file with a 'drive' object)")
        objective = objectives.build_terms(job.robot, job.terms, start, job.options, job.seed, job.source)
    else:
        objective = objectives.build(job.robot, job.objective, job.horizon, start, job.options, job.seed, job.source)
    return start, space, objective


def budget_iterations(job: Job, steps_per_eval: int) -> int:
    """Iterations the budget buys: every method spends population x steps per iteration."""
    if job.budget_iterations is not None:
        return job.budget_iterations
    return max(1, job.budget_sim_steps // (job.population * steps_per_eval))


def _gradient_config(job: Job, iterations: int, **changes):
    from cpgjax.optim import gradient

    g = {k: v for k, v in job.gradient.items() if k not in ("constrain", "population")}
    options = tuple(sorted(g.pop("options", {}).items()))
    return gradient.GradientConfig(**(g | changes), options=options, schedule_steps=iterations)


def hybrid_switch(job: Job, iterations: int) -> int:
    """The iteration at which the hybrid turns from CMA-ES to the gradient."""
    frac = job.raw.get("hybrid", {}).get("switch_fraction", 0.5)
    return min(max(1, round(frac * iterations)), max(iterations - 1, 1))


def make_method(job: Job, space, iterations: int):
    from cpgjax.optim import cmaes, gradient, hybrid, random_search

    if job.method == "gradient":
        try:
            return gradient.make(_gradient_config(job, iterations), space)
        except JobError as err:
            raise JobError(f"{job.source}: key 'gradient': {err}") from None
    if job.method == "hybrid":
        table = job.raw.get("hybrid", {})
        switch = hybrid_switch(job, iterations)
        g = _gradient_config(job, max(iterations - switch, 1), learning_rate=table.get("learning_rate", 0.05))
        try:
            return hybrid.make(hybrid.HybridConfig(switch, table.get("sigma", 1.0), g), space, job.population)
        except JobError as err:
            raise JobError(f"{job.source}: key 'hybrid': {err}") from None
    if job.method == "sep_cmaes":
        sigma = job.raw.get("sep_cmaes", {}).get("sigma", 1.0 if space.mode == "reparam" else 0.15)
        return cmaes.make(cmaes.CMAESConfig(sigma=sigma), space, job.population, name="sep_cmaes")
    if job.method == "cmaes":
        # sigma 1 is about a quarter of each range through the sigmoid; in the unit box, 0.3
        # let CMA-ES sample outside the box so often that it stalled on the flat clipped
        # faces (tests), 0.15 did not
        sigma = job.cmaes.get("sigma", 1.0 if space.mode == "reparam" else 0.15)
        return cmaes.make(cmaes.CMAESConfig(sigma=sigma), space, job.population)
    return random_search.make(space)


def resolve_auto(job: Job, space, objective):
    """``method = "auto"``: the job as the method the rule picks (cpgjax.optim.auto), and
    the choice with its reason; a job that names its method comes back as it is."""
    if job.method != "auto":
        return job, None
    from cpgjax.optim import auto

    choice = auto.choose(space.dim, job.population, objective.differentiable)
    return for_method(job, choice.method), choice


def check_output(out: Path, resume: bool, force: bool) -> None:
    """The checks of :func:`prepare_output` that need no lock and write nothing."""
    if resume and force:
        raise JobError("--resume and --force contradict each other: continue the run or replace it, not both")
    if out.exists() and not out.is_dir():
        raise JobError(f"{out}: output path exists and is not a folder")


def prepare_output(out: Path, resume: bool, force: bool) -> None:
    """Refuse to overwrite a previous run unless asked to continue it or replace it.
    Called holding the folder's lock (:mod:`cpgjax.runlock`), whose file does not count,
    so it also clears what a killed writer left: half-written temporaries."""
    from cpgjax import runlock

    check_output(out, resume, force)
    if out.exists() and any(p.name != runlock.LOCK for p in out.iterdir()) and not (resume or force):
        raise JobError(f"{out}: output folder exists and is not empty; pass --resume to continue it or --force to overwrite it")
    if force:
        for name in OUTPUTS:
            (out / name).unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    for name in OUTPUTS:  # atomic writes' temporaries (cpgjax._io), left by a kill
        for tmp in out.glob(f".{name}.*.tmp"):
            tmp.unlink(missing_ok=True)


def run_job(job: Job, out: str | Path | None = None, **kwargs) -> JobOutcome:
    """Run a job end to end: search, checkpoints, ``best.json``, ``summary.json`` and figures.

    Args:
      out: output folder (default: the job's ``output``).
      iterations: run this many iterations instead of what the budget buys (the
        learning-rate schedule still spans the budget, so that a shorter run is a
        prefix of the full one).
      method: override the job's method (same budget, same objective).
      callback: called with each iteration's :class:`~cpgjax.optim.Progress`.
      stop: asked between iterations; true checkpoints and raises
        :class:`~cpgjax.optim.harness.Stopped` (the CLI's SIGINT/SIGTERM).
      mesh: device mesh (default: all devices).

    The output folder is locked for the run (:mod:`cpgjax.runlock`): a second run into
    it is refused, naming the process that holds it.
    """
    with contextlib.ExitStack() as held:  # the folder's lock, until the run returns or raises
        return _run_job(job, out, held=held, **kwargs)


def _run_job(
    job: Job,
    out: str | Path | None = None,
    *,
    held: contextlib.ExitStack,
    iterations: int | None = None,
    resume: bool = False,
    force: bool = False,
    method: str | None = None,
    callback: Callable | None = None,
    stop: Callable[[], bool] | None = None,
    plots: bool = True,
    mesh=None,
) -> JobOutcome:
    import json

    import jax
    import numpy as np

    from cpgjax import network, runlock
    from cpgjax._io import atomic_write_text
    from cpgjax.optim import harness, report
    from cpgjax.optim.space import decode, encode, values
    from cpgjax.plots import plot_cpg

    if method is not None:
        if method not in CHOICES:
            raise JobError(f"method '{method}' is not one of {', '.join(CHOICES)}")
    job = for_method(job, method)
    out = Path(job.output if out is None else out)
    start, space, objective = build(job)
    job, choice = resolve_auto(job, space, objective)
    if choice is not None:
        space = make_space(job, start)  # the chosen method's way of keeping bounds
    planned = budget_iterations(job, objective.steps_per_eval)
    n_iter = planned if iterations is None else iterations
    mesh = harness.device_mesh() if mesh is None else mesh
    if job.population % mesh.size:
        raise JobError(f"{job.source}: key 'population' = {job.population} must be a multiple of the {mesh.size} devices it is sharded over")
    m = make_method(job, space, planned)
    store = harness.RunStore(out)
    if store.writer:  # with several processes only process 0 touches the folder
        check_output(out, resume, force)
        held.enter_context(runlock.hold(out))
        prepare_output(out, resume, force)
    if store.writer:
        atomic_write_text(out / "job.json", json.dumps({"source": job.source, **job.raw}, indent=1) + "\n")
    start_z = encode(space, start.params)
    result = harness.search(
        m, space, objective, start_z,
        population=job.population, iterations=n_iter, seed=job.seed, store=store, resume=resume,
        fingerprint=fingerprint(job), checkpoint_every=job.checkpoint_every, mesh=mesh, callback=callback,
        early_stop=early_stop(job.raw, job.source), interrupted=stop,
    )
    best_params = jax.tree.map(lambda a: np.asarray(a, float), jax.device_get(decode(space, result.best_z)))
    best = start.replace(params=best_params, init=locked_init(start, best_params, objective.warmup))
    start_report = objective.report(start)
    best_report = objective.report(best)
    start_value = float(start_report["value"])
    summary = {
        "job": job.name,
        "source": job.source,
        "robot": job.robot,
        "objective": job.objective,
        "description": objective.description,
        "method": job.method,
        **({"auto": choice._asdict()} if choice is not None else {}),
        "population": job.population,
        "seed": job.seed,
        "iterations": result.iterations,
        "budget_iterations": planned,
        "stopped_early": result.stopped,
        "sim_steps": result.sim_steps,
        "steps_per_eval": objective.steps_per_eval,
        "step_convention": "forward simulator steps; a gradient evaluation is counted at its forward steps (backward cost reported by benchmarks)",
        "best_value": result.best_f,
        "start_value": start_value,
        "best_over_start": result.best_f / start_value if np.isfinite(start_value) and start_value > 0 else None,
        "restarted_members": int(sum(line.get("n_bad", 0) for line in result.history)),
        "variables": dict(zip(space.labels, np.asarray(jax.device_get(values(space, result.best_z)), float).tolist())),
        "start_metrics": _metrics(start_report),
        "best_metrics": _metrics(best_report),
        "exported_value": float(best_report["value"]),
        "resumed_from": result.resumed_from,
        "devices": mesh.size,
    }
    meta = {"optimized_by": "cpgjax optimize", **{k: summary[k] for k in ("job", "robot", "objective", "method", "best_value", "iterations", "sim_steps", "seed")}}
    meta["exported_value"] = float(best_report["value"])
    best = params_mod.validate(best.replace(name=job.name, meta=meta), "best params")
    if store.writer:
        params_mod.save(best, out / "best.json")
        atomic_write_text(out / "summary.json", json.dumps(summary, indent=1) + "\n")
        if plots:
            history = store.read_log()
            report.plot_objective(out / "objective.png", {job.method: history}, title=f"{job.name}: {objective.description}", unit=objective.unit)
            # The joint traces the robot follows while it is scored: after the warm-up.
            traj = network.simulate(best, objective.warmup + job.horizon)
            keep = traj.t >= objective.warmup - 1e-9
            traj = jax.tree.map(lambda a: a[keep], traj)
            plot_cpg(out / "gait.png", best.replace(name=f"{job.name} (after {objective.warmup:g} s warm-up)" if objective.warmup else job.name), traj)
            if "xy" in best_report:
                paths = {f"start gait ({job.start})": start_report["xy"], "best (as exported)": best_report["xy"]}
                report.plot_trajectory(out / "trajectory.png", paths, title=f"{job.name}: body path")
    return JobOutcome(out, best, result.best_f, start_value, result.iterations, result.sim_steps, result.resumed_from, summary)
