"""Feedback closed through MJX, in one compiled program shared by every test: gains of
0 give the open loop bit for bit, the gain is differentiable (forward mode against
finite differences), and the tuned contact feedback of
optimize/hexapod-forward-tegotae.toml is compared with the open loop under the job's
pushes (a small size of benchmarks/feedback_push.py)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import ROOT

from cpgjax import feedback, jobs, network, robots, sim
from cpgjax.optim import objective

JOB = ROOT / "optimize" / "hexapod-forward-tegotae.toml"
STARTS = 4
SECONDS = 6.5  # the job's first two shoves (the benchmark runs its 8 s, three shoves)
SEED = 1  # held-out starts: the benchmark tunes the gain on seed 0
TINY = 30  # CPG steps of the rollout whose tangent is checked
H = 0.5  # finite-difference half step of the gain


@pytest.fixture(scope="module")
def job():
    return jobs.load(JOB)


@pytest.fixture(scope="module")
def runs(job):
    start = jobs.start_config(job)
    opts = objective._sim_options(job.options, job.source)
    pushes = [p for p in opts["pushes"] if p.time + p.duration <= SECONDS]
    robot = robots.get_robot(job.robot)
    f = sim.make_objective(robot, SECONDS, job.objective, STARTS, SEED, init=start.init, warmup=opts["warmup"],
                           pushes=pushes, remat=False)
    p = jax.tree.map(jnp.asarray, start.params)
    fb = p.feedback
    g0 = float(np.asarray(start.params.feedback.gain)[0])

    def gained(g):
        return p._replace(feedback=feedback.with_gain(fb, g * jnp.ones_like(fb.gain)))

    def per_start(params, shifts):
        outs = sim.run_starts(f.plant, params, f.init, shifts, f.n_steps, f.n_warm, f.events, remat=False)
        return sim.batch_metrics(f.plant, outs)

    def tiny(g):  # torso x after TINY steps from a standing start: through contact forces and physics
        state = f.init
        data = sim.initial_data(f.plant, network.output(state))
        return sim.rollout(f.plant, gained(g), state, data, TINY, remat=False)[2].pos[-1, 0]

    # Two programs: the open loop, and the closed loop at a traced gain (run at 0 and
    # at g0) with the short rollout's tangents (vmapped over the gains around g).
    # An exact comparison needs programs of the same shape: neither is vmapped.
    open_loop = jax.jit(lambda shifts: per_start(p._replace(feedback=None), shifts))

    @jax.jit
    def closed_loop(g, shifts):
        jvp = jax.vmap(lambda g: jax.jvp(tiny, (g,), (jnp.ones_like(g),)))(g + jnp.array([-H, H, 0.0], jnp.float32))
        return per_start(gained(g), shifts), jvp

    zero, _ = jax.device_get(closed_loop(jnp.float32(0.0), f.shifts))
    tuned, (value, tangent) = jax.device_get(closed_loop(jnp.float32(g0), f.shifts))
    return {"open": jax.device_get(open_loop(f.shifts)), "zero": zero, "tuned": tuned, "value": np.asarray(value),
            "tangent": np.asarray(tangent), "gain": g0}


def test_zero_gain_closed_loop_is_the_open_loop_bit_for_bit(runs):
    for k, v in runs["open"].items():
        assert np.array_equal(v, runs["zero"][k]), k
    assert float(np.mean(runs["open"]["forward_m"])) > 0.05  # the gait walks: a comparison of something


def test_gain_is_differentiable_through_the_rollout(runs):
    """Forward mode through the sensors, CPG and MJX (a short rollout): the tangent at
    g0 against the central difference over [g0 - H, g0 + H]."""
    slope = (runs["value"][1] - runs["value"][0]) / (2 * H)
    tan = runs["tangent"][2]
    assert np.all(np.isfinite(runs["tangent"])) and abs(slope) > 0
    assert abs(tan - slope) <= 0.1 * abs(slope), (tan, slope)


def test_tuned_contact_feedback_against_open_loop_under_pushes(runs):
    """The tuned Tegotae gain (the job's, from benchmarks/feedback_push.py) against the
    open loop on held-out starts under the job's shoves: what the benchmark measured,
    at a small size (docs/feedback.md)."""
    open_m = float(np.mean(runs["open"]["forward_m"]))
    closed_m = float(np.mean(runs["tuned"]["forward_m"]))
    print(f"forward under pushes: open {open_m:.4f} m, closed {closed_m:.4f} m")
    assert closed_m > open_m, (open_m, closed_m)
