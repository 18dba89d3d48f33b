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

import jax  # noqa: E402

from cpgjax import cache  # noqa: E402

CACHE_DIR = cache.enable()

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def x64():
    """Run the test body with float64 enabled."""
    with jax.enable_x64(True):
        yield


def pytest_collection_modifyitems(config, items):
    """Files with slow tests (MJX gradient compiles, minutes each) first, each file's
    tests in their own order: with two workers taking whole files (scripts/test), the
    longest files start at once instead of one of them being last, alone."""
    slow = {item.path for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.path not in slow)  # stable: file and test order kept
