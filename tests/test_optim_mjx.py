"""The one end-to-end test through the MJX objective: a shipped hexapod job, shrunk to a
tiny population, one start, a 0.1 s horizon and two CMA-ES iterations (a forward compile;
the gradient path is the same harness code tested on cheap objectives). Without the
simulator in the build, the job must fail with a one-line error naming 'robot'."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from cpgjax import jobs, params
from cpgjax.errors import JobError

ROOT = Path(__file__).resolve().parents[1]


def test_hexapod_job_end_to_end_through_mjx(tmp_path):
    text = (ROOT / "optimize" / "hexapod-forward.toml").read_text()
    for old, new in [
        ("horizon = 2.0", "horizon = 0.1"),
        ("population = 8", "population = 2"),
        ("n_starts = 4", "n_starts = 1"),
        ("warmup = 30.0", "warmup = 0.5"),
        ('method = "gradient"', 'method = "cmaes"'),
        ("sim_steps = 1_000_000", "iterations = 2"),
    ]:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "tiny-hexapod.toml"
    path.write_text(text)
    job = jobs.load(path)
    if importlib.util.find_spec("cpgjax.sim") is None:
        with pytest.raises(JobError) as err:
            jobs.run_job(job, tmp_path / "run")
        assert str(path) in str(err.value) and "'robot'" in str(err.value)
        return
    outcome = jobs.run_job(job, tmp_path / "run")
    out = tmp_path / "run"
    best = params.load(out / "best.json")
    assert best.joints == ("middle", "left", "right")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps_per_eval"] == 1 * 10 * 2  # one start, 10 CPG steps, 2 physics steps each
    assert outcome.sim_steps == 2 * 2 * 20
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert [line["iteration"] for line in log] == [1, 2]
    assert outcome.best_value == log[-1]["best"] == max(line["f_max"] for line in log)
    assert abs(summary["start_value"]) < 0.05  # metres in 0.1 s: a sanity bound on units
    for name in ("objective.png", "gait.png", "trajectory.png"):
        assert (out / name).stat().st_size > 0


def test_seeds_share_one_compiled_program(tmp_path):
    """The simulator's start phases (set by the seed) enter the search's step as an
    argument: two seeds lower to the same program, so a new seed does not recompile."""
    if importlib.util.find_spec("cpgjax.sim") is None:
        pytest.skip("no simulator in this build")
    import dataclasses

    import jax.numpy as jnp

    from cpgjax.optim import harness
    from cpgjax.optim.space import encode

    text = (ROOT / "optimize" / "hexapod-forward.toml").read_text()
    for old, new in [("horizon = 2.0", "horizon = 0.02"), ("population = 8", "population = 2"),
                     ("n_starts = 4", "n_starts = 2"), ("warmup = 30.0", "warmup = 0.0")]:
        text = text.replace(old, new)
    path = tmp_path / "tiny.toml"
    path.write_text(text)
    lowered, shifts = [], []
    for seed in (0, 1):
        job = dataclasses.replace(jobs.load(path), seed=seed, method="cmaes")
        start, space, objective = jobs.build(job)
        m = jobs.make_method(job, space, 2)
        state = harness.init_state(m, space, encode(space, start.params), job.population, seed)
        step = harness.build_step(m, space, objective, seed)
        shifts.append(step.args[0])
        lowered.append(step.jitted.lower(state, jnp.int32(0), step.args, step.key).as_text())
    assert not jnp.array_equal(shifts[0], shifts[1])
    strip = lambda t: t.replace("jit__step", "")  # noqa: E731
    assert strip(lowered[0]) == strip(lowered[1])
