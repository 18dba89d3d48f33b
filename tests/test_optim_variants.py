"""Method variants of the benchmarks (``--methods gradient:lr=0.05``), the steps and
wall time to a target both benchmarks share, and the learning rate as an argument of
the compiled step (a learning-rate sweep compiles once). No physics."""

from __future__ import annotations

import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import ROOT

from cpgjax import gaits, jobs
from cpgjax.errors import JobError
from cpgjax.optim import gradient, harness, hybrid
from cpgjax.optim import space as sp
from cpgjax.optim.objective import cpg_objective

sys.path.insert(0, str(ROOT / "benchmarks"))

import dim_sweep
import optim_compare

JOB = ROOT / "optimize" / "hexapod-hidden-131.toml"
START = gaits.hexapod_gait("forward")
SPACE = sp.make_space(START.params, [sp.Variable("omega", ((0,), (1,), (2,)), (1.0, 1.0, 1.0), 2.0, 15.0, "omega")])
QUAD = cpg_objective("quadratic", 0.2, START, {"target_omega": 9.0})


def _lowered(method, space=SPACE):
    """The step's program as text; the state only as shapes (nothing compiles)."""
    state = jax.eval_shape(lambda: harness.init_state(method, space, sp.encode(space, START.params), 4, 0))
    step = harness.make_step(method, harness.make_evaluator(space, QUAD), 0)
    return step.jitted.lower(state, jnp.int32(0), step.args, step.key, step.hyper).as_text().replace("jit__step", "")


def test_runs_that_differ_only_in_the_learning_rate_share_one_program():
    g = [_lowered(gradient.make(gradient.GradientConfig(learning_rate=lr, schedule_steps=10), SPACE)) for lr in (0.3, 0.02)]
    assert g[0] == g[1]
    box = SPACE._replace(mode="project")
    h = [_lowered(hybrid.make(hybrid.HybridConfig(3, gradient=gradient.GradientConfig(learning_rate=lr, schedule_steps=7)), box, 4), box)
         for lr in (0.05, 0.01)]
    assert h[0] == h[1]
    # ...and the step with the rate as an argument is the step with it as a constant (plain SGD: z + lr x gradient)
    m = gradient.make(gradient.GradientConfig(optimizer="sgd", learning_rate=0.4, schedule="constant", clip_norm=0.0), SPACE)
    state = harness.init_state(m, SPACE, sp.encode(SPACE, START.params), 4, 0)
    step = harness.make_step(m, harness.make_evaluator(SPACE, QUAD), 0)
    moved = step(state, jnp.int32(0))[0].method.z - state.method.z
    baked = step.jitted(state, jnp.int32(0), step.args, step.key, None)[0].method.z - state.method.z
    assert float(jnp.max(jnp.abs(moved))) > 1e-3
    np.testing.assert_allclose(np.asarray(moved), np.asarray(baked), rtol=1e-5, atol=1e-7)


def test_a_variant_sets_its_method_table_and_the_job_checks_it():
    base = jobs.override(jobs.load(JOB), population=256, sim_steps=20_000_000, early_stop=False)
    job, method, table = optim_compare.variant_job(base, "gradient:lr=0.05:pop=32:steps=4000000")
    assert method == "gradient" and table["learning_rate"] == 0.05 and table["population"] == 32
    assert jobs.for_method(job, "gradient").population == 32 and job.budget_sim_steps == 4_000_000
    assert table["optimizer"] == "adam"  # the rest of the job's table stays
    _, _, table = optim_compare.variant_job(base, "hybrid:lr=0.01:switch=0.3")
    assert table == {"switch_fraction": 0.3, "learning_rate": 0.01}
    assert optim_compare.variant_job(base, "cmaes")[2] == {"constrain": "reparam", "sigma": 1.0}
    for spec, message in [
        ("grad", "'grad' is not one of gradient, cmaes"),
        ("gradient:momentum=0.9", "'momentum' is not a setting of gradient (choose from clip_norm"),
        ("cmaes:lr=0.1", "'lr' is not a setting of cmaes"),
        ("gradient:lr", "'lr' is not KEY=VALUE"),
        ("gradient:lr=-0.1", "key 'gradient.learning_rate' must be > 0"),
        ("hybrid:switch=1", "'hybrid.switch_fraction' must be between 0 and 1"),
        ("gradient:optimizer=adamm", "'gradient.optimizer' = 'adamm' is not one of"),
    ]:
        with pytest.raises(JobError, match=message.replace("(", r"\(")):
            optim_compare.variant_job(base, spec)
    with pytest.raises(JobError, match="names gradient twice"):
        optim_compare.check_variants(base, ["gradient", "cmaes", "gradient"])
    assert optim_compare.run_folder(base, "hybrid:lr=0.01:switch=0.3", 2) == "hexapod-hidden-131-hybrid_lr0.01_switch0.3-s2"


@pytest.mark.parametrize("script", [dim_sweep, optim_compare])
def test_a_bad_variant_is_one_line_and_exit_2_before_any_run(script, capsys, tmp_path):
    args = [str(JOB), "--methods", "gradient", "gradient:lrr=0.1", "--out", str(tmp_path), "--no-record"]
    assert script.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].endswith("'lrr' is not a setting of gradient (choose from clip_norm, constrain, end_fraction, learning_rate, "
                            "lr, optimizer, pop, population, schedule, sim_steps, steps, warmup_steps)")
    assert not any(tmp_path.iterdir())


HISTORY = [  # iteration 1 compiled (10 s), then 1 s each
    {"iteration": 1, "sim_steps": 100, "seconds": 10.0, "best": 0.1},
    {"iteration": 2, "sim_steps": 200, "seconds": 1.0, "best": 0.2},
    {"iteration": 3, "sim_steps": 300, "seconds": 1.0, "best": 0.2},
    {"iteration": 4, "sim_steps": 400, "seconds": 1.0, "best": 0.3},
]


def test_steps_and_wall_time_to_a_target_with_and_without_compilation():
    assert optim_compare.to_target(HISTORY, 0.2) == {"steps": 200, "wall_s_excl_compile": 2.0, "wall_s_incl_compile": 11.0, "iteration": 2}
    assert optim_compare.to_target(HISTORY, 0.05)["wall_s_excl_compile"] == 1.0  # the first iteration at the median's 1 s
    assert optim_compare.to_target(HISTORY, 0.31) == {"steps": None, "wall_s_excl_compile": None, "wall_s_incl_compile": None, "iteration": None}
    assert dim_sweep.to_target is optim_compare.to_target


def test_a_variant_is_its_own_row_against_the_targets_of_every_run_of_its_level():
    def run(method, best, history):
        return {"label": "t", "level": "L", "dim": 131, "method": method, "seed": 0, "best": best, "start_value": 0.08,
                "holdout_best": None, "history": history}

    slow = [dict(line, best=min(line["best"], 0.2)) for line in HISTORY]
    rows = dim_sweep.level_records([run("gradient", 0.3, HISTORY), run("gradient:lr=0.05", 0.2, slow)])
    assert [r["method"] for r in rows] == ["gradient", "gradient:lr=0.05"]
    assert all(r["targets"]["90pct"] == pytest.approx(0.27) for r in rows)
    assert rows[0]["to_target"]["90pct"]["steps"] == 400 and rows[1]["to_target"]["90pct"]["steps"] is None
    assert sorted(["cmaes", "gradient:lr=0.05", "hybrid", "gradient"], key=dim_sweep._method_order) == \
        ["gradient", "gradient:lr=0.05", "cmaes", "hybrid"]
