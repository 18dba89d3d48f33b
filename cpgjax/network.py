"""One network step, and rollouts over a schedule of commands and perturbations.

Everything here is a pure function of explicit pytrees, so callers can ``jit``,
``vmap`` and ``grad`` it. A rollout is one ``lax.scan``; a schedule is data (an
index of the parameter set active at each step, a state kick added before each
step, and, for params with drive maps, the drive each step runs at), so switching
gaits, perturbing the state or changing the drive does not recompile.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax import drive as drive_mod
from cpgjax import feedback, integrate
from cpgjax.errors import InputError, ParamsError
from cpgjax.oscillators import MODELS, has_phase, is_map, model_of
from cpgjax.params import MAX_STATE, CPGConfig, CPGParams, CPGState, numbers_only

# Steps one rollout may take: 27.8 h at the seed's T = 0.01 s, about 0.6 GB of float32
# trajectory for 3 oscillators.
MAX_STEPS = 10_000_000
MAX_SEED = 2**32 - 1


def _model(model: str):
    try:
        return MODELS[model]
    except KeyError:
        raise InputError(f"unknown oscillator model '{model}' (choose from {', '.join(MODELS)})") from None


def step(params: CPGParams, state: CPGState, dt, method: str = "euler", model: str | None = None, drive=None,
         readings=None) -> CPGState:
    """Advance the network by ``dt`` seconds (the model's Params and State pytrees;
    ``model`` defaults to the one ``params`` belong to); params with drive maps run
    at ``drive`` (held over the step), params without ignore it. ``readings``: (K,)
    sensor readings, one per feedback term of ``params.feedback`` (held over the step,
    :mod:`cpgjax.feedback`); None runs open loop (the CPG alone has nothing to sense).

    A map model (Rulkov) advances one iteration of its own rule; ``dt`` then only
    labels time, and ``method`` must be the default.
    """
    model = model_of(params) if model is None else model
    m = _model(model)
    if not isinstance(state, m.State):
        raise InputError(f"the state is of model '{model_of(state)}', the params of model '{model}'")
    if is_map(m):
        if method != "euler":
            raise InputError(f"model '{model}' is a discrete map: it has its own step rule, not integration method '{method}'")
        return m.step(params, state)
    if hasattr(params, "drive"):  # only the phase model has drive maps
        params = drive_mod.at(params, drive)
    f = functools.partial(m.derivative, params)
    fb = getattr(params, "feedback", None)
    if fb is not None and readings is not None:
        f = feedback.closed(f, fb, readings, params)
    return integrate.get(method)(f, state, dt)


def output(state: CPGState, model: str | None = None):
    """Joint set-points, rad (``model`` defaults to the one ``state`` belongs to)."""
    return _model(model_of(state) if model is None else model).output(state)


def phase(state: CPGState):
    """The units' phases, rad, (..., N); NaN for a model without a phase variable
    (neurons: their cycle has no angle to read)."""
    m = MODELS[model_of(state)]
    if not has_phase(m):
        return jnp.full_like(m.output(state), jnp.nan)
    return m.phase(state)


def shift(state: CPGState, delta) -> CPGState:
    """The state moved along its cycle so that the first unit's phase is ``delta``
    (relative phases and amplitudes kept): how a simulation spreads its starts. A
    model without a phase comes back unchanged (:func:`check_starts` allows it one
    start)."""
    m = MODELS[model_of(state)]
    return m.shift(state, delta) if has_phase(m) else state


def check_starts(model: str, n_starts: int) -> None:
    """Several starts shift the phase (:func:`shift`): refused, in one line, for models without one."""
    if n_starts > 1 and not has_phase(_model(model)):
        raise InputError(f"model '{model}' has no phase variable to spread {n_starts} starts over the cycle: use one start (n_starts = 1)")


class Schedule(NamedTuple):
    """Commands over a rollout of ``n`` steps, as arrays.

    Attributes:
      index: (n,) int, which of the stacked parameter sets drives step k.
      kick: CPGState of (n, N) arrays, added to the state just before step k.
      drive: (n,) the drive step k runs at (params with drive maps), or None.
    """

    index: jax.Array
    kick: CPGState
    drive: jax.Array | None = None


class Trajectory(NamedTuple):
    """A rollout: ``n + 1`` samples, the first being the initial state."""

    t: jax.Array  # (n+1,) s
    state: CPGState  # each (n+1, N)
    theta: jax.Array  # (n+1, N) rad
    drive: np.ndarray | None = None  # (n+1,) the drive at each sample (host-side), if any


def rollout(
    params: CPGParams,
    init: CPGState,
    dt,
    n_steps: int,
    *,
    schedule: Schedule | None = None,
    method: str = "euler",
    model: str | None = None,
) -> Trajectory:
    """Integrate ``n_steps`` steps of ``dt``.

    Without a schedule, ``params`` is one parameter set. With one, every leaf of
    ``params`` has a leading axis K and ``schedule.index`` picks the set per step.
    """
    model = model_of(params) if model is None else model
    out = _model(model).output

    def body(state, xs):
        d = None
        if schedule is None:
            p = params
        else:
            k, kick, d = xs
            p = jax.tree.map(lambda a: a[k], params)
            state = jax.tree.map(jnp.add, state, kick)
        new = step(p, state, dt, method, model, d)
        return new, (new, out(new))

    xs = None if schedule is None else (schedule.index, schedule.kick, schedule.drive)
    _, (states, theta) = jax.lax.scan(body, init, xs, length=n_steps)
    states = jax.tree.map(lambda a0, a: jnp.concatenate([jnp.asarray(a0, a.dtype)[None], a]), init, states)
    t = jnp.arange(n_steps + 1) * dt
    theta = jnp.concatenate([out(jax.tree.map(lambda a: a[0], states))[None], theta])
    return Trajectory(t=t, state=states, theta=theta)


# --------------------------------------------------------------------------- host-side schedules


@dataclasses.dataclass(frozen=True)
class Switch:
    """From ``time`` (s) on, the network runs with ``params`` (the state carries over)."""

    time: float
    params: CPGParams


@dataclasses.dataclass(frozen=True)
class Perturbation:
    """At ``time`` (s), add ``delta[field]`` (arrays of N) to the state's fields."""

    time: float
    delta: Mapping[str, Sequence[float]]


def check_steps(seconds: float, dt: float, what: str = "seconds") -> int:
    """Steps of ``dt`` in ``seconds``; ParamsError past :data:`MAX_STEPS` (a run that
    long cannot be held in memory, and is a unit mistake more often than a wish)."""
    n_steps = int(round(seconds / dt))
    if n_steps > MAX_STEPS:
        raise ParamsError(f"{what} = {seconds:g} s is {n_steps:g} steps of {dt:g} s: more than the {MAX_STEPS:,} a run may take")
    return n_steps


def check_seed(seed, what: str = "seed") -> int:
    """A seed as a random key holds it: jax.random keeps 32 bits, so 2**32 would give
    the run of seed 0 and -1 that of 2**32 - 1, silently."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"{what} must be an integer from 0 to {MAX_SEED}, got {seed!r}")
    return int(seed)


def _step_index(time: float, dt: float, n_steps: int, what: str) -> int:
    if not np.isfinite(time) or time < 0:
        raise ParamsError(f"{what} time must be a finite number of seconds >= 0, got {time}")
    k = int(round(time / dt))
    if k > n_steps:
        raise ParamsError(f"{what} at t = {time:g} s is after the end of the run ({n_steps * dt:g} s)")
    return k


def build_schedule(
    base: CPGParams,
    n: int,
    dt: float,
    n_steps: int,
    switches: Sequence[Switch] = (),
    perturbations: Sequence[Perturbation] = (),
    drive: drive_mod.Command | None = None,
    default_drive: float | None = None,
    state_type: type = CPGState,
) -> tuple[CPGParams, Schedule]:
    """Turn switches, perturbations and a drive command into stacked params and a
    :class:`Schedule`. Params with drive maps run at ``drive`` (else at
    ``default_drive`` throughout); params without must not be given a drive.
    ``state_type`` is the model's State, whose fields a perturbation may name."""
    switches = sorted(switches, key=lambda s: s.time)
    sets = [base] + [s.params for s in switches]
    maps = [getattr(s, "drive", None) is None for s in sets]  # only the phase model has drive maps
    if any(m != maps[0] for m in maps):
        raise ParamsError("a switch must keep the drive maps' presence: all parameter sets have drive maps or none does")
    stacked = jax.tree.map(lambda *a: np.stack([np.asarray(x, float) for x in a]), *sets)
    index = np.zeros(n_steps, np.int32)
    for i, s in enumerate(switches, start=1):
        index[_step_index(s.time, dt, n_steps, "switch"):] = i
    kick = {f: np.zeros((n_steps, n)) for f in state_type._fields}
    for p in perturbations:
        k = _step_index(p.time, dt, n_steps, "perturbation")
        for field, delta in p.delta.items():
            if field not in kick:
                raise ParamsError(f"perturbation names unknown state field '{field}' (choose from {', '.join(state_type._fields)})")
            try:
                delta = np.asarray(delta if numbers_only(delta) else None, float)
            except (TypeError, ValueError, OverflowError):
                delta = np.full(0, np.nan)
            if delta.shape != (n,) or not np.all(np.abs(delta) <= MAX_STATE):
                raise ParamsError(f"perturbation of '{field}' must be {n} finite numbers within +-{MAX_STATE:g}")
            if k < n_steps:
                kick[field][k] += delta
    return stacked, Schedule(index=index, kick=state_type(**kick), drive=drive_steps(base, n_steps, dt, drive, default_drive))


def drive_steps(params: CPGParams, n_steps: int, dt: float, drive: drive_mod.Command | None,
                default_drive: float | None) -> np.ndarray | None:
    """The drive of each step: the command's, else the default; None for params
    without drive maps (which keeps their compiled program the drive-free one)."""
    if getattr(params, "drive", None) is None:
        if drive is not None:
            raise ParamsError("a drive was given but these params have no drive maps (a cpgjax.params/2 file with a 'drive' object)")
        return None
    if drive is None:
        if default_drive is None:
            raise ParamsError("these params have drive maps: give a drive (a number, or a schedule over time)")
        drive = drive_mod.constant_command(default_drive)
    return drive_mod.per_step(drive, n_steps, dt)


@functools.partial(jax.jit, static_argnames=("n_steps", "method", "model"))
def _rollout_jit(params, init, dt, n_steps, schedule, method, model):
    return rollout(params, init, dt, n_steps, schedule=schedule, method=method, model=model)


def simulate(
    config: CPGConfig,
    seconds: float,
    switches: Sequence[Switch] = (),
    perturbations: Sequence[Perturbation] = (),
    method: str = "euler",
    model: str | None = None,
    drive: drive_mod.Command | None = None,
) -> Trajectory:
    """Run a params file's network for ``seconds`` (jitted; float32 unless x64 is on).
    ``model`` defaults to the one the config names. Params with drive maps run at
    ``drive`` (a :class:`cpgjax.drive.Command`), by default at the config's default drive."""
    model = config.model if model is None else model
    if not np.isfinite(seconds) or seconds <= 0:
        raise ParamsError(f"seconds must be a positive finite number, got {seconds}")
    n_steps = check_steps(seconds, config.T)
    if n_steps < 1:
        raise ParamsError(f"seconds = {seconds:g} is shorter than one step (T = {config.T:g} s)")
    integrate.get(method)
    _model(model)
    stacked, schedule = build_schedule(config.params, config.n, config.T, n_steps, switches, perturbations,
                                       drive, config.default_drive, type(config.init))
    traj = _rollout_jit(stacked, config.init, config.T, n_steps, schedule, method, model)
    # Time on the host in float64, so that a float32 run still labels samples exactly.
    t = np.arange(n_steps + 1) * config.T
    d = None
    if schedule.drive is not None:
        d = (drive or drive_mod.constant_command(config.default_drive)).at(t)
    return jax.tree.map(np.asarray, traj)._replace(t=t, drive=d)
