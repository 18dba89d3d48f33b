"""Runs that die: SIGKILL at random moments, SIGINT and SIGTERM, and a second run into
the same folder. After every kill each file of the run folder reads back whole, and the
run resumed to the end writes the same best.json and summary.json as one never killed.

The killed commands are ``cpgjax.cli.main(["optimize", ...])`` forked from a server
that has imported cpgjax once (tests/_zygote.py): each kill costs a compile and the
work, not the interpreter's imports. SIGINT and SIGTERM go to ``python -m cpgjax``.
"""

from __future__ import annotations

import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from _jobs import write_job

from cpgjax import jobs, runlock

ROOT = Path(__file__).resolve().parents[1]
ITERATIONS = 20
# Kills per method: 20 for the gradient (positions and Adam moments) and the hybrid (CMA-ES
# state, then the gradient's, and the switch between them: every kind of state the others
# carry), 5 for the rest to keep the suite in its budget. CPGJAX_KILLS=N kills every
# method N times (20 for each passed on 2026-12-16, 274 s for the four others).
_ALL = int(os.environ.get("CPGJAX_KILLS", "0"))
KILLS = {m: _ALL or (20 if m in ("gradient", "hybrid") else 5) for m in jobs.METHODS}
# summary.json's only field that says how the run went rather than what it found.
NOT_COMPARED = ("resumed_from",)


class Zygote:
    """The fork server (tests/_zygote.py) and the one child it runs at a time."""

    def __init__(self):
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests")]), JAX_PLATFORMS="cpu")
        self.proc = subprocess.Popen([sys.executable, str(ROOT / "tests" / "_zygote.py")], cwd=ROOT, env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert json.loads(self.proc.stdout.readline()) == {"ready": True}

    def start(self, argv: list[str], cwd: Path, log: Path) -> int:
        self.proc.stdin.write(json.dumps({"argv": argv, "cwd": str(cwd), "log": str(log)}) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())["pid"]

    def wait(self) -> int:
        return json.loads(self.proc.stdout.readline())["rc"]

    def close(self):
        self.proc.stdin.close()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="module")
def zygote():
    z = Zygote()
    try:
        yield z
    finally:
        z.close()


def _lines(folder: Path) -> int:
    try:
        return (folder / "log.jsonl").read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def _inode(path: Path) -> int | None:
    try:
        return path.stat().st_ino
    except FileNotFoundError:
        return None


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[-1][0] not in "ZX"
    except FileNotFoundError:
        return False


def _temporary(path: Path) -> bool:
    """An atomic write's temporary (cpgjax._io): left only by a kill mid-write, never
    read, and removed by the next run."""
    return path.name.startswith(".") and path.name.endswith(".tmp")


def _assert_readable(folder: Path) -> None:
    """Every file of the run folder parses as what it is."""
    from PIL import Image

    for path in folder.iterdir():
        if _temporary(path):
            continue
        if path.suffix == ".json" or path.name == runlock.LOCK:
            json.loads(path.read_text())
        elif path.suffix == ".jsonl":
            for line in path.read_text().splitlines():
                json.loads(line)
        elif path.suffix == ".npz":
            with np.load(path) as data:
                meta = json.loads(str(data["meta"]))
                [data[k] for k in data.files]
            assert _lines(folder) >= meta["iteration"], "the log is behind its checkpoint"
        elif path.suffix == ".png":
            with Image.open(path) as im:
                im.verify()
        else:
            raise AssertionError(f"unexpected file {path.name}")


def _summary(path: Path) -> str:
    text = path.read_text()
    for key in NOT_COMPARED:
        text, n = re.subn(rf'\n "{key}": [^\n]*,', "", text)
        assert n == 1, key
    return text


def _checkpoint(path: Path) -> dict:
    with np.load(path) as data:
        return {k: data[k] for k in data.files if k != "meta"}


def _bests(folder: Path) -> list[float]:
    return [json.loads(line)["best"] for line in (folder / "log.jsonl").read_text().splitlines()]


def _argv(job: Path, out: Path, *extra: str) -> list[str]:
    return ["optimize", str(job), "--out", str(out), "--no-progress", *extra]


def _reference(zygote, tmp: Path, job: Path) -> dict:
    """The uninterrupted run, and when it reached its first and last iteration."""
    out = tmp / "whole"
    t0 = time.monotonic()
    pid = zygote.start(_argv(job, out), tmp, tmp / "whole.log")
    first = last = None
    while _alive(pid):
        n = _lines(out)
        if first is None and n >= 1:
            first = time.monotonic() - t0
        if last is None and n >= ITERATIONS:
            last = time.monotonic() - t0
        time.sleep(0.002)
    assert zygote.wait() == 0, (tmp / "whole.log").read_text()[-3000:]
    total = time.monotonic() - t0
    return {"out": out, "first": first, "per_iteration": (last - first) / (ITERATIONS - 1), "total": total, "last": last}


def _kill_at_a_random_moment(zygote, rng: random.Random, job: Path, out: Path, log: Path, ref: dict, left: int) -> tuple[int, str]:
    """Start a resume and SIGKILL it: during start-up, a random part of an iteration a
    few past the checkpoint (so that ``left`` kills spread over the iterations still to
    run), or, once they are all done, while it writes its results. Returns (rc, where)."""
    ckpt = out / "checkpoint.npz"
    done = json.loads(str(np.load(ckpt)["meta"]))["iteration"] if ckpt.exists() else 0
    before = _inode(out / "log.jsonl")
    t0 = time.monotonic()
    pid = zygote.start(_argv(job, out, "--resume"), out.parent, log)
    target = None
    if done >= ITERATIONS:
        where, delay = "start-up or results", rng.uniform(0, ref["total"])
    elif rng.random() < 0.1:
        where, delay = "start-up", rng.uniform(0, ref["first"])
    else:
        target = min(ITERATIONS, done + rng.randint(1, max(1, round(1.6 * (ITERATIONS - done) / left))))
        where, delay = f"iteration {target}", rng.uniform(0, 2 * ref["per_iteration"])
    # The resume first replaces the log by its lines up to the checkpoint (a new file):
    # count the new run's lines, not those the killed one wrote past its checkpoint.
    while target is not None and _alive(pid) and time.monotonic() < t0 + 120:
        if _inode(out / "log.jsonl") not in (None, before) and _lines(out) >= target:
            break
        time.sleep(0.001)
    time.sleep(delay)
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    return zygote.wait(), where


def _kills(zygote, tmp: Path, method: str, kills: int) -> None:
    job = write_job(tmp, f"{method}.toml", method=method, iterations=ITERATIONS, checkpoint_every=2)
    ref = _reference(zygote, tmp, job)
    rng = random.Random(f"kills-{method}")
    out = tmp / "killed"
    outcomes = []
    for k in range(kills):
        rc, where = _kill_at_a_random_moment(zygote, rng, job, out, tmp / f"kill-{k}.log", ref, kills - k)
        outcomes.append((rc, where))
        # never 2: the killed run's lock (its pid in the file) does not block the next --resume
        assert rc in (-signal.SIGKILL, 0), (k, rc, (tmp / f"kill-{k}.log").read_text()[-3000:])
        if out.exists():
            _assert_readable(out)
    assert sum(rc == -signal.SIGKILL for rc, _ in outcomes) >= kills // 2, outcomes
    zygote.start(_argv(job, out, "--resume"), tmp, tmp / "final.log")
    assert zygote.wait() == 0, (tmp / "final.log").read_text()[-3000:]
    _assert_readable(out)
    assert not [p.name for p in out.iterdir() if _temporary(p)]
    assert (out / "best.json").read_bytes() == (ref["out"] / "best.json").read_bytes()
    assert _summary(out / "summary.json") == _summary(ref["out"] / "summary.json")
    a, b = _checkpoint(out / "checkpoint.npz"), _checkpoint(ref["out"] / "checkpoint.npz")
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert _bests(out) == _bests(ref["out"])


@pytest.mark.parametrize("method", list(KILLS))
def test_sigkill_at_random_moments_then_resume_equals_uninterrupted(zygote, tmp_path, method):
    _kills(zygote, tmp_path, method, KILLS[method])


def _env() -> dict:
    return dict(os.environ, PYTHONPATH=str(ROOT), JAX_PLATFORMS="cpu")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_sigint_and_sigterm_checkpoint_and_exit_cleanly(zygote, tmp_path, sig):
    """Between two checkpoints (every 7 iterations), the signal checkpoints the last whole
    iteration and exits with 128 + the signal's number and one line; the checkpoint is
    the one an uninterrupted run of that many iterations writes."""
    job = write_job(tmp_path, iterations=2000, checkpoint_every=7)
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "cpgjax", "optimize", str(job), "--out", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while _lines(out) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        proc.send_signal(sig)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 128 + sig, stderr[-3000:]
    ours = [line for line in stderr.splitlines() if line.startswith("cpgjax")]
    assert len(ours) == 1 and "Traceback" not in stderr, stderr[-3000:]
    assert ours[0].startswith(f"cpgjax optimize: interrupted by {sig.name}: stopped after iteration ")
    assert str(out) in ours[0] and ours[0].endswith("continue with --resume")
    _assert_readable(out)
    done = json.loads(str(np.load(out / "checkpoint.npz")["meta"]))["iteration"]
    assert done == _lines(out) and 3 <= done < 2000
    assert f"iteration {done} of 2000" in ours[0]
    assert not (out / "best.json").exists()
    zygote.start(_argv(job, tmp_path / "ref", "--iterations", str(done)), tmp_path, tmp_path / "ref.log")
    assert zygote.wait() == 0, (tmp_path / "ref.log").read_text()[-3000:]
    a, b = _checkpoint(out / "checkpoint.npz"), _checkpoint(tmp_path / "ref" / "checkpoint.npz")
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_a_second_run_into_the_same_folder_is_refused(zygote, tmp_path):
    """While a run works in DIR, another (fresh, --resume or --force) exits 2 with one
    line naming DIR and the first run's pid, and changes nothing there."""
    job = write_job(tmp_path, iterations=8, checkpoint_every=1)
    out = tmp_path / "run"
    seen = {}

    def callback(progress):
        if progress.iteration != 3:
            return
        before = {p.name: p.read_bytes() for p in out.iterdir()}
        for extra in ((), ("--resume",), ("--force",)):
            log = tmp_path / f"second{''.join(extra)}.log"
            zygote.start(_argv(job, out, *extra), tmp_path, log)
            seen[extra] = (zygote.wait(), log.read_text())
        seen["files"] = before == {p.name: p.read_bytes() for p in out.iterdir()}

    first = jobs.run_job(jobs.load(job), out, plots=False, callback=callback)
    assert seen.pop("files") is True
    for extra, (rc, text) in seen.items():
        lines = [line for line in text.splitlines() if line.startswith("cpgjax")]
        assert rc == 2 and len(lines) == 1, (extra, rc, text[-2000:])
        assert lines[0] == (f"cpgjax optimize: error: {out}: another run is writing to this folder (pid {os.getpid()} on host "
                            f"{os.uname().nodename}, started {lines[0].split('started ')[1].split(')')[0]}); wait for it to end, "
                            "or choose another --out"), lines[0]
    # nothing of the first run was lost: it ended as a run alone in its folder does
    alone = jobs.run_job(jobs.load(job), tmp_path / "alone", plots=False)
    assert first.iterations == 8 and first.best_value == alone.best_value
    assert (out / "best.json").read_bytes() == (tmp_path / "alone" / "best.json").read_bytes()
    assert _bests(out) == _bests(tmp_path / "alone")


def test_optimize_gives_back_the_callers_signal_handlers(tmp_path):
    """In a process that goes on (a notebook, a test), Ctrl-C works as before afterwards."""
    from cpgjax.cli import main

    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    assert main(["optimize", str(write_job(tmp_path, iterations=2)), "--out", str(tmp_path / "run"), "--no-progress"]) == 0
    assert {sig: signal.getsignal(sig) for sig in before} == before
