"""The population sharded over 4 (forced host) devices gives the single-device result.

XLA reads the device count when JAX starts, so the comparison runs in a subprocess.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from conftest import xla_flags

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = r"""
import json, sys
import jax, numpy as np
sys.path.insert(0, "tests")
from pathlib import Path
from cpgjax import jobs
from cpgjax.optim import harness
from _jobs import write_job

assert jax.device_count() == 4, jax.devices()
tmp = Path(sys.argv[1])
out = {}
for method in ("gradient", "cmaes", "random", "hybrid"):
    job = jobs.load(write_job(tmp, f"{method}.toml", method=method, iterations=5))
    runs = {}
    for n in (4, 1):
        mesh = harness.device_mesh(jax.devices()[:n])
        r = jobs.run_job(job, tmp / f"{method}-{n}", plots=False, mesh=mesh)
        runs[n] = {"best": r.best_value, "best_json": (tmp / f"{method}-{n}" / "best.json").read_text(),
                   "log_best": [line["best"] for line in harness.RunStore(tmp / f"{method}-{n}").read_log()],
                   "devices": r.summary["devices"]}
    out[method] = runs
# the default mesh is every device
job = jobs.load(write_job(tmp, "default.toml", iterations=2))
out["default_devices"] = jobs.run_job(job, tmp / "default", plots=False).summary["devices"]
print(json.dumps(out))
"""


def test_sharded_population_equals_single_device(tmp_path):
    env = dict(os.environ, XLA_FLAGS=xla_flags("--xla_force_host_platform_device_count=4"), JAX_PLATFORMS="cpu")
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path)], check=False, cwd=ROOT, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["default_devices"] == 4
    for method in ("gradient", "cmaes", "random", "hybrid"):
        four, one = out[method]["4"], out[method]["1"]
        assert four["devices"] == 4 and one["devices"] == 1
        assert four["log_best"] == one["log_best"], method
        assert four["best_json"] == one["best_json"], method


def test_population_must_divide_over_the_devices(tmp_path):
    import jax
    import pytest

    from cpgjax import jobs
    from cpgjax.errors import JobError
    from cpgjax.optim import harness

    from _jobs import write_job

    job = jobs.load(write_job(tmp_path, population=3, iterations=1))
    fake = harness.device_mesh(jax.devices() * 2)  # a mesh of size 2 (the same device twice) is enough here
    with pytest.raises(JobError, match="'population'"):
        jobs.run_job(job, tmp_path / "run", plots=False, mesh=fake)
