"""``distributed = true``: two processes on one CPU host (jax.distributed over localhost,
gloo collectives, two forced devices each) give the single-process result bit for bit,
only process 0 writes files, and a process killed mid-run makes the other exit with one
clear line (exit 3) instead of hanging."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from _jobs import write_job
from conftest import xla_flags

from cpgjax import jobs

ROOT = Path(__file__).resolve().parents[1]
TIMEOUT = 20  # CPGJAX_DISTRIBUTED_TIMEOUT: start-up wait and heartbeat, s


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _job(tmp: Path, iterations: int) -> Path:
    path = write_job(tmp, f"dist-{iterations}.toml", iterations=iterations)
    path.write_text("distributed = true\n" + path.read_text())
    return path


def _launch(job: Path, port: int, tmp: Path) -> list[subprocess.Popen]:
    """Process i runs in tmp/pI and writes to its own relative folder 'run': process 1's
    stays absent if it writes nothing."""
    procs = []
    for i in range(2):
        cwd = tmp / f"p{i}"
        cwd.mkdir(exist_ok=True)
        env = dict(os.environ, PYTHONPATH=str(ROOT), JAX_PLATFORMS="cpu", XLA_FLAGS=xla_flags("--xla_force_host_platform_device_count=2"),
                   JAX_COORDINATOR_ADDRESS=f"127.0.0.1:{port}", JAX_NUM_PROCESSES="2", JAX_PROCESS_ID=str(i),
                   CPGJAX_DISTRIBUTED_TIMEOUT=str(TIMEOUT))
        cmd = [sys.executable, "-m", "cpgjax", "optimize", str(job), "--out", "run", "--no-progress"]
        procs.append(subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    return procs


def _stop_all(procs) -> None:
    for p in procs:
        if p.poll() is None:
            p.kill()
    for p in procs:
        p.communicate()


def _summary(path: Path, *drop: str) -> dict:
    s = json.loads(path.read_text())
    for key in drop:
        s.pop(key)
    return s


def test_two_processes_equal_one_and_only_process_0_writes(tmp_path):
    job = _job(tmp_path, 6)
    procs = _launch(job, _free_port(), tmp_path)
    try:
        outs = [p.communicate(timeout=300) for p in procs]
    finally:
        _stop_all(procs)
    for p, (_, err) in zip(procs, outs):
        assert p.returncode == 0, err[-3000:]
    run = tmp_path / "p0" / "run"
    assert not (tmp_path / "p1" / "run").exists()
    ref = jobs.run_job(jobs.load(job), tmp_path / "one", plots=False)
    assert ref.summary["devices"] == 1 and _summary(run / "summary.json")["devices"] == 4
    assert (run / "best.json").read_bytes() == (tmp_path / "one" / "best.json").read_bytes()
    # 'devices' says where the run was computed (4 devices against 1), not what it found
    assert _summary(run / "summary.json", "devices") == _summary(tmp_path / "one" / "summary.json", "devices")
    bests = [[json.loads(x)["best"] for x in (f / "log.jsonl").read_text().splitlines()] for f in (run, tmp_path / "one")]
    assert bests[0] == bests[1] and len(bests[0]) == 6


@pytest.mark.parametrize("victim, sig", [(0, signal.SIGKILL), pytest.param(1, signal.SIGKILL, marks=pytest.mark.slow),
                                         pytest.param(1, signal.SIGSTOP, marks=pytest.mark.slow)],
                         ids=["coordinator killed", "worker killed", "worker hangs"])
def test_a_killed_process_makes_the_other_exit_with_one_clear_line(tmp_path, victim, sig):
    """The survivor's next collective fails, or its watch (cluster.watch) finds the other
    process gone from the coordination service first: one line, exit 3 either way, and
    no abort by jax.distributed (cluster.initialize) or wait for a collective that never
    fails."""
    job = _job(tmp_path, 100_000)
    procs = _launch(job, _free_port(), tmp_path)
    log = tmp_path / "p0" / "run" / "log.jsonl"
    try:
        deadline = time.monotonic() + 300
        while not (log.exists() and log.read_bytes().count(b"\n") >= 3):
            assert time.monotonic() < deadline and all(p.poll() is None for p in procs), [p.communicate()[1][-2000:] for p in procs]
            time.sleep(0.05)
        procs[victim].send_signal(sig)
        t0 = time.monotonic()
        survivor = procs[1 - victim]
        _, err = survivor.communicate(timeout=3 * TIMEOUT)
        waited = time.monotonic() - t0
    finally:
        _stop_all(procs)
    assert survivor.returncode == 3, (survivor.returncode, err[-3000:])
    ours = [line for line in err.splitlines() if line.startswith("cpgjax")]
    assert len(ours) == 1 and re.match(rf"cpgjax optimize: error: process {1 - victim} of 2: (a collective with the other "
                                       r"processes failed|lost the other processes) \(.*\); another process has "
                                       r"probably died\. The last checkpoint in "
                                       r"run is whole: run every process again with --resume$", ours[0]), ours
    assert waited < 3 * TIMEOUT
