"""The CPG inside MuJoCo MJX physics: one ``lax.scan`` over CPG steps of ``T`` seconds,
each running ``T / timestep`` physics substeps.

Everything traced is an explicit argument (CPG params and state, the MJX model and
data, the event arrays), so callers can jit, vmap and grad over parameters, initial
conditions and model fields (friction, masses: pass a batched ``mjx.Model`` with
``in_axes``). What is static lives in a :class:`Plant`, built once per robot.

Three floors, each importing only those before it:

* :mod:`cpgjax.sim.plant`: the robot's model compiled for MJX, its map resolved;
* :mod:`cpgjax.sim.scan`: one rollout (events in, :class:`SimOut` out);
* :mod:`cpgjax.sim.protocol`: the evaluation protocol (warm-up, starts, metrics):
  :func:`make_objective`, :func:`evaluate`, :func:`grad`.

The water a rollout may run in is :mod:`cpgjax.media`'s. This module only re-exports
their names, so that ``from cpgjax import sim; sim.evaluate(...)`` reads as before.
"""

from cpgjax.media import default_medium, world_medium
from cpgjax.sim.plant import (
    DEFAULT_T,
    Plant,
    _mjx,
    check_differentiable,
    foot_names,
    load_model,
    load_plant,
    plant_from_model,
)
from cpgjax.sim.protocol import (
    DEFAULT_STARTS,
    DEFAULT_WARMUP,
    MAX_STARTS,
    _as_params,
    _value_and_grad,
    batch_metrics,
    default_init,
    evaluate,
    grad,
    make_objective,
    phase_shifts,
    run_starts,
    segment_metrics,
    to_run,
    window,
)
from cpgjax.sim.scan import Events, Push, SimOut, build_events, controls, initial_data, rollout, warm_up

# (the three private names are used by tests and benchmarks)
__all__ = [
    "DEFAULT_STARTS",
    "DEFAULT_T",
    "DEFAULT_WARMUP",
    "MAX_STARTS",
    "Events",
    "Plant",
    "Push",
    "SimOut",
    "_as_params",
    "_mjx",
    "_value_and_grad",
    "batch_metrics",
    "build_events",
    "check_differentiable",
    "controls",
    "default_init",
    "default_medium",
    "evaluate",
    "foot_names",
    "grad",
    "initial_data",
    "load_model",
    "load_plant",
    "make_objective",
    "phase_shifts",
    "plant_from_model",
    "rollout",
    "run_starts",
    "segment_metrics",
    "to_run",
    "warm_up",
    "window",
    "world_medium",
]
