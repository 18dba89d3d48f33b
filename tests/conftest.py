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

CACHE_DIR = Path(os.environ.setdefault("CPGJAX_CACHE_DIR", str(Path(__file__).resolve().parents[1] / ".jax_cache")))
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", str(CACHE_DIR))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "1")

import jax  # noqa: E402

jax.config.update("jax_compilation_cache_dir", str(CACHE_DIR))
jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def x64():
    """Run the test body with float64 enabled."""
    with jax.enable_x64(True):
        yield
