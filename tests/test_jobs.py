"""Job files: the shipped ones load, bad ones fail with the file and the key, and the CLI
exits 2 for them and never overwrites a run without --resume or --force."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cpgjax import jobs
from cpgjax.cli import main
from cpgjax.errors import InputError, JobError

from _jobs import write_job

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "optimize").glob("*.toml"))


def test_shipped_jobs_include_the_four_hexapod_ones():
    names = {p.name for p in SHIPPED}
    assert {"hexapod-forward.toml", "hexapod-backward.toml", "hexapod-turn-cw.toml", "hexapod-turn-ccw.toml"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_jobs_validate_and_build_their_space(path):
    job = jobs.load(path)
    space = jobs.make_space(job, jobs.start_config(job))
    assert space.dim >= 1
    assert job.population >= 1 and job.horizon > 0


def test_each_method_keeps_bounds_its_own_way(tmp_path):
    import dataclasses

    job = jobs.load(write_job(tmp_path))
    modes = {m: jobs.constrain(dataclasses.replace(job, method=m)) for m in jobs.METHODS}
    assert modes == {"gradient": "project", "cmaes": "reparam", "random": "reparam", "hybrid": "project", "sep_cmaes": "reparam"}
    path = write_job(tmp_path, extra="")
    path.write_text(path.read_text().replace('optimizer = "adam"', 'optimizer = "adam"\nconstrain = "reparam"'))
    job = jobs.load(path)
    assert jobs.make_space(job, jobs.start_config(job)).mode == "reparam"


def test_a_method_table_may_set_its_own_population(tmp_path):
    path = write_job(tmp_path, population=8, iterations=2)
    path.write_text(path.read_text().replace("sigma = 1.0", "sigma = 1.0\npopulation = 4"))
    job = jobs.load(path)
    assert jobs.for_method(job, "cmaes").population == 4
    assert jobs.for_method(job, "gradient").population == jobs.for_method(job, "random").population == 8
    outcome = jobs.run_job(job, tmp_path / "run", method="cmaes", plots=False)
    assert outcome.summary["population"] == 4 and outcome.sim_steps == 2 * 4 * 50
    path.write_text(path.read_text().replace("population = 4", "population = 0"))
    with pytest.raises(JobError, match="cmaes.population"):
        jobs.load(path)


def test_jobs_error_is_an_input_error():
    assert issubclass(JobError, InputError)


def _replace(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


BAD = [
    # (edit of the tiny job, key the message must name)
    (lambda t: "mutation_rate = 0.1\n" + t, "mutation_rate"),
    (lambda t: t + "colour = 1\n", "vary[2].colour"),
    (lambda t: _replace(t, "population = 8", 'population = "eight"'), "population"),
    (lambda t: _replace(t, "population = 8", "population = 8.5"), "population"),
    (lambda t: _replace(t, "population = 8", "population = 0"), "population"),
    (lambda t: _replace(t, "horizon = 0.5", "horizon = -1.0"), "horizon"),
    (lambda t: _replace(t, "bounds = [2.0, 15.0]", "bounds = [15.0, 2.0]"), "vary[0].bounds"),
    (lambda t: _replace(t, "bounds = [2.0, 15.0]", "bounds = [2.0]"), "vary[0].bounds"),
    (lambda t: _replace(t, 'param = "omega"', 'param = "freq"'), "vary[0].param"),
    (lambda t: _replace(t, "tied = true", "tied = 1"), "vary[0].tied"),
    (lambda t: _replace(t, 'robot = "cpg"\n', ""), "robot"),
    (lambda t: _replace(t, 'method = "gradient"', 'method = "pso"'), "method"),
    (lambda t: _replace(t, 'optimizer = "adam"', 'optimizer = "adamm"'), "gradient.optimizer"),
    (lambda t: _replace(t, 'schedule = "cosine"', 'schedule = "linear"'), "gradient.schedule"),
    (lambda t: _replace(t, "learning_rate = 0.2", "learning_rate = 0.2\nbeta = 3"), "gradient.beta"),
    (lambda t: _replace(t, "sigma = 1.0", "sigma = -1.0"), "cmaes.sigma"),
    (lambda t: _replace(t, "sigma = 1.0", 'constrain = "clip"'), "cmaes.constrain"),
    (lambda t: _replace(t, "iterations = 6", "iterations = 6\nsim_steps = 100"), "budget"),
    (lambda t: _replace(t, "iterations = 6", "evaluations = 6"), "budget.evaluations"),
    (lambda t: _replace(t, "target_omega = 9.0", "target_omega = 9.0\ntarget = 1"), "options.target"),
    (lambda t: _replace(t, 'start = "forward"', 'start = "gallop.json"'), "start"),
    (lambda t: _replace(t, 'objective = "track"', 'objective = "swim"'), "objective"),
    (lambda t: t + "\n[budget]\n", None),  # a table twice: not valid TOML
]


@pytest.mark.parametrize("edit, key", BAD)
def test_bad_job_files_name_file_and_key(tmp_path, edit, key):
    path = write_job(tmp_path)
    path.write_text(edit(path.read_text()))
    with pytest.raises(JobError) as err:
        jobs.build(jobs.load(path))
    message = str(err.value)
    assert str(path) in message
    if key is not None:
        assert f"'{key}'" in message
    assert "\n" not in message


def test_unknown_robot_names_the_robot_key(tmp_path):
    path = write_job(tmp_path)
    path.write_text(path.read_text().replace('robot = "cpg"', 'robot = "quadruped9"'))
    with pytest.raises(JobError) as err:
        jobs.build(jobs.load(path))
    assert str(path) in str(err.value) and "'robot'" in str(err.value)


def test_cli_bad_job_exits_2_with_one_line(tmp_path, capsys):
    path = write_job(tmp_path)
    path.write_text(path.read_text().replace("bounds = [2.0, 15.0]", "bounds = [15.0, 2.0]"))
    assert main(["optimize", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(path) in err and "vary[0].bounds" in err
    assert not (tmp_path / "out").exists()


def test_cli_missing_job_file_exits_2(tmp_path, capsys):
    assert main(["optimize", str(tmp_path / "nope.toml"), "--no-progress"]) == 2
    assert "nope.toml" in capsys.readouterr().err


def test_cli_runs_and_refuses_to_overwrite(tmp_path, capsys):
    path = write_job(tmp_path, iterations=4)
    out = tmp_path / "run"
    args = ["optimize", str(path), "--out", str(out), "--no-progress", "--cache-dir", str(tmp_path / "cache")]
    assert main(args) == 0
    for name in ("best.json", "log.jsonl", "checkpoint.npz", "summary.json", "objective.png", "gait.png"):
        assert (out / name).stat().st_size > 0, name
    lines = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert [line["iteration"] for line in lines] == [1, 2, 3, 4]
    assert all({"best", "sim_steps", "steps_per_s", "n_bad"} <= set(line) for line in lines)
    best_before = (out / "best.json").read_text()
    capsys.readouterr()

    (out / "mine.txt").write_text("keep me")
    assert main(args) == 2
    assert "--resume" in capsys.readouterr().err
    assert (out / "best.json").read_text() == best_before

    assert main(args + ["--force", "--iterations", "2"]) == 0
    assert len((out / "log.jsonl").read_text().splitlines()) == 2
    assert (out / "mine.txt").read_text() == "keep me"  # --force replaces the run's files only
    assert main(args + ["--force", "--resume"]) == 2


def test_best_json_is_a_params_file_inside_the_bounds(tmp_path):
    from cpgjax import params

    job = jobs.load(write_job(tmp_path, iterations=3))
    outcome = jobs.run_job(job, tmp_path / "run", plots=False)
    best = params.load(tmp_path / "run" / "best.json")
    assert best.meta["method"] == "gradient" and best.meta["iterations"] == 3
    assert 2.0 <= best.params.omega[0] <= 15.0 and best.params.omega[0] == best.params.omega[2]
    assert best.params.phi[1, 0] == pytest.approx(-best.params.phi[2, 0])
    assert outcome.best_value >= outcome.start_value - 1e-9  # member 0 is the start gait


def test_hexapod_job_builds_or_says_why_not():
    """With the simulator in the build, the shipped job builds an MJX objective that counts
    its physics steps; without it, a one-line JobError names the job file and 'robot'."""
    import importlib.util

    path = ROOT / "optimize" / "hexapod-forward.toml"
    job = jobs.load(path)
    if importlib.util.find_spec("cpgjax.sim") is None:
        with pytest.raises(JobError) as err:
            jobs.build(job)
        assert str(path) in str(err.value) and "'robot'" in str(err.value)
    else:
        _, space, objective = jobs.build(job)
        # 4 starts x 2 s x 2 physics steps per 10 ms CPG step
        assert objective.steps_per_eval == 4 * 200 * 2
        assert space.dim == 8  # omega, two phase biases, two amplitudes, three offsets


def test_cli_progress_bar_shows_best_and_steps_per_second(tmp_path, capsys):
    path = write_job(tmp_path, iterations=2)
    assert main(["optimize", str(path), "--out", str(tmp_path / "run")]) == 0
    err = capsys.readouterr().err
    assert "best " in err and "steps/s" in err and "2/2" in err


def test_distributed_without_a_cluster_is_a_clear_error(tmp_path, capsys):
    path = write_job(tmp_path)
    path.write_text("distributed = true\n" + path.read_text())
    assert main(["optimize", str(path), "--out", str(tmp_path / "run"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "'distributed'" in err and "jax.distributed.initialize failed" in err


def test_cli_overrides_population_budget_and_seed(tmp_path, capsys):
    """--population/--sim-steps/--seed replace the job's (a GPU wants hundreds of members):
    the run spends them, job.json records them, and a bad value exits 2 writing nothing."""
    path = write_job(tmp_path, population=8, iterations=6)
    out = tmp_path / "run"
    job = jobs.load(path)
    _, _, objective = jobs.build(job)
    budget = 4 * objective.steps_per_eval * 3  # three iterations of 4 members
    args = ["optimize", str(path), "--out", str(out), "--no-progress", "--population", "4", "--sim-steps", str(budget), "--seed", "5"]
    assert main(args) == 0
    lines = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert [line["sim_steps"] for line in lines] == [budget // 3, 2 * budget // 3, budget]
    recorded = json.loads((out / "job.json").read_text())
    assert (recorded["population"], recorded["seed"], recorded["budget"]) == (4, 5, {"sim_steps": budget})
    capsys.readouterr()
    assert main(args + ["--resume"]) == 0  # the same overrides resume the same run
    with pytest.raises(SystemExit) as exit_:
        main(["optimize", str(path), "--out", str(tmp_path / "bad"), "--population", "0"])
    assert exit_.value.code == 2 and "--population: must be >= 1, got 0" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


def test_override_drops_a_method_tables_own_population(tmp_path):
    job = jobs.load(write_job(tmp_path, extra='[random]\npopulation = 2\n'))
    assert jobs.for_method(job, "random").population == 2
    assert jobs.for_method(jobs.override(job, population=6), "random").population == 6
    with pytest.raises(JobError, match="key 'population' must be > 0, got -1"):
        jobs.override(job, population=-1)
