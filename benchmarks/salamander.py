"""The salamander's gaits against the drive (issue 13 item 5): speed, frequency and the
body wave's phase lags at constant drives, walking on dry ground (d <= 3) and swimming
in deep water (d > 3), and the drive ramp in the standard pool world.

    python benchmarks/salamander.py [--seconds 6] [--warmup 5] [--ramp-seconds 30]
                                    [--figure docs/img/salamander_drive.png] [--no-record]

Part 1 runs every drive in one compiled program (cpgjax.robots.salamander.rollouts, one start
each): the body wave over the run's last half, the speed over its last two thirds with
the head's position averaged over one cycle (the robot has settled: risen to the
surface in water). Part 2 is ``cpgjax evaluate --robot salamander --gait walk --drive
"0=2,R0=2,R1=4"`` in the pool world: it walks on the ground from x = 0.5 m, crosses the
pool's edge at x = 1 m and swims. Appends one record to benchmarks/results.json and
draws the figure. Runs on CPU or GPU.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from cpgjax import cache, media, sim
from cpgjax import drive as drive_mod
from cpgjax.robots import salamander as sal

WALK = (1.5, 2.0, 2.5, 3.0)
SWIM = (3.5, 4.0, 4.5, 5.0)


def sweep(seconds: float, warmup: float) -> list[dict]:
    plant = sim.load_plant(sal.SALAMANDER)
    n = plant.steps(seconds)
    drives = WALK + SWIM
    waters = [media.Water(density=0.0) if d <= 3 else media.Water(surface_z=media.DEEP) for d in drives]
    t0 = time.perf_counter()
    out = sal.rollouts(np.repeat(np.asarray(drives)[:, None], n, 1), sal.stack_waters(waters), seconds, warmup)
    wall = time.perf_counter() - t0
    rows = []
    half, third = n // 2, n // 3
    for k, d in enumerate(drives):
        q = out.qpos[k, half:][:, plant.qadr[:6]]
        wave = sal.body_wave(q, plant.T)
        rows.append({
            "drive": d, "world": "ground" if d <= 3 else "water",
            "speed_bl_s": sal.speed(out.pos[k, third:], out.heading[k, third:], plant.T, sal.period(d)),
            "freq_hz": wave["freq_hz"], "lags_rad": [round(float(v), 4) for v in wave["lags"]],
            "wavelengths": wave["wavelengths"], "travelling": wave["travelling"],
            "min_up_z": float(out.up_z[k].min()), "mean_power_w": float(out.power[k, half:].mean()),
        })
    print(f"sweep: {len(drives)} drives x {seconds:g} s, compile + run {wall:.1f} s", file=sys.stderr)
    return rows, wall


def ramp(seconds: float) -> dict:
    """The standard pool world: walk at d = 2, then ramp to 4 over 4 s from 40 % of the run."""
    t1 = round(0.4 * seconds)
    cmd = drive_mod.parse(f"0=2,{t1}=2,{t1 + 4}=4")
    config = sal.SALAMANDER.gait("walk")
    res = sim.evaluate(sal.SALAMANDER, config, seconds, n_starts=1, world="pool", drive=cmd, return_outputs=True)
    out = res.pop("outputs")
    plant = sim.load_plant(sal.SALAMANDER)
    n = plant.steps(seconds)
    tail = n - plant.steps(4.0)  # the last 4 s
    wave = sal.body_wave(out.qpos[0, tail:][:, plant.qadr[:6]], plant.T)
    x = out.pos[0, :, 0]
    return {
        "drive": str(cmd), "seconds": seconds, "world": "pool", "shore_x_m": 1.0,
        "head_x_start_m": float(x[0]), "head_x_end_m": float(x[-1]),
        "t_head_in_water_s": float(np.argmax(x > 1.0) * plant.T) if np.any(x > 1.0) else None,
        "final_speed_bl_s": sal.speed(out.pos[0, tail:], out.heading[0, tail:], plant.T, sal.period(4.0)),
        "final_travelling": wave["travelling"], "final_freq_hz": wave["freq_hz"],
        "fell": res["fell"], "min_up_z": float(out.up_z[0].min()),
        "x": x[::10].round(4).tolist(),
    }


def figure(rows, ramp_row, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    d = [r["drive"] for r in rows]
    axes[0].plot(d, [r["speed_bl_s"] for r in rows], "o-")
    axes[0].axvline(3.0, color="grey", lw=0.8, ls="--")
    axes[0].set(xlabel="drive d", ylabel="forward speed (body lengths/s)", title="speed (ground d ≤ 3, water d > 3)")
    lags = np.degrees([r["lags_rad"] for r in rows])
    for j in range(lags.shape[1]):
        axes[1].plot(d, lags[:, j], "o-", label=f"joint {j + 1}→{j + 2}")
    axes[1].axvline(3.0, color="grey", lw=0.8, ls="--")
    axes[1].set(xlabel="drive d", ylabel="phase lag (deg)", title="body wave: lag of each joint behind the one ahead")
    axes[1].legend(fontsize=7)
    if ramp_row is not None:
        t = np.arange(len(ramp_row["x"])) * 0.1
        axes[2].plot(t, ramp_row["x"])
        axes[2].axhline(ramp_row["shore_x_m"], color="tab:blue", lw=0.8, ls="--", label="pool edge")
        axes[2].set(xlabel="t (s)", ylabel="head x (m)", title=f"ramp {ramp_row['drive']}")
        axes[2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--warmup", type=float, default=5.0)
    ap.add_argument("--ramp-seconds", type=float, default=30.0, help="0 skips the ramp")
    ap.add_argument("--figure", default=str(Path(__file__).resolve().parents[1] / "docs/img/salamander_drive.png"))
    ap.add_argument("--no-record", action="store_true")
    args = ap.parse_args(argv)
    cache.enable()
    rows, wall = sweep(args.seconds, args.warmup)
    for r in rows:
        print(f"d={r['drive']:.1f} {r['world']:6s} speed {r['speed_bl_s']:+.3f} BL/s  f {r['freq_hz']:.2f} Hz  "
              f"lags {np.round(r['lags_rad'], 2)} rad  wavelengths {r['wavelengths']:.2f}  travelling {r['travelling']:.2f}  "
              f"up_z >= {r['min_up_z']:.2f}")
    ramp_row = ramp(args.ramp_seconds) if args.ramp_seconds > 0 else None
    if ramp_row:
        print({k: v for k, v in ramp_row.items() if k != "x"})
    if args.figure:
        figure(rows, ramp_row, args.figure)
    if not args.no_record:
        from _results import record

        record([{"benchmark": "salamander_drive", "seconds": args.seconds, "warmup": args.warmup,
                 "sweep_compile_and_run_s": wall, "rows": rows, "ramp": ramp_row}])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
