"""Measure the exported firmware: error against the JAX rollout, simavr cycles per
update, flash and RAM (avr-size), for the issue's two targets. Appends records to
benchmarks/results.json.

    python benchmarks/firmware.py            # every case
    python benchmarks/firmware.py --drive    # the drive-map cases only (issue 12 item 7)
"""

from __future__ import annotations

import argparse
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
    return params.validate(start.replace(params=jax.tree.map(lambda a: np.asarray(a, float), top), name=job.name.replace("-", "_") + "_corner"))


def every_feature_maps(name: str, width: float = 0.0):
    """The seed's forward gait with maps that use every feature (thresholds apart; omega,
    R, X rising or falling; switched fully or partly off below or above): the same as
    tests/test_export_drive.py's."""
    import numpy as np

    from cpgjax import drive, params

    cfg = gaits.hexapod_gait("forward")
    p = cfg.params
    m = drive.DriveMap(d_lo=np.array([1.0, 1.5, 0.8]), d_hi=np.array([2.0, 3.0, 1.2]),
                       omega_hi=np.asarray(p.omega) * np.array([1.5, 0.7, 1.2]), R_hi=np.array([0.3, 0.1, 0.5]),
                       X_hi=np.array([0.1, -0.2, 0.0]), off_lo=np.array([0.0, 0.5, 1.0]), off_hi=np.array([1.0, 0.0, 0.25]),
                       width=np.float64(width))
    return params.validate(cfg.replace(params=p._replace(drive=m), default_drive=1.2, name=name))


def drive_cases() -> list:
    """Drive maps (issue 12 item 7): the drive gait (3 + hidden q) and a 3-oscillator gait
    with every map feature, along firmware-check's drive ramp; targets as the plain cases'
    and the update budget (80,000 cycles: half of T at 16 MHz) for set_drive + step."""
    return [
        ("float drive gait (3 + hidden q), pot on A0, drive ramp", [gaits.hexapod_gait("drive")], False, "hexapod3",
         {"max_err_rad": 1e-4, "cycles_per_step": 80_000}, "analog:A0"),
        ("fixed drive gait (3 + hidden q), serial byte, drive ramp", [gaits.hexapod_gait("drive")], True, "hexapod3",
         {"max_err_rad": 3e-3, "cycles_per_step": 40_000}, "serial"),
        ("float every-feature maps N=3, smooth (width 0.15)", [every_feature_maps("smooth", 0.15)], False, None,
         {"max_err_rad": 1e-4, "cycles_per_step": 80_000}, "const"),
        ("float every-feature maps N=3, sharp", [every_feature_maps("sharp")], False, None,
         {"max_err_rad": 1e-4, "cycles_per_step": 80_000}, "const"),
        ("fixed every-feature maps N=3, sharp", [every_feature_maps("sharp")], True, None,
         {"max_err_rad": 3e-3, "cycles_per_step": 40_000}, "const"),
        # Ijspeert's network with its maps (limbs off above d = 3): too slow in float.
        ("fixed salamander N=20 with drive maps, pot on A0", [networks.salamander_drive()], True, None,
         {"max_err_rad": 3e-3, "cycles_per_step": 80_000}, "analog:A0"),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drive", action="store_true", help="only the drive-map cases")
    ap.add_argument("--only", metavar="TEXT", help="only the cases whose label contains TEXT")
    args = ap.parse_args()
    # dim_sweep's hidden-oscillator levels (issue 15): 5 oscillators fit float's budget;
    # 8 need about 165,000 cycles in float (exporter.estimate_cycles, more than the whole
    # 10 ms update at 16 MHz), so the exporter asks for fixed point and they run there.
    hidden = [("float hexapod + 2 hidden (hexapod-hidden-53, box corner)", [box_corner("optimize/hexapod-hidden-53.toml")], False,
               "hexapod3", {"max_err_rad": 1e-4, "cycles_per_step": 80_000}),
              ("fixed hexapod + 5 hidden (hexapod-hidden-131, box corner)", [box_corner("optimize/hexapod-hidden-131.toml")], True,
               "hexapod3", {"max_err_rad": 3e-3, "cycles_per_step": 80_000})]
    cases = [] if args.drive else [
        # The hexapod with its registry's servo map (signs, MJCF clamps), as `cpgjax export` writes it.
        ("float hexapod, 5 seed gaits", [gaits.hexapod_gait(g) for g in gaits.GAITS], False, "hexapod3",
         {"max_err_rad": 1e-4, "cycles_per_step": 25_000, "flash_bytes": 8192, "ram_bytes": 512}),
        ("fixed salamander N=20, drive 2 and 4", [networks.salamander(2.0), networks.salamander(4.0)], True, None,
         {"max_err_rad": 3e-3, "cycles_per_step": 40_000}),
        *hidden,
    ]
    cases = [c for c in [(*c, None) for c in cases] + drive_cases() if args.only is None or args.only in c[0]]
    records = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, configs, fixed_point, robot, target, drive_input) in enumerate(cases):
            out = Path(tmp) / f"{'fx' if fixed_point else 'fl'}{k}"
            export(configs, out, fixed_point=fixed_point, robot=robot, drive_input=drive_input)
            r = firmware_check(out, traces=drive_input is not None)
            rec = {"benchmark": "firmware", "case": label, "mode": r["mode"], "n": r["n"], "gaits": r["gaits"],
                   "steps": r["steps"], "robot": robot, "toolchain": _avr_gcc_version(), "flags": "-Os", "target": target}
            rec.update({k: r[k] for k in KEYS if k in r})
            if drive_input is not None:
                # The ramp's steps run cpg_set_drive and cpg_step together; the gait runs
                # hold the default drive (the step alone): the difference is the maps' cost.
                cycles = r.pop("traces")["avr_cycles"]
                rec.update(drive_input=drive_input, drive_ramp=r["drive_ramp"], avr_cycles_per_step_ramp=r["avr_cycles_per_step_ramp"],
                           avr_cycles_per_step_const_drive=int(max(c.max() for c in cycles[:-1])),
                           avr_max_err_rad_ramp=r["avr_max_err_rad_per_run"][-1], sketch_drive=r.get("sketch_drive"))
            rec["meets_target"] = bool(
                r["avr_max_err_rad"] < target["max_err_rad"] and r["avr_cycles_per_step"] < target["cycles_per_step"]
                and r["flash_bytes"] < target.get("flash_bytes", 1 << 30) and r["ram_bytes"] < target.get("ram_bytes", 1 << 30)
            )
            print(label, {k: rec[k] for k in ("avr_max_err_rad", "avr_cycles_per_step", "flash_bytes", "ram_bytes", "meets_target")})
            records.append(rec)
    record(records)


if __name__ == "__main__":
    main()
