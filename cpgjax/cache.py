"""Compiling once, and fast: JAX's persistent compilation cache, on by default for
cpgjax commands, and XLA's CPU code generator as cpgjax sets it.

MJX programs take tens of seconds to minutes to compile on a CPU; with the cache a
repeated job or command loads them from disk instead. The location is
``$CPGJAX_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/cpgjax/jax`` (``~/.cache/cpgjax/jax``);
``CPGJAX_CACHE_DIR=off`` disables it.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path | None:
    value = os.environ.get("CPGJAX_CACHE_DIR")
    if value is not None:
        return None if value.lower() in ("", "0", "off", "none") else Path(value).expanduser()
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "cpgjax" / "jax"


# XLA:CPU's fusion emitters (its default code generator) compile MJX's programs about
# 1.4-1.5x slower than the elemental emitters beside them, and their code runs slower:
# the hexapod's 1 s objective compiled in 8.0 s and ran in 0.043 s with them, 5.6 s and
# 0.024 s without; its gradient 49.1 s / 0.32 s against 33.2 s / 0.27 s (2 idle cores,
# jaxlib 0.10.2; benchmarks/xla_cpu_flags.py, docs/reliability.md). Only the CPU backend
# reads these; a flag the user's XLA_FLAGS already names is left as the user set it.
CPU_FLAGS = ("--xla_cpu_use_fusion_emitters=false",)


def set_cpu_flags() -> str:
    """Add :data:`CPU_FLAGS` to ``$XLA_FLAGS``; XLA reads it when JAX's backend starts, so
    this counts only before the process's first computation (as :func:`enable` is called
    by the CLI, the benchmarks and the notebooks). Returns the flags."""
    flags = os.environ.get("XLA_FLAGS", "")
    for flag in CPU_FLAGS:
        if flag.split("=")[0] not in flags:
            flags = f"{flags} {flag}".strip()
    os.environ["XLA_FLAGS"] = flags
    return flags


def enable(path: str | os.PathLike | None = None, min_compile_secs: float = 1.0) -> Path | None:
    """Set XLA's CPU flags (:func:`set_cpu_flags`) and point JAX's persistent cache at
    ``path`` (default :func:`cache_dir`). Returns the cache's folder."""
    set_cpu_flags()
    import jax

    target = Path(path) if path is not None else cache_dir()
    if target is None:
        return None
    target.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(target))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", float(min_compile_secs))
    return target
