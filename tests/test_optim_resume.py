"""A killed job continues with --resume and ends exactly where an uninterrupted one does."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cpgjax import jobs
from cpgjax.errors import JobError

from _jobs import Killed, write_job
from _jobs import kill_after as _kill_after


def _state(folder):
    with np.load(folder / "checkpoint.npz") as data:
        return {k: data[k] for k in data.files if k != "meta"}


@pytest.mark.parametrize("method", ["gradient", "cmaes", "random"])
def test_killed_and_resumed_equals_uninterrupted(tmp_path, method):
    path = write_job(tmp_path, method=method, iterations=7, checkpoint_every=2)
    job = jobs.load(path)
    whole = jobs.run_job(job, tmp_path / "whole", plots=False)

    part = tmp_path / "part"
    with pytest.raises(Killed):
        # killed after iteration 5: the last checkpoint is at 4, the log already has 5 lines
        jobs.run_job(job, part, plots=False, callback=_kill_after(5))
    assert len((part / "log.jsonl").read_text().splitlines()) == 5
    assert json.loads(str(np.load(part / "checkpoint.npz")["meta"]))["iteration"] == 4
    with open(part / "log.jsonl", "a") as f:
        f.write('{"iteration": 6, "bes')  # a line cut short by the kill
    with pytest.raises(JobError, match="--resume"):
        jobs.run_job(job, part, plots=False)

    resumed = jobs.run_job(job, part, plots=False, resume=True)
    assert resumed.resumed_from == 4
    assert (part / "best.json").read_text() == (tmp_path / "whole" / "best.json").read_text()
    assert resumed.best_value == whole.best_value
    a, b = _state(part), _state(tmp_path / "whole")
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    lines = [json.loads(line) for line in (part / "log.jsonl").read_text().splitlines()]
    assert [line["iteration"] for line in lines] == list(range(1, 8))
    whole_lines = [json.loads(line) for line in (tmp_path / "whole" / "log.jsonl").read_text().splitlines()]
    assert [line["best"] for line in lines] == [line["best"] for line in whole_lines]


def test_resume_continues_with_more_iterations_as_one_longer_run(tmp_path):
    """--iterations 3 then --resume --iterations 6 is the 6-iteration run (the schedule
    spans the budget, not the iterations of each invocation)."""
    job = jobs.load(write_job(tmp_path, iterations=6))
    whole = jobs.run_job(job, tmp_path / "whole", plots=False)
    jobs.run_job(job, tmp_path / "part", plots=False, iterations=3)
    part = jobs.run_job(job, tmp_path / "part", plots=False, iterations=6, resume=True)
    assert part.resumed_from == 3 and part.best_value == whole.best_value


def test_resume_refuses_a_changed_job(tmp_path):
    path = write_job(tmp_path, iterations=2)
    jobs.run_job(jobs.load(path), tmp_path / "run", plots=False)
    path.write_text(path.read_text().replace("seed = 3", "seed = 4"))
    with pytest.raises(JobError, match="changed"):
        jobs.run_job(jobs.load(path), tmp_path / "run", plots=False, resume=True)
    path.write_text(path.read_text().replace("population = 8", "population = 4").replace("seed = 4", "seed = 3"))
    with pytest.raises(JobError):
        jobs.run_job(jobs.load(path), tmp_path / "run", plots=False, resume=True)


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    """A crash while writing a checkpoint leaves the previous one whole."""
    from cpgjax import _io

    job = jobs.load(write_job(tmp_path, iterations=2))
    jobs.run_job(job, tmp_path / "run", plots=False)
    before = (tmp_path / "run" / "checkpoint.npz").read_bytes()

    real = _io.os.replace

    def crash(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(_io.os, "replace", crash)
    with pytest.raises(OSError):
        jobs.run_job(job, tmp_path / "run", plots=False, iterations=3, resume=True)
    monkeypatch.setattr(_io.os, "replace", real)
    assert (tmp_path / "run" / "checkpoint.npz").read_bytes() == before
    assert not [p for p in (tmp_path / "run").iterdir() if p.name.endswith(".tmp")]
