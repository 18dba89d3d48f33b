"""The evaluation protocol: what ``cpgjax evaluate`` prints (:func:`evaluate`),
``cpgjax grad`` differentiates (:func:`grad`) and a search climbs (:func:`make_objective`),
over rollouts of :mod:`cpgjax.sim.scan` (see docs/sim.md):

1. the CPG runs alone from the config's initial state for ``warmup`` seconds
   (default 10 s), so that amplitudes have ramped up and phases have locked: the
   objective measures the gait, not the seed's 0-to-R amplitude ramp;
2. ``n_starts`` starts each shift all phases so that the first oscillator's phase is
   the start's cycle phase (stratified over [0, 2 pi), jittered by ``seed``): the
   robot starts at evenly spread points of its cycle, with the locked phase
   differences kept;
3. the robot is placed with its joints at the first set-points and its lowest foot
   on the floor, and CPG + physics run for ``seconds``;
4. metrics are averaged over the starts; the objective is a named metric, higher is
   better (:data:`cpgjax.objectives.OBJECTIVES`).

Params with drive maps (:mod:`cpgjax.drive`) run at a drive command whose time counts
from the end of the warm-up, like pushes; the warm-up runs at the command's drive at
t = 0. Networks may have more oscillators than the robot has actuators: the registry's
oscillators come first and drive the actuators, the rest (hidden oscillators) only
couple (:meth:`cpgjax.robots.Robot.check_config`).
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax import drive as drive_mod
from cpgjax import network, objectives
from cpgjax.errors import InputError
from cpgjax.media import default_medium, world_medium
from cpgjax.params import CPGConfig, CPGParams, CPGState
from cpgjax.robots import Robot
from cpgjax.sim.plant import DEFAULT_T, Plant, _whole_steps, check_differentiable, foot_names, load_plant
from cpgjax.sim.scan import Events, Push, SimOut, build_events, initial_data, rollout, warm_up

# CPG-only seconds before physics: the seed's couplings (0.5/s times r = 0.21 rad for
# the middle oscillator) pull phases together at about 0.1/s, so 10 s moves them most
# of the way to the lock a params set asks for; phi then shapes the gait it tests.
DEFAULT_WARMUP = 10.0
DEFAULT_STARTS = 16
MAX_STARTS = 65536  # starts of one evaluation, a vmap batch: more is a typo, not a protocol


def phase_shifts(seed: int, n_starts: int, dtype=jnp.float32):
    """The cycle phase each start begins at, rad: stratified over [0, 2 pi) (one in each
    of n_starts equal bins, jittered within it by ``seed``), so the mean over starts of
    a periodic function of the start phase is close to its cycle average."""
    if not 1 <= n_starts <= MAX_STARTS:
        raise InputError(f"n_starts must be from 1 to {MAX_STARTS}, got {n_starts}")
    u = jax.random.uniform(jax.random.PRNGKey(network.check_seed(seed)), (n_starts,), dtype)
    return (jnp.arange(n_starts, dtype=dtype) + u) * (2 * jnp.pi / n_starts)


def run_starts(plant: Plant, params: CPGParams, init: CPGState, shifts, n_steps: int, n_warm: int,
               events: Events | None = None, model=None, **rollout_kw) -> SimOut:
    """The evaluation protocol's rollouts, one per phase shift; SimOut leaves get a
    leading axis of len(shifts). They run in the robot's medium
    (:func:`cpgjax.media.default_medium`) unless ``rollout_kw`` names one."""

    warm = warm_up(params, init, plant.T, n_warm, None if events is None or events.drive is None else events.drive[0])
    rollout_kw.setdefault("medium", default_medium(plant))

    def one(shift):
        state = warm
        # Re-reference the phases so the first oscillator starts at ``shift``: where in
        # its cycle a start begins then does not depend on omega through the warm-up
        # (which would add a spurious, noisy term to d objective / d omega).
        state = network.shift(state, shift)
        data = initial_data(plant, network.output(state), model, phi0=network.phase(state))
        return rollout(plant, params, state, data, n_steps, events, model, **rollout_kw)[2]

    return jax.vmap(one)(shifts)


def batch_metrics(plant: Plant, outs: SimOut) -> dict:
    """Per-start metrics (arrays of n_starts)."""
    return jax.vmap(lambda o: objectives.metrics(o, plant.mass, plant.T, plant.robot.fall_up_z))(outs)


def _check_objective(objective: str) -> None:
    if objective not in objectives.OBJECTIVES:
        raise InputError(f"unknown objective '{objective}' (choose from {', '.join(objectives.OBJECTIVES)})")


def _as_params(params: CPGParams, dtype) -> CPGParams:
    return jax.tree.map(lambda a: jnp.asarray(a, dtype), params)


def _as_events(events: Events | None, dtype) -> Events | None:
    return None if events is None else jax.tree.map(lambda a: jnp.asarray(a, dtype), events)


def default_init(robot: Robot, objective: str) -> CPGState:
    """Initial CPG state for an objective when none is given: the robot's gait of the
    same name (forward, backward, cw, ccw), i.e. phases on its locked pattern; a robot
    without that gait starts from its first."""
    gait = {"forward": "forward", "backward": "backward", "turn_cw": "cw", "turn_ccw": "ccw"}[objective]
    return robot.gait(gait if gait in robot.gaits else robot.gaits[0]).init


def make_objective(
    robot: Robot,
    seconds: float,
    objective: str = "forward",
    n_starts: int = DEFAULT_STARTS,
    seed: int = 0,
    *,
    init: CPGState | None = None,
    warmup: float = DEFAULT_WARMUP,
    T: float = DEFAULT_T,
    remat: bool = True,
    chunk: int | None = None,
    truncate: bool = False,
    unroll: int = 1,
    pushes: Sequence[Push] = (),
    drive: drive_mod.Command | None = None,
    world: str | None = None,
    score_from: float = 0.0,
    dtype=jnp.float32,
):
    """``f(params) -> scalar``: the mean over ``n_starts`` starts of the named objective
    (higher is better). Pure; jit, vmap and grad it.

    Args:
      robot: a registry robot.
      seconds: physics horizon, s (a whole number of CPG steps).
      objective: a key of :data:`cpgjax.objectives.OBJECTIVES`.
      n_starts: starts averaged over (each a phase shift from ``seed``).
      seed: fixes the starts.
      init: CPG state the warm-up starts from; default the robot gait that matches the
        objective (phases matter: the seed's couplings lock phases in tens of seconds).
      warmup: CPG-only seconds before the physics starts.
      T: CPG step, s.
      remat, chunk, truncate, unroll: see :func:`rollout`.
      pushes: shoves on the torso (:class:`Push`), the same in every start: a gait
        tuned with them has to keep walking when pushed.
      drive: the drive command (params with drive maps; time from the end of the
        warm-up). Params without maps take none.
      world: ``ground``, ``water`` or ``pool`` (:data:`cpgjax.media.WORLDS`); default
        the robot's (``Robot.world``).
      score_from: seconds (from the end of the warm-up) before the metrics start: the
        objective scores only what the robot does after it (a job's transition term,
        which ramps the drive first), though the rollout runs all of ``seconds``.
      dtype: float32 (default) or float64 (needs ``jax.enable_x64``).

    Returns:
      ``f`` with attributes ``physics_steps`` (simulator steps per call), ``plant``,
      ``shifts`` (the starts' phase shifts, from ``seed``) and ``with_shifts(params,
      shifts)`` (the same objective with the shifts as an argument; ``f(params)`` is
      ``f.with_shifts(params, f.shifts)``).
    """
    _check_objective(objective)
    plant = load_plant(robot, T)
    n_steps = plant.steps(seconds)
    if n_steps < 1:
        raise InputError(f"seconds must be at least one CPG step ({T:g} s), got {seconds:g}")
    if n_starts < 1:
        raise InputError(f"n_starts must be >= 1, got {n_starts}")
    n_warm = _whole_steps(warmup, T, "warmup")
    k0 = _whole_steps(score_from, T, "score_from")
    if k0 >= n_steps:
        raise InputError(f"score_from = {score_from:g} s leaves nothing of the {seconds:g} s rollout to score")
    init = default_init(robot, objective) if init is None else init
    init = type(init)(*(jnp.asarray(a, dtype) for a in init))  # the model's State
    network.check_starts(network.model_of(init), n_starts)
    shifts = phase_shifts(seed, n_starts, dtype)
    pick = objectives.OBJECTIVES[objective]
    levels = None if drive is None else drive_mod.per_step(drive, n_steps, T)
    events = _as_events(build_events(plant, n_steps, pushes, n_osc=len(init[0]), drive=levels, state_type=type(init)), dtype)
    medium = world_medium(plant, world)

    def with_shifts(params: CPGParams, start_shifts):
        outs = run_starts(plant, _as_params(params, dtype), init, jnp.asarray(start_shifts, dtype), n_steps, n_warm,
                          events, remat=remat, chunk=chunk, truncate=truncate, unroll=unroll, medium=medium)
        m = batch_metrics(plant, window(outs, k0) if k0 else outs)
        return jnp.mean(pick(m))

    def f(params: CPGParams):
        return with_shifts(params, shifts)

    f.physics_steps = n_starts * n_steps * plant.substeps
    f.plant = plant
    # What with_shifts runs (for callers that want per-start metrics of the same protocol).
    f.init, f.n_steps, f.n_warm, f.events = init, n_steps, n_warm, events
    # The starts as a traced argument: a jitted caller that passes ``f.shifts`` to
    # ``f.with_shifts`` compiles one program for every seed (``f`` itself bakes them in
    # as constants, so each seed is a new program).
    f.shifts = shifts
    f.with_shifts = with_shifts
    return f


# --------------------------------------------------------------------------- evaluate


@functools.partial(jax.jit, static_argnames=("plant", "n_steps", "n_warm", "objective", "world", "record_sensors"))
def _evaluate_jit(plant, params, init, shifts, events, n_steps, n_warm, objective, world, record_sensors=False):
    outs = run_starts(plant, params, init, shifts, n_steps, n_warm, events, remat=False,
                      medium=world_medium(plant, world), record_sensors=record_sensors)
    m = batch_metrics(plant, outs)
    mean = {k: jnp.mean(v.astype(shifts.dtype)) for k, v in m.items()}
    mean["objective"] = objectives.OBJECTIVES[objective](mean)
    return mean, m, outs


def evaluate(
    robot: Robot,
    config: CPGConfig,
    seconds: float,
    seed: int = 0,
    objective: str = "forward",
    n_starts: int = DEFAULT_STARTS,
    warmup: float = DEFAULT_WARMUP,
    pushes: Sequence[Push] = (),
    perturbations: Sequence[network.Perturbation] = (),
    return_outputs: bool = False,
    drive: drive_mod.Command | None = None,
    world: str | None = None,
    record_sensors: bool = False,
) -> dict:
    """Run the evaluation protocol for a params file and return its metrics.

    ``objective`` is exactly what ``make_objective(robot, seconds, objective, n_starts,
    seed, init=config.init, warmup=warmup, pushes=pushes)(config.params)`` returns
    (without perturbations).

    Returns:
      dict with forward_m, lateral_m, yaw_rad, energy_j, cost_of_transport (means over
      starts), fell (any start fell), fell_fraction, objective, objective_name,
      physics_steps (simulator steps this evaluation took), n_starts, seconds, seed,
      diverged_starts (starts whose simulator state turned NaN or inf) and diverged
      (any did, or a metric is not finite: the metrics are then no score);
      with ``return_outputs`` also ``outputs`` (SimOut of numpy arrays, one per start).
      Params with drive maps run at ``drive`` (default: the config's default drive);
      given a command, the result also has ``drive`` (the command as text) and
      ``segments``: the same metrics for each stretch between consecutive breakpoints
      (``t0``, ``t1`` s from the end of the warm-up, drives ``d0``, ``d1`` at them).
      ``world``: as :func:`make_objective` (the result names it).
      ``record_sensors`` (params with feedback terms): the outputs' ``sensors`` hold
      every start's feedback channel readings per step (:func:`rollout`).
    """
    _check_objective(objective)
    robot.check_config(config)
    network.check_starts(config.model, n_starts)
    plant = load_plant(robot, float(config.T))
    n_steps = plant.steps(seconds)
    if n_steps < 1:
        raise InputError(f"seconds must be at least one CPG step ({config.T:g} s), got {seconds:g}")
    if n_starts < 1:
        raise InputError(f"n_starts must be >= 1, got {n_starts}")
    n_warm = _whole_steps(warmup, plant.T, "warmup")
    levels = network.drive_steps(config.params, n_steps, plant.T, drive, config.default_drive)
    events = build_events(plant, n_steps, pushes, perturbations, n_osc=config.n, drive=levels, state_type=type(config.init))
    dtype = jnp.float32 if not jax.config.jax_enable_x64 else jnp.float64
    params = _as_params(config.params, dtype)
    init = type(config.init)(*(jnp.asarray(a, dtype) for a in config.init))
    events = _as_events(events, dtype)
    world_medium(plant, world)  # an unknown world is an InputError before anything compiles
    if record_sensors and getattr(config.params, "feedback", None) is None:
        raise InputError("recording sensors needs a params file with feedback terms: open loop reads no sensors")
    mean, per, outs = _evaluate_jit(plant, params, init, phase_shifts(seed, n_starts, dtype), events, n_steps, n_warm,
                                    objective, world, bool(record_sensors))
    result = {k: float(v) for k, v in mean.items()}
    result["fell_fraction"] = result.pop("fell")
    result["fell"] = bool(np.any(np.asarray(per["fell"])))
    result.update(objective_name=objective, physics_steps=int(n_starts * n_steps * plant.substeps),
                  n_starts=n_starts, seconds=float(seconds), seed=int(seed),
                  world=world or ("own water" if getattr(robot, "water", None) is not None else robot.world))
    if drive is not None:
        result["drive"] = str(drive)
        result["segments"] = segment_metrics(plant, drive, outs, seconds)
    result["diverged_starts"] = _diverged_starts(outs)
    result["diverged"] = result["diverged_starts"] > 0 or not all(np.isfinite(v) for v in result.values() if isinstance(v, float))
    if return_outputs:
        result["outputs"] = jax.tree.map(np.asarray, outs)
    return result


def _diverged_starts(outs: SimOut) -> int:
    """Starts whose recorded state (positions, torso pose) holds a NaN or inf."""
    n = outs.qpos.shape[0]
    ok = np.ones(n, bool)
    for a in (outs.qpos, outs.pos, outs.up_z):
        ok &= np.all(np.isfinite(np.asarray(a).reshape(n, -1)), axis=1)
    return int(np.sum(~ok))


def window(outs: SimOut, k0: int, k1: int | None = None) -> SimOut:
    """Batched outputs (leading axis: starts) of CPG steps k0..k1 only: pos, heading
    and up_z keep their sample before step k0 (index 0 is the start)."""
    end = None if k1 is None else k1 + 1
    return SimOut(*(None if a is None else a[:, k0:end] if f in ("pos", "heading", "up_z") else a[:, k0:k1]
                    for f, a in zip(SimOut._fields, outs)))


def segment_metrics(plant: Plant, drive: drive_mod.Command, outs: SimOut, seconds: float) -> list[dict]:
    """Means over starts of the metrics of each stretch between the command's breakpoints
    (and the run's start and end); ``fell`` is whether any start fell in it."""
    out = []
    edges = drive.breakpoints(seconds)
    for t0, t1 in itertools.pairwise(edges):
        k0, k1 = round(t0 / plant.T), round(t1 / plant.T)
        if k1 <= k0:
            continue
        per = batch_metrics(plant, window(outs, k0, k1))
        row = {"t0": t0, "t1": t1, "d0": float(drive.at(t0)), "d1": float(drive.at(t1))}
        row.update({k: float(np.mean(np.asarray(v, float))) for k, v in per.items() if k != "fell"})
        row["fell_fraction"] = float(np.mean(np.asarray(per["fell"], float)))
        row["fell"] = bool(np.any(np.asarray(per["fell"])))
        out.append(row)
    return out


def grad(robot: Robot, config: CPGConfig, seconds: float, seed: int = 0, objective: str = "forward",
         n_starts: int = DEFAULT_STARTS, warmup: float = DEFAULT_WARMUP, world: str | None = None) -> tuple[float, CPGParams]:
    """The objective :func:`evaluate` reports and its gradient w.r.t. the CPG params
    (params with drive maps at their default drive)."""
    robot.check_config(config)
    drive = None if config.default_drive is None else drive_mod.constant_command(config.default_drive)
    f = make_objective(robot, seconds, objective, n_starts, seed, init=config.init, warmup=warmup, T=float(config.T),
                       drive=drive, world=world)
    check_differentiable(f.plant)
    value, g = _value_and_grad(f)(jax.tree.map(jnp.asarray, config.params))
    return float(value), jax.tree.map(np.asarray, g)


def _value_and_grad(f):
    return jax.jit(jax.value_and_grad(f))


def to_run(plant: Plant, config: CPGConfig, outputs: SimOut, start: int = 0, drive: drive_mod.Command | None = None):
    """One start of an evaluation as a :class:`cpgjax.runs.Run` (for ``cpgjax plot``);
    time counts from the end of the warm-up. With drive maps the run records the
    drive command at each sample's time (``drive``, else the config's default)."""
    from cpgjax import runs

    runs.require_phase(config.model)
    pick = jax.tree.map(lambda a: np.asarray(a[start]), outputs)
    n = len(pick.theta)
    t = np.arange(1, n + 1) * plant.T
    levels = None
    if getattr(config.params, "drive", None) is not None:
        levels = (drive or drive_mod.constant_command(config.default_drive)).at(t)
    return runs.Run(
        joints=tuple(config.joints), t=t, theta=pick.theta, phase=pick.phase,
        feet=foot_names(plant), contact=pick.contact, torso_xy=pick.pos[1:, :2], name=config.name or "",
        drive=levels,
    )
