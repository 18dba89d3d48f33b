"""Early stopping, the hybrid CMA-ES -> gradient method, separable CMA-ES and
``method = "auto"``, on physics-free jobs (robot "cpg")."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cpgjax import jobs
from cpgjax.errors import JobError
from cpgjax.optim import auto, stopping

from _jobs import Killed, write_job
from _jobs import kill_after as _kill_after

STOP = "\n[early_stop]\npatience = {patience}\ntolerance = {tolerance}\n"


def _lines(folder):
    return [json.loads(line) for line in (folder / "log.jsonl").read_text().splitlines()]


def _state(folder):
    with np.load(folder / "checkpoint.npz") as data:
        return {k: data[k] for k in data.files if k != "meta"}


# --------------------------------------------------------------------------- early stopping


def test_stop_rule_counts_only_improvements_above_the_tolerance():
    rule = stopping.EarlyStop(patience=2, tolerance=0.1)
    s = stopping.update(rule, stopping.START, 1.0)
    assert s == stopping.StopState(1.0, 0)
    s = stopping.update(rule, s, 1.05)  # within the tolerance: no improvement
    assert s == stopping.StopState(1.0, 1) and not stopping.stopped(rule, s)
    s = stopping.update(rule, s, 1.2)
    assert s == stopping.StopState(1.2, 0)
    s = stopping.update(rule, stopping.update(rule, s, 1.2), 1.3)
    assert stopping.stopped(rule, s)
    assert stopping.from_meta(json.loads(json.dumps(stopping.to_meta(s)))) == s
    assert stopping.from_meta(json.loads(json.dumps(stopping.to_meta(stopping.START)))) == stopping.START


@pytest.fixture(scope="module")
def stopped_run(tmp_path_factory):
    """A CMA-ES run of 60 iterations that stalls (tolerance 1e-6 on a value near -1e-5)."""
    tmp = tmp_path_factory.mktemp("stop")
    path = write_job(tmp, method="cmaes", iterations=60, checkpoint_every=3, extra=STOP.format(patience=4, tolerance=1e-6))
    job = jobs.load(path)
    return job, tmp, jobs.run_job(job, tmp / "whole", plots=False)


def test_early_stop_ends_the_run_and_says_so(stopped_run):
    _, tmp, o = stopped_run
    k = o.iterations
    assert 4 < k < 60
    msg = f"stopped early at iteration {k}: no improvement for 4 iterations"
    assert o.summary["stopped_early"] == msg
    lines = _lines(tmp / "whole")
    assert len(lines) == k and lines[-1]["stopped"] == msg
    assert o.sim_steps == k * lines[0]["sim_steps"]
    # the last 4 iterations did not beat the best 5 iterations before the end by > tolerance
    assert lines[-1]["best"] <= lines[-5]["best"] + 1e-6
    assert lines[-5]["best"] > lines[-6]["best"]
    meta = json.loads(str(np.load(tmp / "whole" / "checkpoint.npz")["meta"]))
    assert meta["iteration"] == k and meta["stopped"] == msg


def test_early_stop_resumes_exactly(stopped_run):
    job, tmp, whole = stopped_run
    part = tmp / "part"
    with pytest.raises(Killed):  # killed before the stop; checkpoints every 3 iterations
        jobs.run_job(job, part, plots=False, callback=_kill_after(whole.iterations - 2))
    meta = json.loads(str(np.load(part / "checkpoint.npz")["meta"]))
    assert meta["early_stop"]["stale"] > 0  # killed inside a run of iterations without improvement
    resumed = jobs.run_job(job, part, plots=False, resume=True)
    assert resumed.resumed_from == meta["iteration"] <= whole.iterations - 2
    assert resumed.iterations == whole.iterations and resumed.summary["stopped_early"] == whole.summary["stopped_early"]
    assert (part / "best.json").read_text() == (tmp / "whole" / "best.json").read_text()
    a, b = _state(part), _state(tmp / "whole")
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert [line["best"] for line in _lines(part)] == [line["best"] for line in _lines(tmp / "whole")]
    # a stopped run stays stopped
    again = jobs.run_job(job, part, plots=False, resume=True)
    assert again.resumed_from == whole.iterations and again.iterations == whole.iterations


@pytest.mark.parametrize("table, message", [
    ("patience = 0", "'early_stop.patience' must be > 0"),
    ("patience = 3\ntolerance = -1.0", "'early_stop.tolerance' must be >= 0"),
    ("tolerance = 0.1", "missing key 'early_stop.patience'"),
    ("patience = 3\nwait = 2", "unknown key 'early_stop.wait'"),
    ("patience = 2.5", "'early_stop.patience' must be an integer"),
])
def test_bad_early_stop_tables_are_one_line_errors(tmp_path, table, message):
    path = write_job(tmp_path, extra=f"\n[early_stop]\n{table}\n")
    with pytest.raises(JobError, match=message) as err:
        jobs.load(path)
    assert "\n" not in str(err.value) and str(path) in str(err.value)


@pytest.mark.parametrize("table, message", [
    ("switch_fraction = 1.0", "'hybrid.switch_fraction' must be between 0 and 1"),
    ("learning_rate = 0.0", "'hybrid.learning_rate' must be > 0"),
    ("constrain = \"reparam\"", "unknown key 'hybrid.constrain'"),
])
def test_bad_hybrid_tables_are_one_line_errors(tmp_path, table, message):
    path = write_job(tmp_path, extra=f"\n[hybrid]\n{table}\n")
    with pytest.raises(JobError, match=message):
        jobs.load(path)


# --------------------------------------------------------------------------- hybrid


@pytest.fixture(scope="module")
def hybrid_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hybrid")
    # cpg-track-like: the CPG follows a faster forward gait; the budget buys 16 iterations of 4
    path = write_job(tmp, method="hybrid", population=4, iterations=16, checkpoint_every=3)
    text = path.read_text().replace("iterations = 16", f"sim_steps = {16 * 4 * 50 + 10}")
    path.write_text(text)
    job = jobs.load(path)
    return job, tmp, jobs.run_job(job, tmp / "whole", plots=False)


def test_hybrid_refines_beyond_its_cmaes_phase_within_the_budget(hybrid_run):
    job, tmp, o = hybrid_run
    lines = _lines(tmp / "whole")
    assert o.iterations == 16 and jobs.hybrid_switch(job, 16) == 8
    assert o.sim_steps == lines[-1]["sim_steps"] == 16 * 4 * 50 <= job.budget_sim_steps
    cma_best = lines[7]["best"]
    # the gradient phase's first iteration evaluates CMA-ES's archive: its best is there
    assert lines[8]["f_max"] == pytest.approx(cma_best, rel=1e-6)
    assert o.best_value > cma_best + 0.5 * abs(cma_best)
    assert lines[-1]["method"] == "hybrid"


def test_hybrid_resumes_exactly_across_the_switch(hybrid_run):
    job, tmp, whole = hybrid_run
    part = tmp / "part"
    with pytest.raises(Killed):  # last checkpoint at 6, before the switch at 8
        jobs.run_job(job, part, plots=False, callback=_kill_after(7))
    resumed = jobs.run_job(job, part, plots=False, resume=True)
    assert resumed.resumed_from == 6 and resumed.best_value == whole.best_value
    assert (part / "best.json").read_text() == (tmp / "whole" / "best.json").read_text()
    a, b = _state(part), _state(tmp / "whole")
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_separable_cmaes_improves_on_the_start(tmp_path):
    o = jobs.run_job(jobs.load(write_job(tmp_path, method="sep_cmaes", iterations=10)), tmp_path / "run", plots=False)
    assert o.summary["method"] == "sep_cmaes" and o.best_value > o.start_value


# --------------------------------------------------------------------------- auto


@pytest.mark.parametrize("dim, population, differentiable, method", [
    (7, 256, True, "cmaes"),
    (30, 8, True, "cmaes"),
    (31, 8, True, "hybrid"),
    (200, 256, True, "hybrid"),
    (7, 4, True, "gradient"),
    (200, 2, True, "gradient"),
    (7, 2, False, "cmaes"),
    (100, 64, False, "cmaes"),
    (101, 64, False, "sep_cmaes"),
])
def test_auto_follows_the_rule(dim, population, differentiable, method):
    c = auto.choose(dim, population, differentiable)
    assert c.method == method and c.reason and (c.dim, c.population) == (dim, population)


def test_auto_flips_from_cmaes_to_the_hybrid_at_the_named_threshold():
    pop = auto.GRADIENT_MAX_POPULATION + 4  # a population the ES can use
    assert auto.choose(auto.CMAES_MAX_DIM, pop).method == "cmaes"
    assert auto.choose(auto.CMAES_MAX_DIM + 1, pop).method == "hybrid"
    assert str(auto.CMAES_MAX_DIM) in auto.choose(auto.CMAES_MAX_DIM + 1, pop).reason


def test_auto_job_records_its_choice(tmp_path):
    o = jobs.run_job(jobs.load(write_job(tmp_path, method="auto", population=4, iterations=2)), tmp_path / "run", plots=False)
    assert o.summary["method"] == "gradient"
    assert o.summary["auto"] == auto.choose(4, 4, True)._asdict()
    assert _lines(tmp_path / "run")[0]["method"] == "gradient"


def test_the_shipped_forward_job_stops_early_and_benchmarks_can_turn_it_off():
    from pathlib import Path

    job = jobs.load(Path(__file__).resolve().parents[1] / "optimize" / "hexapod-forward.toml")
    assert jobs.early_stop(job.raw, job.source) == stopping.EarlyStop(50, 1e-4)
    off = jobs.override(job, early_stop=False)
    assert jobs.early_stop(off.raw, off.source) is None and "early_stop" not in jobs.fingerprint(off)
