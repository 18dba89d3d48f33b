"""JAX's persistent compilation cache, on by default for jobs: an MJX gradient compiles in
minutes on a small CPU, and a second run of the same job should not pay that again."""

from __future__ import annotations

import os
from pathlib import Path

ENV = "CPGJAX_CACHE_DIR"


def default_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "cpgjax" / "jax"


def cache_dir(explicit: str | os.PathLike | None = None) -> Path:
    """Where compiled programs go: ``explicit``, else ``$CPGJAX_CACHE_DIR``, else ~/.cache/cpgjax/jax."""
    if explicit:
        return Path(explicit).expanduser()
    env = os.environ.get(ENV)
    return Path(env).expanduser() if env else default_dir()


def enable(explicit: str | os.PathLike | None = None) -> Path:
    import jax

    path = cache_dir(explicit)
    path.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(path))
    # Cache anything that took a second to compile; the CPG-only programs are cheap anyway.
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
    return path
