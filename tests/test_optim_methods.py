"""The three methods on cheap objectives: they improve on the start, the gradient step is
the optimiser's step on the true gradient, non-finite members are restarted and logged,
and the budget is the same for every method."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

from cpgjax import gaits, jobs
from cpgjax.optim import cmaes, gradient, harness, random_search
from cpgjax.optim import space as sp
from cpgjax.optim.methods import Evaluator
from cpgjax.optim.objective import Objective, cpg_objective

START = gaits.hexapod_gait("forward")
TARGET = gaits.hexapod_params("forward", omega=9.0)
SPACE = sp.make_space(
    START.params,
    [
        sp.Variable("omega", ((0,), (1,), (2,)), (1.0, 1.0, 1.0), 2.0, 15.0, "omega"),
        sp.Variable("phi", ((1, 0),), (1.0,), -3.2, 3.2, "phi[left<middle]"),
        sp.Variable("phi", ((2, 0),), (1.0,), -3.2, 3.2, "phi[right<middle]"),
    ],
)
Z0 = sp.encode(SPACE, START.params)
QUAD = cpg_objective("quadratic", 1.0, START, {"target_omega": 9.0})


def _method(name, population=8, iterations=40, **kw):
    if name == "gradient":
        return gradient.make(gradient.GradientConfig(learning_rate=0.2, schedule_steps=iterations, **kw), SPACE)
    if name == "cmaes":
        return cmaes.make(cmaes.CMAESConfig(**kw), SPACE, population)
    return random_search.make(SPACE)


@pytest.mark.parametrize("name", ["gradient", "cmaes", "random"])
def test_every_method_improves_on_the_start_and_stays_in_bounds(name):
    start_value = float(QUAD.fn(sp.decode(SPACE, jnp.asarray(Z0, jnp.float32))))
    r = harness.search(_method(name), SPACE, QUAD, Z0, population=8, iterations=40, seed=1)
    v = np.asarray(sp.values(SPACE, r.best_z))
    assert np.all(v >= SPACE.lo) and np.all(v <= SPACE.hi)
    assert r.best_f > start_value
    assert r.best_f == pytest.approx(float(QUAD.fn(sp.decode(SPACE, jnp.asarray(r.best_z)))), rel=1e-5, abs=1e-7)
    # the best so far never gets worse
    bests = [line["best"] for line in r.history]
    assert bests == sorted(bests)
    assert r.sim_steps == 40 * 8 * QUAD.steps_per_eval


@pytest.mark.parametrize("name, tol", [("gradient", 1e-3), ("cmaes", 1e-3)])
def test_local_methods_find_the_quadratic_maximum(name, tol):
    r = harness.search(_method(name, iterations=80), SPACE, QUAD, Z0, population=8, iterations=80, seed=0)
    v = np.asarray(sp.values(SPACE, r.best_z))
    np.testing.assert_allclose(v, [9.0, np.pi / 2, -np.pi / 2], atol=0.05)
    assert r.best_f > -tol


def test_gradient_step_is_the_optimiser_step_on_the_finite_difference_gradient(x64):
    """With plain SGD, one step moves each member by lr x df/dz (ascent), and df/dz agrees
    with central finite differences of the very objective the harness evaluates."""
    lr = 0.05
    track = cpg_objective("track", 0.5, START, {"target_omega": 9.0})
    m = gradient.make(gradient.GradientConfig(optimizer="sgd", learning_rate=lr, schedule="constant", clip_norm=0.0), SPACE)
    ev = harness.make_evaluator(SPACE, track)
    z = jnp.asarray(np.random.default_rng(0).normal(size=(4, SPACE.dim)), jnp.float64)
    state = m.init(jax.random.PRNGKey(0), z)
    new, out = m.step(state, jax.random.PRNGKey(1), ev)
    assert int(out.n_bad) == 0
    h = 1e-5
    value = jax.jit(ev.value)
    fd = np.zeros((4, SPACE.dim))
    for k in range(SPACE.dim):
        e = jnp.zeros(SPACE.dim).at[k].set(h)
        fd[:, k] = (np.asarray(value(z + e)) - np.asarray(value(z - e))) / (2 * h)
    np.testing.assert_allclose(np.asarray(new.z - z) / lr, fd, rtol=1e-4, atol=1e-7)
    np.testing.assert_allclose(out.f, value(z))


def _nan_above(omega_max: float) -> Objective:
    """The quadratic, but NaN (value and gradient) wherever omega > omega_max: a stand-in
    for a simulation that blows up."""

    def fn(p):
        return jnp.where(p.omega[0] > omega_max, jnp.nan, QUAD.fn(p))

    return Objective(fn, 1, "quadratic with a NaN region")


def test_gradient_restarts_non_finite_members_and_logs_it():
    obj = _nan_above(6.0)
    m = _method("gradient", iterations=30)
    r = harness.search(m, SPACE, obj, Z0, population=8, iterations=30, seed=2)
    restarted = sum(line["n_bad"] for line in r.history)
    assert restarted > 0
    noted = [line for line in r.history if line["n_bad"]]
    assert all("restarted" in line["note"] for line in noted)
    assert np.isfinite(r.best_f)
    assert np.asarray(sp.values(SPACE, r.best_z))[0] <= 6.0
    # the state itself stays finite: no NaN leaked into positions or Adam moments
    state = harness.init_state(m, SPACE, Z0, 8, 2)
    step = harness.make_step(m, harness.make_evaluator(SPACE, obj), 2)
    for i in range(10):
        state, _ = step(state, jnp.int32(i))
    assert all(bool(jnp.all(jnp.isfinite(x))) for x in jax.tree.leaves(state.method) if jnp.issubdtype(x.dtype, jnp.floating))


@pytest.mark.parametrize("name", ["cmaes", "random"])
def test_baselines_rank_non_finite_values_last(name):
    r = harness.search(_method(name), SPACE, _nan_above(6.0), Z0, population=8, iterations=20, seed=2)
    assert sum(line["n_bad"] for line in r.history) > 0
    assert np.isfinite(r.best_f) and np.asarray(sp.values(SPACE, r.best_z))[0] <= 6.0


def test_optax_schedule_spans_the_budget():
    cfg = gradient.GradientConfig(learning_rate=1.0, schedule="cosine", schedule_steps=10, end_fraction=0.1)
    sched = gradient.make_schedule(cfg)
    assert float(sched(0)) == pytest.approx(1.0)
    assert float(sched(10)) == pytest.approx(0.1)
    warm = gradient.make_schedule(cfg._replace(schedule="warmup_cosine", warmup_steps=3))
    assert float(warm(0)) == 0.0 and float(warm(3)) == pytest.approx(1.0)
    assert isinstance(gradient.make_optimizer(cfg._replace(clip_norm=1.0)), optax.GradientTransformation)


def test_every_method_gets_the_same_simulator_step_budget(tmp_path):
    from _jobs import write_job

    path = write_job(tmp_path)
    path.write_text(path.read_text().replace("iterations = 6", "sim_steps = 2_000"))
    job = jobs.load(path)
    steps = {}
    for method in ("gradient", "cmaes", "random"):
        out = jobs.run_job(job, tmp_path / method, method=method, plots=False)
        steps[method] = out.sim_steps
        assert out.summary["method"] == method
    # 2000 // (8 members x 50 CPG steps) = 5 iterations, the same for each method
    assert steps == {"gradient": 2000, "cmaes": 2000, "random": 2000}


def test_projection_reaches_an_optimum_on_a_bound_that_the_sigmoid_only_nears():
    """f = omega: the maximum is the upper bound. Projected Adam gets there and stays
    inside the box; through the sigmoid the gradient fades as omega nears the bound."""
    obj = Objective(lambda p: p.omega[0], 1, "omega")
    results = {}
    for mode in ("project", "reparam"):
        s = SPACE._replace(mode=mode)
        m = gradient.make(gradient.GradientConfig(learning_rate=0.1, schedule="constant"), s)
        r = harness.search(m, s, obj, sp.encode(s, START.params), population=4, iterations=30, seed=0)
        results[mode] = r.best_f
        state = harness.init_state(m, s, sp.encode(s, START.params), 4, 0)
        step = harness.make_step(m, harness.make_evaluator(s, obj), 0)
        for i in range(30):
            state, _ = step(state, jnp.int32(i))
        if mode == "project":
            assert float(jnp.min(state.method.z)) >= 0.0 and float(jnp.max(state.method.z)) <= 1.0
    assert results["project"] == pytest.approx(15.0, abs=1e-5)
    assert results["reparam"] < 15.0 - 1e-3


def test_project_mode_decodes_points_outside_the_box_onto_it():
    s = SPACE._replace(mode="project")
    v = np.asarray(sp.values(s, jnp.array([1.7, -0.3, 0.5])))
    np.testing.assert_allclose(v, [15.0, -3.2, 0.0], atol=1e-6)
    np.testing.assert_allclose(sp.encode(s, START.params)[0], (2 * np.pi - 2.0) / 13.0, rtol=1e-6)


def test_cmaes_in_project_mode_stays_in_bounds():
    s = SPACE._replace(mode="project")
    r = harness.search(cmaes.make(cmaes.CMAESConfig(sigma=0.15), s, 8), s, QUAD, sp.encode(s, START.params), population=8, iterations=30, seed=0)
    v = np.asarray(sp.values(s, r.best_z))
    assert np.all(v >= s.lo) and np.all(v <= s.hi) and r.best_f > -0.05


@pytest.mark.parametrize("name", ["cmaes", "sep_cmaes"])
def test_es_searches_a_coordinate_whose_start_sits_on_a_bound(name):
    """The seed's forward gait has omega = 2 pi: put the lower bound there. Encoded, that
    start is z = -9.2, where sigma 1 would move omega by 1e-3 of its range; the ES's mean
    starts pulled inside (cmaes.MEAN_LIMIT), so its first samples spread over the range."""
    s = sp.make_space(START.params, [sp.Variable("omega", ((0,), (1,), (2,)), (1.0, 1.0, 1.0), float(START.params.omega[0]), 15.0, "omega")])
    z0 = jnp.asarray(sp.encode(s, START.params))[None]
    assert float(z0[0, 0]) < -9.0
    m = cmaes.make(cmaes.CMAESConfig(sigma=1.0), s, 64, name)
    state = m.init(jax.random.PRNGKey(0), z0)
    seen = []
    m.step(state, jax.random.PRNGKey(1), Evaluator(value=lambda z: (seen.append(z), jnp.zeros(z.shape[0]))[1], value_and_grad=None))
    omega = np.asarray(sp.values(s, seen[0]))[:, 0]
    span = 15.0 - float(START.params.omega[0])
    assert omega.std() > 0.05 * span and omega.max() - omega.min() > 0.3 * span
