"""Test-wide settings.

JAX's persistent compilation cache is shared by every test and every CLI
subprocess the tests start, so each MJX program compiles once per machine
(compiles take tens of seconds on 2 CPU cores). float64 is switched on only
inside the tests that compare against float64 references (``x64`` fixture), so
MJX tests run in the float32 a user gets by default.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# Subprocesses (CLI tests) inherit the variable, so they share the same cache;
# CPGJAX_CACHE_DIR=off runs the suite with it off, as for the library.
os.environ.setdefault("CPGJAX_CACHE_DIR", str(Path(__file__).resolve().parents[1] / ".jax_cache"))

# The suite is compile-bound (short horizons, many programs). Beside cpgjax's own CPU
# flag (the elemental emitters: cache.enable below adds it), the suite runs LLVM without
# its expensive passes (no clear gain measured on an idle machine, no loss either;
# benchmarks/xla_cpu_flags.py; the suite's timed runs used it). Not -O0: with the
# elemental emitters it compiles a program's arithmetic differently per shape, and four
# bit-for-bit tests (sharded = one device, two processes = one) failed
# (docs/reliability.md). Subprocesses inherit the flags, so the CLI tests compile the same
# programs; a user's own XLA_FLAGS win.
os.environ.setdefault("XLA_FLAGS", "--xla_llvm_disable_expensive_passes=true")

import _schedule  # noqa: E402
import jax  # noqa: E402

from cpgjax import cache  # noqa: E402

CACHE_DIR = cache.enable()

ROOT = Path(__file__).resolve().parents[1]


def xla_flags(extra: str) -> str:
    """The suite's XLA flags (above, and cpgjax's own from cache.enable) plus ``extra``,
    for a subprocess that needs a flag of its own (a device count): what it computes must
    come from the code generator the in-process reference used, or "bit for bit"
    compares two code generators."""
    return f"{os.environ.get('XLA_FLAGS', '')} {extra}".strip()


@pytest.fixture
def x64():
    """Run the test body with float64 enabled."""
    with jax.enable_x64(True):
        yield


def pytest_xdist_make_scheduler(config, log):
    """With two workers taking whole files (scripts/test), hand out files by measured
    weight (tests/_schedule.py) rather than by test count."""
    if config.getvalue("dist") != "loadfile" or (weights := _schedule.load()) is None:
        return None
    return _schedule.WeightedFiles(config, log, weights=weights)


def pytest_runtest_logreport(report):
    """With CPGJAX_TEST_TIMES=FILE, append each test phase's duration to FILE as it ends
    (one JSON line: a run cut short still leaves its times), to weigh the files
    (tests/_schedule.py)."""
    path = os.environ.get("CPGJAX_TEST_TIMES")
    if path and not os.environ.get("PYTEST_XDIST_WORKER"):  # xdist's workers report to the controller
        import json

        line = {"nodeid": report.nodeid, "when": report.when, "s": round(report.duration, 3), "outcome": report.outcome,
                "worker": getattr(report, "node", None) and report.node.gateway.id}
        with open(path, "a") as f:
            f.write(json.dumps(line) + "\n")
