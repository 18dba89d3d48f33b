"""JAX's persistent compilation cache, on by default for cpgjax commands.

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


def enable(path: str | os.PathLike | None = None, min_compile_secs: float = 1.0) -> Path | None:
    """Point JAX's persistent cache at ``path`` (default :func:`cache_dir`). Returns it."""
    import jax

    target = Path(path) if path is not None else cache_dir()
    if target is None:
        return None
    target.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(target))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", float(min_compile_secs))
    return target
