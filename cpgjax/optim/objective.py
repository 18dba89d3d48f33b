"""Objectives a job can name, keyed by ``robot``: a small adapter in front of the simulator.

An :class:`Objective` is what the harness needs: a pure, differentiable
``fn(CPGParams) -> scalar`` (higher is better) and what one evaluation costs in
simulator steps, so that methods are compared on the same budget.

Robots:

* ``hexapod3`` (and any robot ``cpgjax.robots`` knows): the MJX rollout from
  ``cpgjax.sim``; a step is one physics step.
* ``cpg``: the CPG network alone (no physics), for tests and for trying the
  harness in seconds; a step is one CPG step. Objectives ``track`` (follow the
  joint angles of a target gait) and ``quadratic`` (squared distance to the target
  gait's parameters: smooth, maximum 0 at the target).
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, NamedTuple, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax import drive as drive_mod
from cpgjax import gaits, network
from cpgjax import objectives as objectives_mod
from cpgjax.errors import InputError, JobError, short_repr
from cpgjax.params import MAX_OMEGA, PARAM_FIELDS, CPGConfig, CPGParams, CPGState


class Objective(NamedTuple):
    """Attributes:
    fn: CPGParams -> scalar, pure, jit/vmap/grad-able; higher is better.
    steps_per_eval: simulator steps of one evaluation (forward pass only).
    description: one line for logs and plot titles.
    evaluate: optional host-side ``CPGConfig -> dict`` for the report: ``value`` (what
      ``fn`` gives for the config's params; a simulator also uses the config's initial
      state), any metrics, and ``xy`` ((n, 2) body path in metres) when the simulator
      has one. Default: ``fn`` jitted, no path.
    unit: unit of the objective value, for plot labels.
    warmup: seconds the CPG runs alone before each evaluation (so that phases lock);
      the exported gait starts on the phase pattern it has locked into by then.
    fn_args, args: optional ``fn_args(params, *args) == fn(params)`` with ``args``
      arrays (the simulator's start phases) that the harness passes to its jitted step
      as arguments, so that a new seed does not compile a new program.
    differentiable: whether reverse mode gives a usable gradient of ``fn`` (an MJX model
      needs ``iterations="1"``, docs/sim.md); ``method = "auto"`` asks.
    """

    fn: Callable[[CPGParams], jax.Array]
    steps_per_eval: int
    description: str
    evaluate: Callable[[CPGConfig], dict] | None = None
    unit: str = ""
    warmup: float = 0.0
    fn_args: Callable[..., jax.Array] | None = None
    args: tuple = ()
    differentiable: bool = True

    def report(self, config: CPGConfig) -> dict:
        if self.evaluate is not None:
            return self.evaluate(config)
        p = jax.tree.map(lambda a: jnp.asarray(a, jnp.float32), config.params)
        return {"value": float(jax.jit(self.fn)(p))}


# --------------------------------------------------------------------------- CPG-only problems

CPG_OBJECTIVES = ("track", "quadratic")
_CPG_OPTIONS = {"target_gait": str, "target_omega": float}


def _cpg_options(options: Mapping[str, Any], source: str) -> tuple[str, float]:
    for key, value in options.items():
        if key not in _CPG_OPTIONS:
            raise JobError(f"{source}: unknown key 'options.{key}' for robot 'cpg' (choose from {', '.join(_CPG_OPTIONS)})")
    gait = options.get("target_gait", "forward")
    omega = options.get("target_omega", 1.5 * gaits.DEFAULT_OMEGA)
    if not isinstance(gait, str) or gait not in gaits.GAITS:
        raise JobError(f"{source}: key 'options.target_gait' must be one of {', '.join(gaits.GAITS)}, got {gait!r}")
    if isinstance(omega, bool) or not isinstance(omega, (int, float)) or not abs(omega) <= MAX_OMEGA:
        raise JobError(f"{source}: key 'options.target_omega' must be a number (rad/s) within +-{MAX_OMEGA:g}, got {omega!r}")
    return gait, float(omega)


def _cpg_theta(p: CPGParams, init: CPGState, T: float, levels):
    """Set-points at the start and after each of ``len(levels)`` CPG steps, step k at
    drive ``levels[k]`` (as network.rollout's theta)."""
    def body(state, d):
        new = network.step(p, state, T, drive=d)
        return new, network.output(new)

    theta = jax.lax.scan(body, init, jnp.asarray(levels, jnp.result_type(*jax.tree.leaves(p))))[1]
    return jnp.concatenate([network.output(init)[None], theta])


def cpg_objective(objective: str, horizon: float, start: CPGConfig, options: Mapping[str, Any] = {}, source: str = "job",
                  drive: drive_mod.Command | None = None, score_from: float = 0.0) -> Objective:
    """A CPG-only objective over ``horizon`` seconds from ``start``'s initial state, at
    ``drive`` (default the start's default drive; params with maps only), scoring the
    steps from ``score_from`` seconds on."""
    gait, omega = _cpg_options(options, source)
    target = gaits.hexapod_gait(gait, omega=omega, T=start.T)
    n_steps = max(int(round(horizon / start.T)), 1)
    k0 = min(int(round(score_from / start.T)), n_steps - 1)
    if drive is None and start.default_drive is not None:
        drive = drive_mod.constant_command(start.default_drive)
    levels = np.zeros(n_steps) if drive is None else drive_mod.per_step(drive, n_steps, start.T)
    where = "" if drive is None else f" at drive {drive}"
    n = target.n  # oscillators after the target's are hidden: they couple, and are not scored
    if start.n < n:
        raise JobError(f"{source}: key 'start': robot 'cpg' scores the first {n} oscillators against the '{gait}' gait; "
                       f"the start has {start.n}")
    if objective == "track":
        init = jax.tree.map(jnp.asarray, start.init)
        # The target plays the phase model's gait; another model's start tracks it from the gait's own state.
        ref_init = jax.tree.map(lambda a: a[:n], init) if start.model == "phase" else jax.tree.map(jnp.asarray, target.init)
        ref = network.rollout(target.params, ref_init, start.T, n_steps).theta

        def fn(p: CPGParams):
            dtype = jnp.result_type(*jax.tree.leaves(p))  # any model's params (the phase model: its omega's)
            theta = _cpg_theta(p, jax.tree.map(lambda a: a.astype(dtype), init), start.T, levels)[:, :n]
            return -jnp.mean((theta[k0:] - ref[k0:].astype(theta.dtype)) ** 2)

        return Objective(fn, n_steps, f"CPG tracks the '{gait}' gait at {omega:g} rad/s for {horizon:g} s{where}", unit="rad²")
    if objective == "quadratic":
        if start.model != "phase":
            raise JobError(f"{source}: key 'objective' = 'quadratic' measures distance to a phase-model gait's parameters; "
                           f"the start is model '{start.model}' (use 'track')")
        if start.n != n:
            raise JobError(f"{source}: key 'objective' = 'quadratic' compares the whole network with the target gait's "
                           f"{n} oscillators; the start has {start.n} (use 'track' with hidden oscillators)")
        ref_p = target.params
        level = float(levels[-1])

        def fn(p: CPGParams):
            p = drive_mod.at(p, level) if p.drive is not None else p
            return -sum(jnp.sum((jnp.asarray(getattr(p, f)) - jnp.asarray(getattr(ref_p, f), jnp.result_type(getattr(p, f)))) ** 2)
                        for f in PARAM_FIELDS)

        return Objective(fn, 1, f"squared distance to the '{gait}' gait's parameters at {omega:g} rad/s{where}")
    raise JobError(f"{source}: key 'objective' = '{objective}' is not one of robot 'cpg''s ({', '.join(CPG_OBJECTIVES)})")


# --------------------------------------------------------------------------- MJX robots

# Options a job's [options] table may pass to cpgjax.sim.make_objective.
SIM_OPTIONS = {"n_starts": int, "warmup": float, "chunk": int, "truncate": bool, "remat": bool, "unroll": int,
               "pushes": list, "world": str}
PUSH_KEYS = ("time", "duration", "force")


def _pushes(items: list, source: str) -> tuple:
    """``[[options.pushes]]`` tables (time s, duration s, force [N, N, N]) as sim.Push."""
    from cpgjax.sim import Push

    out = []
    for k, item in enumerate(items):
        key = f"options.pushes[{k}]"
        if not isinstance(item, dict) or set(item) != set(PUSH_KEYS):
            raise JobError(f"{source}: key '{key}' must be a table with exactly {', '.join(PUSH_KEYS)}, got {short_repr(item)}")
        for name in ("time", "duration"):
            if isinstance(item[name], bool) or not isinstance(item[name], (int, float)):
                raise JobError(f"{source}: key '{key}.{name}' must be a number (s), got {short_repr(item[name])}")
        force = item["force"]
        if not isinstance(force, list) or len(force) != 3 or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in force):
            raise JobError(f"{source}: key '{key}.force' must be 3 numbers (N, world x y z), got {short_repr(force)}")
        out.append(Push(float(item["time"]), float(item["duration"]), tuple(float(x) for x in force)))
    return tuple(out)


def _sim_options(options: Mapping[str, Any], source: str) -> dict:
    out = {}
    for key, value in options.items():
        want = SIM_OPTIONS.get(key)
        if want is None:
            raise JobError(f"{source}: unknown key 'options.{key}' for the simulator (choose from {', '.join(SIM_OPTIONS)})")
        if want is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, want) or (want is int and isinstance(value, bool)):
            raise JobError(f"{source}: key 'options.{key}' must be {want.__name__}, got {value!r}")
        out[key] = _pushes(value, source) if key == "pushes" else value
    return out


def _blame(err: InputError) -> str:
    """The job key a simulator error is about (its messages name the argument)."""
    msg = str(err)
    if type(err).__name__ == "ModelError":  # the robot's model file is missing or unusable
        return "robot"
    if msg.startswith("push"):
        return "options.pushes"
    if msg.startswith("unknown world"):
        return "options.world"
    for option in SIM_OPTIONS:
        if option in msg:
            return f"options.{option}"
    if "objective" in msg:
        return "objective"
    if "seconds" in msg or "CPG step" in msg:
        return "horizon"
    return "options"


def mjx_objective(robot_name: str, objective: str, horizon: float, start: CPGConfig, options: Mapping[str, Any], seed: int, source: str,
                  drive: drive_mod.Command | None = None, score_from: float = 0.0) -> Objective:
    """The simulator's objective for a robot of the registry (``cpgjax.robots``, ``cpgjax.sim``),
    at ``drive`` (default: a start with drive maps at its default drive), scoring what the
    robot does from ``score_from`` seconds on."""
    try:
        from cpgjax import robots
    except ImportError:
        raise JobError(f"{source}: key 'robot' = '{robot_name}': this build has no robot registry (cpgjax.robots) yet") from None
    try:
        robot = robots.get_robot(robot_name)
    except InputError as err:
        raise JobError(f"{source}: key 'robot': {err}") from None
    try:
        from cpgjax import sim
    except ImportError as err:
        raise JobError(f"{source}: key 'robot' = '{robot_name}' needs the MJX simulator, which cannot be imported ({err})") from None
    kwargs = _sim_options(options, source)
    try:
        robot.check_config(start)
    except InputError as err:
        raise JobError(f"{source}: key 'start': {err}") from None
    try:
        if drive is None and start.default_drive is not None:
            drive = drive_mod.constant_command(start.default_drive)
        fn = sim.make_objective(robot, horizon, objective=objective, seed=seed, init=start.init, T=float(start.T),
                                drive=drive, score_from=score_from, **kwargs)
    except InputError as err:
        raise JobError(f"{source}: key '{_blame(err)}': {err}") from None
    n_starts = kwargs.get("n_starts", sim.DEFAULT_STARTS)
    warmup = kwargs.get("warmup", sim.DEFAULT_WARMUP)
    pushes = kwargs.get("pushes", ())
    world = kwargs.get("world")

    def evaluate(config: CPGConfig) -> dict:
        # The same protocol as fn (same starts, warm-up, seed, pushes, drive), plus the torso's path.
        command = drive if config.params.drive is not None else None
        if score_from:  # the scored stretch is the last segment of "0=from,score_from=to"
            command = drive_mod.command([*drive.times, score_from], [*drive.values, drive.values[-1]]) if len(drive.times) == 1 else drive
        res = sim.evaluate(robot, config, horizon, seed=seed, objective=objective, n_starts=n_starts, warmup=warmup,
                           pushes=pushes, return_outputs=True, **({} if command is None else {"drive": command}),
                           **({} if world is None else {"world": world}))
        pos = res.pop("outputs").pos
        value = res["objective"]
        if score_from:
            last = res["segments"][-1]
            value = float(objectives_mod.OBJECTIVES[objective](last))
            res = {**res, **{f"after_{k}": v for k, v in last.items() if k in ("forward_m", "lateral_m", "yaw_rad", "fell")}}
        res.pop("segments", None)
        return {**res, "value": value, "xy": np.asarray(pos[0, :, :2])}

    try:
        sim.check_differentiable(fn.plant)
        differentiable = True
    except InputError:
        differentiable = False
    shoved = f", {len(pushes)} push{'es' if len(pushes) > 1 else ''}" if pushes else ""
    return Objective(fn, int(fn.physics_steps), f"{robot_name} {objective}, {horizon:g} s x {n_starts} starts{shoved}",
                     evaluate=evaluate, unit="m" if objective in ("forward", "backward") else "rad", warmup=float(warmup),
                     fn_args=getattr(fn, "with_shifts", None), args=(fn.shifts,) if hasattr(fn, "with_shifts") else (),
                     differentiable=differentiable)


def build(robot: str, objective: str, horizon: float, start: CPGConfig, options: Mapping[str, Any] = {}, seed: int = 0, source: str = "job",
          drive: drive_mod.Command | None = None, score_from: float = 0.0) -> Objective:
    """The objective a job names. Raises JobError naming the key that is wrong."""
    if robot == "cpg":
        return cpg_objective(objective, horizon, start, options, source, drive, score_from)
    return mjx_objective(robot, objective, horizon, start, options, seed, source, drive, score_from)


# --------------------------------------------------------------------------- several drive levels


class Term(NamedTuple):
    """One term of a job over drive levels: ``weight`` x ``objective`` under ``drive``
    (a command: a constant level, or a ramp), scored from ``score_from`` s on."""

    label: str
    weight: float
    objective: str
    horizon: float
    drive: drive_mod.Command
    score_from: float = 0.0
    options: Mapping[str, Any] = {}


def combine(terms: Sequence[Objective], weights: Sequence[float], labels: Sequence[str]) -> Objective:
    """The weighted sum of objectives (each term's own drive and horizon), one Objective:
    steps add up, reports give every term's metrics under its label, prefixed."""
    weights = tuple(float(w) for w in weights)
    counts = [len(t.args) for t in terms]

    def fn(p):
        return sum(w * t.fn(p) for w, t in zip(weights, terms))

    def fn_args(p, *args):
        out, k = 0.0, 0
        for w, t, c in zip(weights, terms, counts):
            part = args[k : k + c]
            k += c
            out = out + w * (t.fn_args(p, *part) if t.fn_args is not None else t.fn(p))
        return out

    def evaluate(config: CPGConfig) -> dict:
        rep, total, xy = {}, 0.0, None
        for w, t, label in zip(weights, terms, labels):
            r = t.report(config)
            total += w * float(r["value"])
            xy = r.get("xy", xy)
            rep.update({f"{label}.{k}": v for k, v in r.items() if k != "xy" and isinstance(v, (int, float, bool))})
        rep["value"] = total
        if xy is not None:
            rep["xy"] = xy  # the last term's path (the transition's, when a job has one)
        return rep

    description = " + ".join(f"{w:g} x [{label}: {t.description}]" for w, t, label in zip(weights, terms, labels))
    return Objective(fn, sum(t.steps_per_eval for t in terms), description, evaluate=evaluate, unit="weighted sum",
                     warmup=max(t.warmup for t in terms), fn_args=fn_args if any(counts) else None,
                     args=tuple(a for t in terms for a in t.args), differentiable=all(t.differentiable for t in terms))


def build_terms(robot: str, terms: Sequence[Term], start: CPGConfig, options: Mapping[str, Any] = {}, seed: int = 0,
                source: str = "job") -> Objective:
    """A job's terms over drive levels as one objective (higher is better)."""
    built = [build(robot, t.objective, t.horizon, start, {**options, **t.options}, seed, source, t.drive, t.score_from)
             for t in terms]
    return combine(built, [t.weight for t in terms], [t.label for t in terms])
