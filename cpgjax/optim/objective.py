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

import math
from typing import Any, Callable, Mapping, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax import gaits, network
from cpgjax.errors import JobError
from cpgjax.params import CPGConfig, CPGParams


class Objective(NamedTuple):
    """Attributes:
    fn: CPGParams -> scalar, pure, jit/vmap/grad-able; higher is better.
    steps_per_eval: simulator steps of one evaluation (forward pass only).
    description: one line for logs and plot titles.
    trace: optional host-side ``CPGParams -> dict`` with arrays for plots
      (``xy``: (n, 2) body path in metres, ``t``: (n,) s).
    unit: unit of the objective value, for plot labels.
    """

    fn: Callable[[CPGParams], jax.Array]
    steps_per_eval: int
    description: str
    trace: Callable[[CPGParams], dict] | None = None
    unit: str = ""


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
    if isinstance(omega, bool) or not isinstance(omega, (int, float)) or not math.isfinite(omega):
        raise JobError(f"{source}: key 'options.target_omega' must be a number (rad/s), got {omega!r}")
    return gait, float(omega)


def cpg_objective(objective: str, horizon: float, start: CPGConfig, options: Mapping[str, Any] = {}, source: str = "job") -> Objective:
    """A CPG-only objective over ``horizon`` seconds from ``start``'s initial state."""
    gait, omega = _cpg_options(options, source)
    target = gaits.hexapod_gait(gait, omega=omega, T=start.T)
    n_steps = max(int(round(horizon / start.T)), 1)
    if objective == "track":
        init = jax.tree.map(jnp.asarray, start.init)
        ref = network.rollout(target.params, init, start.T, n_steps).theta

        def fn(p: CPGParams):
            theta = network.rollout(p, jax.tree.map(lambda a: a.astype(p.omega.dtype), init), start.T, n_steps).theta
            return -jnp.mean((theta - ref.astype(theta.dtype)) ** 2)

        return Objective(fn, n_steps, f"CPG tracks the '{gait}' gait at {omega:g} rad/s for {horizon:g} s", unit="rad²")
    if objective == "quadratic":
        ref_p = target.params

        def fn(p: CPGParams):
            return -sum(jnp.sum((jnp.asarray(a) - jnp.asarray(b, jnp.result_type(a))) ** 2) for a, b in zip(p, ref_p))

        return Objective(fn, 1, f"squared distance to the '{gait}' gait's parameters at {omega:g} rad/s")
    raise JobError(f"{source}: key 'objective' = '{objective}' is not one of robot 'cpg''s ({', '.join(CPG_OBJECTIVES)})")


# --------------------------------------------------------------------------- MJX robots


def mjx_objective(robot_name: str, objective: str, horizon: float, start: CPGConfig, options: Mapping[str, Any], seed: int, source: str) -> Objective:
    """The simulator's objective for a robot of the registry (``cpgjax.robots``/``cpgjax.sim``)."""
    try:
        from cpgjax import robots, sim
    except ImportError:
        raise JobError(
            f"{source}: key 'robot' = '{robot_name}' needs the MJX simulator (cpgjax.sim), which this build does not have yet"
        ) from None
    robot = robots.get_robot(robot_name)
    kwargs = dict(options)
    try:
        fn = sim.make_objective(robot, horizon, objective=objective, seed=seed, **kwargs)
    except TypeError as err:
        raise JobError(f"{source}: key 'options': {err}") from None
    steps = _steps_per_eval(sim, robot, fn, horizon, kwargs)
    trace = getattr(sim, "trace", None)
    trace_fn = None if trace is None else (lambda p: trace(robot, p, horizon, start))
    return Objective(fn, steps, f"{robot_name} {objective}, {horizon:g} s", trace=trace_fn, unit="m")


def _steps_per_eval(sim, robot, fn, horizon, kwargs) -> int:
    # The sim branch exposes the count either on the function or as a helper.
    for name in ("steps_per_eval", "physics_steps", "n_physics_steps"):
        if hasattr(fn, name):
            return int(getattr(fn, name))
    for name in ("steps_per_eval", "physics_steps_per_eval", "physics_steps"):
        if hasattr(sim, name):
            return int(getattr(sim, name)(robot, horizon, **{k: v for k, v in kwargs.items() if k == "n_starts"}))
    raise JobError("cpgjax.sim does not say how many physics steps an evaluation costs")


def build(robot: str, objective: str, horizon: float, start: CPGConfig, options: Mapping[str, Any] = {}, seed: int = 0, source: str = "job") -> Objective:
    """The objective a job names. Raises JobError naming the key that is wrong."""
    if robot == "cpg":
        return cpg_objective(objective, horizon, start, options, source)
    return mjx_objective(robot, objective, horizon, start, options, seed, source)
