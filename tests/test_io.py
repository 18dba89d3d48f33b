"""Written files keep the user's permissions: what ``open(path, "w")`` would give.

A new file gets 0o666 less the umask, a new folder 0o777 less it, an overwritten file
keeps its mode; and every writer of a run folder or an export goes through that rule.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest
from _jobs import write_job

from cpgjax import _io, gaits, jobs
from cpgjax.export import export


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.fixture
def umask():
    """Set the process umask for the test body; the old one is restored after."""
    old = os.umask(0o022)
    yield os.umask
    os.umask(old)


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_new_file_gets_what_a_plain_write_gets(tmp_path, umask, mask, mode):
    umask(mask)
    _io.atomic_write_text(tmp_path / "a.json", "{}\n")
    (tmp_path / "plain.json").write_text("{}\n")
    assert _mode(tmp_path / "a.json") == _mode(tmp_path / "plain.json") == mode
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "plain.json"]  # no temporary left


def test_overwritten_file_keeps_its_mode(tmp_path, umask):
    path = tmp_path / "best.json"
    path.write_text("old")
    path.chmod(0o640)
    _io.atomic_write_bytes(path, b"new")
    assert path.read_bytes() == b"new" and _mode(path) == 0o640


def test_temporary_folder_gets_the_umask_mode(tmp_path, umask):
    umask(0o027)
    tmp = _io.temporary_folder(tmp_path / "out")
    assert tmp.parent == tmp_path and tmp.name.startswith(".out.") and _mode(tmp) == 0o750


@pytest.mark.parametrize("mask, file_mode, dir_mode", [(0o022, 0o644, 0o755), (0o077, 0o600, 0o700)])
def test_run_folder_follows_the_umask(tmp_path, umask, mask, file_mode, dir_mode):
    """Every file a job writes (job, log, checkpoint, best, summary, figures)."""
    job = jobs.load(write_job(tmp_path, iterations=2))
    umask(mask)
    out = tmp_path / "run"
    jobs.run_job(job, out)
    files = sorted(p.name for p in out.iterdir())
    assert {"best.json", "summary.json", "log.jsonl", "checkpoint.npz", "job.json", "objective.png", "gait.png"} <= set(files)
    assert {name: oct(_mode(out / name)) for name in files} == {name: oct(file_mode) for name in files}
    assert _mode(out) == dir_mode


@pytest.mark.parametrize("mask, file_mode, dir_mode", [(0o022, 0o644, 0o755), (0o077, 0o600, 0o700)])
def test_export_folder_follows_the_umask(tmp_path, umask, mask, file_mode, dir_mode):
    umask(mask)
    out = tmp_path / "robot"
    export([gaits.hexapod_gait("forward")], out, names=["forward"])
    files = sorted(out.iterdir())
    assert files and all(_mode(p) == file_mode for p in files), {p.name: oct(_mode(p)) for p in files}
    assert _mode(out) == dir_mode
    out.chmod(0o750)
    export([gaits.hexapod_gait("cw")], out, names=["cw"])  # replaced: the folder keeps its mode
    assert _mode(out) == 0o750 and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
