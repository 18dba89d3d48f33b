"""Issue 14, 4(c): the hexapod walked by Hopf oscillators after tuning
(optimize/hexapod-forward-hopf.toml -> optimize/hexapod-forward-hopf.json), against
the seed's phase-model forward gait and its untuned Hopf conversion, under one
protocol: 16 starts, 5 s of physics after the tuning job's 30 s CPG warm-up.
Appends to benchmarks/results.json. CPU or GPU:

    python benchmarks/hopf_walk.py [--starts 16] [--seconds 5]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record  # noqa: E402

from cpgjax import gaits, robots, sim  # noqa: E402
from cpgjax import params as pfile  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("forward_m", "lateral_m", "yaw_rad", "cost_of_transport", "fell", "fell_fraction", "diverged")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--starts", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--warmup", type=float, default=30.0)
    args = ap.parse_args()
    robot = robots.get_robot("hexapod3")
    gaits_ = {
        "phase: seed forward gait": gaits.hexapod_gait("forward"),
        "hopf: seed forward gait converted (untuned)": gaits.hexapod_gait("forward", model="hopf"),
        "hopf: tuned (optimize/hexapod-forward-hopf.json)": pfile.load(ROOT / "optimize" / "hexapod-forward-hopf.json"),
    }
    records = []
    for label, config in gaits_.items():
        res = sim.evaluate(robot, config, args.seconds, n_starts=args.starts, warmup=args.warmup)
        rec = {"benchmark": "hopf_walk", "gait": label, "model": config.model, "n_starts": args.starts,
               "seconds": args.seconds, "warmup": args.warmup, **{k: res[k] for k in KEYS}}
        print(f"{label}: forward {res['forward_m']:.4f} m, lateral {res['lateral_m']:.4f} m, fell {res['fell_fraction']:.2f}")
        records.append(rec)
    base = records[0]["forward_m"]
    for rec in records:
        rec["forward_over_phase_seed"] = rec["forward_m"] / base if base else None
    record(records)


if __name__ == "__main__":
    main()
