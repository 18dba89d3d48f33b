"""Hidden oscillators in jobs (``[hidden]``): validation, the start they build, the
dimension sweep's levels and their physical bounds, a CPG-only objective that they
change, and the export of a point of such a box. (The search itself is the same code
for any space: tests/test_optim_search.py.) Physics-free: robot "cpg" jobs and the CPG alone."""

from __future__ import annotations

import functools
import math
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _jobs import write_job

from cpgjax import gaits, jobs, network, params
from cpgjax.errors import JobError
from cpgjax.optim.space import decode

ROOT = Path(__file__).resolve().parents[1]
HIDDEN = "\n[hidden]\ncount = 2\nomega = 6.0\nR = 0.5\nw = 0.5\n"
LEVELS = {"hexapod-forward-physical": 8, "hexapod-full-physical": 21, "hexapod-hidden-53": 53, "hexapod-hidden-131": 131}


def _job(tmp_path, hidden=HIDDEN, extra="", **kw):
    return jobs.load(write_job(tmp_path, extra=hidden + extra, **kw))


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize("table, named", [
    ("count = 0\nomega = 1.0\nR = 0.5", "hidden.count"),
    ("count = true\nomega = 1.0\nR = 0.5", "hidden.count"),
    (f"count = {jobs.MAX_HIDDEN + 1}\nomega = 1.0\nR = 0.5", "hidden.count"),
    ("omega = 1.0\nR = 0.5", "hidden.count"),
    ("count = 2\nR = 0.5", "hidden.omega"),
    ("count = 2\nomega = [1.0, 2.0, 3.0]\nR = 0.5", "hidden.omega"),
    ("count = 2\nomega = 1.0\nR = -0.1", "hidden.R"),
    ("count = 2\nomega = 1.0\nR = 'big'", "hidden.R"),
    ("count = 2\nomega = 1.0\nR = 0.5\nphase = [0.0, nan]", "hidden.phase"),
    ("count = 2\nomega = 1.0\nR = 0.5\nw = [0.5, 0.5]", "hidden.w"),
    ("count = 2\nomega = 1.0\nR = 0.5\nspeed = 3", "hidden.speed"),
])
def test_bad_hidden_tables_are_refused_in_one_line(tmp_path, table, named):
    with pytest.raises(JobError) as err:
        _job(tmp_path, hidden=f"\n[hidden]\n{table}\n")
    msg = str(err.value)
    assert f"'{named}'" in msg and "\n" not in msg and msg.startswith(str(tmp_path))


def test_hidden_oscillators_extend_the_start(tmp_path):
    job = _job(tmp_path)
    start, fwd = jobs.start_config(job), gaits.hexapod_gait("forward")
    assert start.joints == fwd.joints + ("h1", "h2")
    p = start.params
    np.testing.assert_array_equal(p.w[:3, :3], fwd.params.w)  # the robot's network as it was
    np.testing.assert_array_equal(p.w[3:, :3], 0.5)
    np.testing.assert_array_equal(p.w[:3, 3:], 0.5)
    assert p.w[3, 4] == p.w[4, 3] == 0.5 and p.w[3, 3] == p.w[4, 4] == 0.0
    np.testing.assert_array_equal(p.phi[3:], 0.0)
    np.testing.assert_array_equal(p.omega[3:], 6.0)
    np.testing.assert_array_equal(p.R[3:], 0.5)
    np.testing.assert_array_equal(p.X[3:], 0.0)
    np.testing.assert_allclose(start.init.phi[3:], [0.0, math.pi])  # spread over a turn by default
    np.testing.assert_array_equal(start.init.r[3:], 0.0)


def test_a_hidden_offset_is_not_searched(tmp_path):
    job = _job(tmp_path, extra='\n[[vary]]\nparam = "X"\nbounds = [-0.5, 0.5]\n')
    space = jobs.make_space(job, jobs.start_config(job))
    assert [v for v in space.labels if v.startswith("X")] == ["X[middle]", "X[left]", "X[right]"]
    bad = _job(tmp_path, extra='\n[[vary]]\nparam = "X"\nentries = ["h2"]\nbounds = [-0.5, 0.5]\n', name="bad.toml")
    with pytest.raises(JobError, match=r"vary\[3\]\.entries' varies X\[h2\], the offset of a hidden oscillator"):
        jobs.make_space(bad, jobs.start_config(bad))


def test_quadratic_refuses_hidden_oscillators(tmp_path):
    with pytest.raises(JobError, match="'quadratic' compares the whole network"):
        jobs.build(_job(tmp_path, objective="quadratic"))


# --------------------------------------------------------------------------- the sweep's levels


def _euler_bound(start, space) -> float:
    """The couplings' bound the firmware's explicit Euler step needs: every incoming
    sum_j w_ij R_j <= 1/T, with N - 1 incoming couplings and R_j at its largest."""
    r_max = np.asarray(start.params.R, float).copy()
    for var in space.variables:
        if var.field == "R":
            for (i,) in var.index:
                r_max[i] = var.hi
    return 1.0 / ((start.n - 1) * r_max.max() * start.T)


def test_the_sweep_levels_are_one_problem_with_physical_bounds():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from dim_sweep import check_levels

    levels = [jobs.load(ROOT / "optimize" / f"{name}.toml") for name in LEVELS]
    check_levels(levels)
    fwd = gaits.hexapod_gait("forward")
    for job, dim in zip(levels, LEVELS.values()):
        start = jobs.start_config(job)
        space = jobs.make_space(job, start)
        assert space.dim == dim, job.name
        np.testing.assert_array_equal(start.params.w[:3, :3], fwd.params.w)
        w_hi = {v.hi for v in space.variables if v.field == "w"}
        if w_hi:  # the whole network is free: its coupling bound is the Euler bound, rounded down
            bound = _euler_bound(start, space)
            assert len(w_hi) == 1 and bound - 0.1 <= w_hi.pop() <= bound, job.name
        # every oscillator's frequency up to the servo's corner, never an offset of a hidden one
        assert all(v.hi == 59.5 for v in space.variables if v.field == "omega")
        assert not any(v.field == "X" and v.index[0][0] >= 3 for v in space.variables)


@functools.partial(jax.jit, static_argnums=(0,))
def _spread(n: int, w, r, T: float = 0.01, steps: int = 400):
    """All-to-all network of n equal oscillators, phase biases 0 (they lock in phase):
    the phase spread after ``steps`` Euler steps from a perturbed start."""
    z = jnp.zeros(n)
    p = params.CPGParams(omega=z + 6.0, w=w * (1 - jnp.eye(n)), phi=jnp.zeros((n, n)), R=z + r, X=z, a_r=20.0, a_x=20.0)
    init = params.CPGState(phi=jnp.linspace(0.0, 0.3, n), r=z + r, dr=z, x=z, dx=z)
    phi = network.rollout(p, init, T, steps).state.phi[-1]
    return jnp.max(phi) - jnp.min(phi)


def test_the_euler_bound_on_couplings_holds_and_is_not_vacuous():
    # 8 oscillators (hexapod-hidden-131) at the box's corner: the worst case of the bound.
    w = float(jobs.load(ROOT / "optimize" / "hexapod-hidden-131.toml").vary[1].bounds[1])
    assert _spread(8, w, 1.0472) < 1e-4  # locked
    # twice the bound (the uniform network's own limit is 2 (N-1)/N = 1.75 x) : Euler diverges
    assert not _spread(8, 2 * w, 1.0472) < 0.3


# --------------------------------------------------------------------------- a search and its export


def test_a_cpg_job_scores_hidden_couplings_and_its_best_exports(tmp_path):
    from cpgjax.export import export
    from cpgjax.export.check import firmware_check

    extra = '\n[[vary]]\nparam = "w"\nentries = ["left<h1", "right<h2", "h1<middle"]\nbounds = [0.0, 23.8]\n'
    job = _job(tmp_path, extra=extra, population=4, iterations=2)
    start, space, objective = jobs.build(job)
    assert space.dim == 4 + 3
    # the hidden oscillators pull on the scored ones: the objective moves with their couplings
    z = np.full(space.dim, 0.5, np.float32)  # the unit box's centre (the gradient projects): w = 11.9 /s
    uncoupled = z.copy()
    uncoupled[-3:] = 0.0
    fn = jax.jit(lambda v: objective.fn(decode(space, v)))
    f = [float(fn(jnp.asarray(v))) for v in (z, uncoupled)]
    assert abs(f[0] - f[1]) > 0.05 * abs(f[1])  # measured: 12 %
    # a point of the box is a valid best.json (what run_job writes: start, params decoded)
    point = jax.tree.map(lambda a: np.asarray(a, float), decode(space, jnp.asarray(z)))
    params.save(start.replace(params=point), tmp_path / "best.json")
    best = params.load(tmp_path / "best.json")
    assert best.joints == start.joints and best.params.w[1, 3] == pytest.approx(11.9)
    # exported with the hexapod's servo map: the firmware integrates all five, three drive servos
    res = export([best], tmp_path / "fw", robot="hexapod3")
    header = (tmp_path / "fw" / "cpg_gaits.h").read_text()
    assert "#define CPG_N 5\n" in header and "CPG_JOINT_H2 = 4" in header and "#define CPG_N_SERVOS 3\n" in header
    r = firmware_check(tmp_path / "fw", steps=300, switch_steps=100, avr=False, sketch=False)
    assert r["n"] == 5 and r["host_max_err_rad"] < 1e-4 and res.mode == "float"
