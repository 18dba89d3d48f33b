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


def _tiny_hexapod_job(tmp_path, extra="", name="tiny.toml"):
    text = (ROOT / "optimize" / "hexapod-forward.toml").read_text()
    for old, new in [("horizon = 2.0", "horizon = 0.3"), ("n_starts = 4", "n_starts = 2"), ("warmup = 30.0", "warmup = 0.5")]:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text.replace("[budget]", extra + "\n[budget]"))
    return jobs.load(path)


def test_a_job_can_tune_against_pushes(tmp_path):
    """[[options.pushes]] shove the torso in every start of the search's objective, and
    the report (best.json's metrics) scores the same pushed protocol."""
    if importlib.util.find_spec("cpgjax.sim") is None:
        pytest.skip("no simulator in this build")
    back = "[[options.pushes]]\ntime = 0.05\nduration = 0.05\nforce = [{}, 0.0, 0.0]\n"
    start, _, pushed = jobs.build(_tiny_hexapod_job(tmp_path, back.format(-0.2)))
    # The calm reference: the same push with no force, so the same program (one compile less).
    _, _, quiet = jobs.build(_tiny_hexapod_job(tmp_path, back.format(0.0), name="quiet.toml"))
    value, calm = float(pushed.fn(start.params)), float(quiet.fn(start.params))
    assert "1 push" in pushed.description
    assert value == pytest.approx(pushed.report(start)["value"], abs=1e-6)
    assert value < calm - 0.002, (value, calm)  # m: shoved backwards, it walks less far


@pytest.mark.parametrize("push, message", [
    ("time = 0.05\nduration = 0.05\nforce = [1.0, 0.0]", "key 'options.pushes[0].force' must be 3 numbers"),
    ("time = 0.05\nforce = [1.0, 0.0, 0.0]", "key 'options.pushes[0]' must be a table with exactly time, duration, force"),
    ("time = 5.0\nduration = 0.05\nforce = [1.0, 0.0, 0.0]", "key 'options.pushes': push at t = 5 s is after the end of the run (0.3 s)"),
    ("time = 0.05\nduration = 0.05\nforce = [nan, 0.0, 0.0]", "key 'options.pushes': push force must be 3 finite numbers"),
])
def test_bad_pushes_name_the_key(tmp_path, push, message):
    if importlib.util.find_spec("cpgjax.sim") is None:
        pytest.skip("no simulator in this build")
    job = _tiny_hexapod_job(tmp_path, "[[options.pushes]]\n" + push + "\n")
    with pytest.raises(JobError) as err:
        jobs.build(job)
    assert message in str(err.value) and str(job.source) in str(err.value)
