"""Measure the exported firmware: error against the JAX rollout, simavr cycles per
update, flash and RAM (avr-size), for the issue's two targets. Appends records to
benchmarks/results.json.

    python benchmarks/firmware.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record  # noqa: E402

from cpgjax import gaits, networks  # noqa: E402
from cpgjax.export import export  # noqa: E402
from cpgjax.export.check import firmware_check  # noqa: E402

KEYS = ("host_max_err_rad", "avr_max_err_rad", "host_avr_max_diff_rad", "avr_cycles_per_step", "avr_cycles_per_step_mean",
        "avr_ms_per_step", "flash_bytes", "ram_bytes", "stack_bytes_cpg_step", "sketch_flash_bytes", "sketch_ram_bytes",
        "sketch_servo_max_err_us", "estimated_cycles_per_step")


def _avr_gcc_version() -> str:
    return subprocess.run(["avr-gcc", "--version"], check=False, capture_output=True, text=True).stdout.splitlines()[0]


def box_corner(job_file: str):
    """A job's start gait with every searched variable at its upper bound: all couplings
    on (the most work per update) and the fastest frequencies (the largest fixed-point
    steps). The worst case the firmware must run for any point of that job's box."""
    import jax
    import numpy as np

    from cpgjax import jobs, params
    from cpgjax.optim.space import decode, make_space

    job = jobs.load(Path(__file__).resolve().parents[1] / job_file)
    start = jobs.start_config(job)
    space = jobs.make_space(job, start)
    top = decode(make_space(space.base, space.variables, "project"), np.ones(space.dim))
    return params.validate(start.replace(params=jax.tree.map(lambda a: np.asarray(a, float), top), name=f"{job.name} corner"))


def main() -> None:
    # dim_sweep's hidden-oscillator levels (issue 15): 5 oscillators fit float's budget;
    # 8 need about 165,000 cycles in float (exporter.estimate_cycles, more than the whole
    # 10 ms update at 16 MHz), so the exporter asks for fixed point and they run there.
    hidden = [("float hexapod + 2 hidden (hexapod-hidden-53, box corner)", [box_corner("optimize/hexapod-hidden-53.toml")], False,
               "hexapod3", {"max_err_rad": 1e-4, "cycles_per_step": 80_000}),
              ("fixed hexapod + 5 hidden (hexapod-hidden-131, box corner)", [box_corner("optimize/hexapod-hidden-131.toml")], True,
               "hexapod3", {"max_err_rad": 3e-3, "cycles_per_step": 80_000})]
    cases = [
        # The hexapod with its registry's servo map (signs, MJCF clamps), as `cpgjax export` writes it.
        ("float hexapod, 5 seed gaits", [gaits.hexapod_gait(g) for g in gaits.GAITS], False, "hexapod3",
         {"max_err_rad": 1e-4, "cycles_per_step": 25_000, "flash_bytes": 8192, "ram_bytes": 512}),
        ("fixed salamander N=20, drive 2 and 4", [networks.salamander(2.0), networks.salamander(4.0)], True, None,
         {"max_err_rad": 3e-3, "cycles_per_step": 40_000}),
        *hidden,
    ]
    records = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, configs, fixed_point, robot, target in cases:
            out = Path(tmp) / ("fx" if fixed_point else "fl")
            export(configs, out, fixed_point=fixed_point, robot=robot)
            r = firmware_check(out)
            rec = {"benchmark": "firmware", "case": label, "mode": r["mode"], "n": r["n"], "gaits": r["gaits"],
                   "steps": r["steps"], "robot": robot, "toolchain": _avr_gcc_version(), "flags": "-Os", "target": target}
            rec.update({k: r[k] for k in KEYS if k in r})
            rec["meets_target"] = bool(
                r["avr_max_err_rad"] < target["max_err_rad"] and r["avr_cycles_per_step"] < target["cycles_per_step"]
                and r["flash_bytes"] < target.get("flash_bytes", 1 << 30) and r["ram_bytes"] < target.get("ram_bytes", 1 << 30)
            )
            print(label, {k: rec[k] for k in ("avr_max_err_rad", "avr_cycles_per_step", "flash_bytes", "ram_bytes", "meets_target")})
            records.append(rec)
    record(records)


if __name__ == "__main__":
    main()
