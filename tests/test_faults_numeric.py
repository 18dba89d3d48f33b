"""Numerical faults: NaN or inf in a member's simulator state, gradient or search state
mid-run is detected, the member (or CMA-ES's distribution) restarted and the event
logged, and the run ends with a finite best; a simulation that blows up is reported by
``cpgjax evaluate`` as diverged (exit 3), not as a score."""

from __future__ import annotations

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _jobs import TINY_JOB, write_job

from cpgjax import gaits, jobs, network
from cpgjax.optim import harness
from cpgjax.optim import space as sp
from cpgjax.optim.objective import Objective

METHODS = ("gradient", "cmaes", "random")
START = gaits.hexapod_gait("forward")
POPULATION = 8
OMEGA_MAX = 8.0  # members faster than this blow up (the faults' region): NaN up to
OMEGA_INF = 11.5  # this, inf above


def _space_and_method(method: str, iterations: int = 12):
    text = TINY_JOB.format(objective="track", method=method, population=POPULATION, iterations=iterations, checkpoint_every=1)
    job = jobs.for_method(jobs.loads(text), method)
    space = jobs.make_space(job, START)
    return space, jobs.make_method(job, space, iterations)


def _track_with_fault(where: str, on: bool = True) -> Objective:
    """The CPG's tracking objective, with a fault put into the oscillators' phases half
    way through the rollout (``where="state"``), or into the gradient only
    (``"gradient"``), for every member with omega > OMEGA_MAX: NaN, and inf above
    OMEGA_INF. ``on`` is an argument of the compiled step (False: no fault)."""
    T, n = START.T, 50
    init = jax.tree.map(jnp.asarray, START.init)
    ref = network.rollout(gaits.hexapod_params("forward", omega=9.0), init, T, n).theta

    def fault_of(p, on):
        value = jnp.where(p.omega[0] > OMEGA_INF, jnp.inf, jnp.nan)
        return on & (p.omega[0] > OMEGA_MAX), value

    def rollout_with(p, on):
        half = n // 2
        a = network.rollout(p, init, T, half)
        mid = jax.tree.map(lambda x: x[-1], a.state)
        if where == "state":
            hit, value = fault_of(p, on)
            mid = mid._replace(phi=mid.phi + jnp.where(hit, value, 0.0))
        b = network.rollout(p, mid, T, n - half)
        return jnp.concatenate([a.theta, b.theta[1:]])

    def fn_args(p, on):
        if where == "gradient":
            hit, value = fault_of(p, on)
            p = p._replace(omega=_poison_gradient(p.omega, jnp.where(hit, value, 1.0)))
        return -jnp.mean((rollout_with(p, on) - ref) ** 2)

    return Objective(lambda p: fn_args(p, jnp.asarray(on)), n, f"track, {where} fault", fn_args=fn_args,
                     args=(jnp.asarray(on),))


@jax.custom_vjp
def _poison_gradient(x, scale):
    return x


def _poison_fwd(x, scale):
    return x, scale


def _poison_bwd(scale, g):
    return g * scale, jnp.zeros_like(scale)


_poison_gradient.defvjp(_poison_fwd, _poison_bwd)


def _finite_where_init_is(method, state, space, z0) -> bool:
    fresh = harness.init_state(method, space, z0, POPULATION, 0).method
    return all(bool(jnp.all(jnp.isfinite(a) | ~jnp.isfinite(b)))
               for a, b in zip(jax.tree.leaves(state.method), jax.tree.leaves(fresh)) if jnp.issubdtype(a.dtype, jnp.inexact))


@pytest.mark.parametrize("method", METHODS)
def test_nan_or_inf_in_the_simulator_state_restarts_members(method):
    space, m = _space_and_method(method)
    z0 = sp.encode(space, START.params)
    r = harness.search(m, space, _track_with_fault("state"), z0, population=POPULATION, iterations=12, seed=0)
    noted = [line for line in r.history if line["n_bad"]]
    assert noted and all("restarted" in line["note"] for line in noted), method
    assert np.isfinite(r.best_f) and np.asarray(sp.values(space, r.best_z))[0] <= OMEGA_MAX
    assert all(np.isfinite(line["f_mean"]) for line in r.history)


def test_nan_or_inf_in_the_gradient_restarts_members():
    """The value stays finite, only the gradient is poisoned: the gradient method still
    restarts those members, and no NaN reaches positions or Adam moments."""
    space, m = _space_and_method("gradient")
    z0 = sp.encode(space, START.params)
    step = harness.build_step(m, space, _track_with_fault("gradient"), 0, population=POPULATION)
    state, bad = harness.init_state(m, space, z0, POPULATION, 0), 0
    for i in range(12):
        state, stats = step(state, jnp.int32(i))
        bad += int(stats["n_bad"])
    assert bad > 0
    assert _finite_where_init_is(m, state, space, z0)
    assert np.isfinite(float(state.best_f))


@pytest.mark.parametrize("method", jobs.METHODS)
def test_nan_or_inf_in_any_state_entry_restarts_and_is_counted(method):
    """For every state entry that the method's init makes finite, NaN or inf put there
    between two iterations is restarted in the next one and counted in n_bad: the
    harness's repair works on any method's pytree, not on named fields."""
    space, m = _space_and_method(method)
    z0 = sp.encode(space, START.params)
    obj = _track_with_fault("state", on=False)  # no fault of its own
    step = harness.build_step(m, space, obj, 0, population=POPULATION)
    state = harness.init_state(m, space, z0, POPULATION, 0)
    for i in range(3):
        state, _ = step(state, jnp.int32(i))
    leaves, treedef = jax.tree.flatten(state.method)
    fresh = jax.tree.leaves(harness.init_state(m, space, z0, POPULATION, 0).method)
    tried = 0
    for j, (leaf, init_leaf) in enumerate(zip(leaves, fresh)):
        if not jnp.issubdtype(leaf.dtype, jnp.inexact) or leaf.size == 0:
            continue
        finite = np.flatnonzero(np.isfinite(np.asarray(init_leaf)).ravel())
        if not finite.size:
            continue
        k = int(finite[min(len(finite) - 1, leaf.size // 2)])  # a member's entry, not the first
        for fault in (np.nan, np.inf):
            bad = np.array(leaf).ravel()
            bad[k] = fault
            hurt = leaves[:j] + [jnp.asarray(bad.reshape(leaf.shape), leaf.dtype)] + leaves[j + 1:]
            new, stats = step(state._replace(method=jax.tree.unflatten(treedef, hurt)), jnp.int32(3))
            assert int(stats["n_bad"]) >= 1, (method, j, fault)
            assert _finite_where_init_is(m, new, space, z0), (method, j, fault)
            assert np.isfinite(float(new.best_f))
            tried += 1
    assert tried >= 2


def test_a_corrupted_checkpoint_state_is_restarted_logged_and_the_run_ends_finite(tmp_path):
    """NaN written into CMA-ES's mean in the checkpoint (a fault between iterations that
    survives a resume): the next iteration restarts the distribution at the best point,
    the log line says so, summary.json counts it, and the best is finite."""
    job = jobs.load(write_job(tmp_path, method="cmaes", iterations=8))
    jobs.run_job(job, tmp_path / "run", plots=False, iterations=4)
    ckpt = tmp_path / "run" / "checkpoint.npz"
    with np.load(ckpt) as data:
        arrays = {k: data[k] for k in data.files}
    method_leaves = sorted(k for k in arrays if k.startswith("leaf_"))[:-2]  # the last two: best_z, best_f
    vectors = [k for k in method_leaves if arrays[k].shape == (4,)]  # 4 variables
    assert len(vectors) >= 3
    for k in vectors:  # every (dim,) vector of the distribution: its mean among them
        arrays[k] = np.full_like(arrays[k], np.nan)
    np.savez(ckpt, **arrays)
    r = jobs.run_job(job, tmp_path / "run", plots=False, resume=True)
    lines = [json.loads(x) for x in (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    assert lines[4]["n_bad"] >= 1 and "state" in lines[4]["note"]
    assert r.summary["restarted_members"] >= 1
    assert np.isfinite(r.best_value) and all(np.isfinite(line["f_max"]) for line in lines[5:])


# A model made unstable on purpose: stiff position servos (kp 1e7 N m/rad) on links of a
# gram, explicit Euler at 5 ms: the servo's step response grows by orders of magnitude a
# step and the state overflows to inf, then NaN, within the first CPG steps.
UNSTABLE_MJCF = """
<mujoco model="unstable">
  <option timestep="0.005" iterations="1" ls_iterations="4" integrator="Euler"><flag eulerdamp="disable"/></option>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="torso" pos="0 0 0.05">
      <freejoint/>
      <geom type="box" size="0.03 0.02 0.01" mass="0.02"/>
      <body name="m"><joint name="middle" axis="1 0 0"/><geom name="foot_m" type="sphere" size="0.005" pos="0 0 -0.04" mass="0.001"/></body>
      <body name="l" pos="0 0.02 0"><joint name="left" axis="0 0 1"/><geom type="sphere" size="0.005" pos="0.02 0.02 0" mass="0.001"/></body>
      <body name="r" pos="0 -0.02 0"><joint name="right" axis="0 0 1"/><geom type="sphere" size="0.005" pos="0.02 -0.02 0" mass="0.001"/></body>
    </body>
  </worldbody>
  <contact><pair geom1="foot_m" geom2="floor"/></contact>
  <actuator>
    <position name="middle" joint="middle" kp="1e7"/>
    <position name="left" joint="left" kp="1e7"/>
    <position name="right" joint="right" kp="1e7"/>
  </actuator>
</mujoco>
"""


def test_cli_evaluate_reports_a_diverged_simulation_not_a_score(tmp_path, monkeypatch, capsys):
    from cpgjax import robots
    from cpgjax.cli import EXIT_FAILED, main

    path = tmp_path / "unstable.xml"
    path.write_text(UNSTABLE_MJCF)
    robot = robots.Robot(name="unstable", mjcf=str(path), joints=tuple(robots.JointMap(j, j) for j in ("middle", "left", "right")),
                         torso="torso", gaits=gaits.GAITS, gait_fn=gaits.hexapod_gait)
    monkeypatch.setitem(robots.ROBOTS, "unstable", robot)
    save = tmp_path / "run.npz"
    rc = main(["evaluate", "--robot", "unstable", "--gait", "forward", "--seconds", "0.1", "--starts", "2",
               "--warmup", "0", "--json", "--save", str(save)])
    out, err = capsys.readouterr()
    assert rc == EXIT_FAILED == 3
    result = json.loads(out)  # the whole of stdout, strict JSON: no NaN literals
    assert result["diverged"] is True and result["diverged_starts"] == 2
    assert result["objective"] is None and result["forward_m"] is None
    lines = [line for line in err.splitlines() if line.startswith("cpgjax")]
    assert lines == [("cpgjax evaluate: error: the simulation diverged (NaN or inf state in 2 of 2 starts): no score; "
                      "the model or the gait is unstable (timestep, stiffness, gains)")]
    assert not save.exists()
