"""Append measured figures to benchmarks/results.json, one record each, stamped with
the machine and the date. Records from other scripts are kept as they are."""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cpgjax._io import atomic_write_text  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results.json"


def machine() -> dict:
    """Where the figures came from: host, CPU count and JAX's devices."""
    info = {"host": platform.node(), "cpu_count": os.cpu_count(), "platform": platform.platform()}
    try:
        import jax

        devs = jax.devices()
        info["jax_backend"] = jax.default_backend()
        info["jax_devices"] = [getattr(d, "device_kind", str(d)) for d in devs]
        info["jax_version"] = jax.__version__
    except Exception:  # a C-only benchmark may run without JAX
        pass
    return info


def record(records: list[dict], path: Path = RESULTS) -> None:
    """Append records; each gets ``date`` and ``machine`` unless it has them."""
    existing = json.loads(path.read_text()) if path.exists() else []
    now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    m = machine()
    for r in records:
        r.setdefault("date", now)
        r.setdefault("machine", m)
        existing.append(r)
    atomic_write_text(path, json.dumps(existing, indent=1) + "\n")
