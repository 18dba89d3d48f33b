"""What the built-in ``drive`` gait does, in the figures of issue 12 item 5:

    python benchmarks/drive_gait.py [--starts 16] [--seconds 5] [--ramp 2] [--no-record]

``cpgjax evaluate``'s protocol (default 16 starts, 10 s warm-up), five runs:

* the seed's ``cw`` and ``forward`` gaits (the references);
* ``drive`` at its low drive (1): |yaw| >= 80 % of cw's, |forward| <= 0.02 m;
* ``drive`` at its high drive (3): forward >= 80 % of the seed forward's, |yaw| <= 0.3 rad;
* a ramp from 1 to 3 in ``--ramp`` s, then ``--seconds`` s scored: forward >= 70 % of the
  steady high-drive distance over as long, no start falls; and the reverse ramp (3 to
  1): the turn it reaches against the steady low-drive turn.

Prints one JSON object and appends it to benchmarks/results.json (``pass`` says whether
each target is met). Runs on CPU or GPU; compile time is included in ``wall_s``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cpgjax import cache, drive, robots, sim

LOW, HIGH = 1.0, 3.0


def figures(starts: int, seconds: float, ramp: float) -> dict:
    robot = robots.get_robot("hexapod3")
    gait = robot.gait("drive")
    total = ramp + seconds

    def run(config, cmd=None, length=seconds):
        r = sim.evaluate(robot, config, length, n_starts=starts, drive=None if cmd is None else drive.parse(cmd))
        return r

    def after(r):  # the segment after the ramp (the command's last breakpoint)
        return r["segments"][-1]

    cw, fwd = run(robot.gait("cw")), run(robot.gait("forward"))
    low, high = run(gait, f"{LOW:g}"), run(gait, f"{HIGH:g}")
    # the steady runs over the same stretch as the ramps score: held drive, same breakpoints
    up = after(run(gait, f"0={LOW:g},{ramp:g}={HIGH:g}", total))
    steady_hi = after(run(gait, f"0={HIGH:g},{ramp:g}={HIGH:g}", total))
    down = after(run(gait, f"0={HIGH:g},{ramp:g}={LOW:g}", total))
    steady_lo = after(run(gait, f"0={LOW:g},{ramp:g}={LOW:g}", total))
    out = {
        "seed_cw_yaw_rad": cw["yaw_rad"], "seed_forward_m": fwd["forward_m"],
        "low_yaw_rad": low["yaw_rad"], "low_forward_m": low["forward_m"], "low_fell": low["fell"],
        "high_forward_m": high["forward_m"], "high_yaw_rad": high["yaw_rad"], "high_fell": high["fell"],
        "ramp_up_after_forward_m": up["forward_m"], "steady_high_after_forward_m": steady_hi["forward_m"],
        "ramp_up_fell": up["fell"],
        "ramp_down_after_yaw_rad": down["yaw_rad"], "steady_low_after_yaw_rad": steady_lo["yaw_rad"],
        "ramp_down_fell": down["fell"],
    }
    out["pass"] = {
        "low_turn": abs(low["yaw_rad"]) >= 0.8 * abs(cw["yaw_rad"]) and abs(low["forward_m"]) <= 0.02,
        "high_walk": high["forward_m"] >= 0.8 * fwd["forward_m"] and abs(high["yaw_rad"]) <= 0.3,
        "ramp_up": up["forward_m"] >= 0.7 * steady_hi["forward_m"] and not up["fell"],
        "ramp_down_turns": abs(down["yaw_rad"]) >= 0.7 * abs(steady_lo["yaw_rad"]) and not down["fell"],
    }
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=5.0, help="s scored (each level; after each ramp)")
    ap.add_argument("--ramp", type=float, default=2.0, help="s the drive takes from one level to the other")
    ap.add_argument("--no-record", action="store_true")
    args = ap.parse_args(argv)
    cache.enable()
    t0 = time.perf_counter()
    rec = {"benchmark": "drive_gait", "starts": args.starts, "seconds": args.seconds, "ramp_s": args.ramp,
           **figures(args.starts, args.seconds, args.ramp)}
    rec["wall_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(rec, indent=1))
    if not args.no_record:
        from _results import record

        record([rec])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
