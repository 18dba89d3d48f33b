"""Steady swimming of tuned salamander gaits (issue 13 item 6): what a job's short
objective rewarded, seen over a longer run on held-out starts.

A job scores the head's forward metres over its horizon from rest, start-up included;
this runs each params file (and the job's start gait) for ``--seconds`` after the job's
warm-up, in the job's world, on ``--starts`` starts of another seed, and reports the
forward metres and the speed over the run's last two thirds in body lengths per second
(cpgjax.robots.salamander.speed, per start, then the mean). One compile serves every
file. Appends one record to benchmarks/results.json.

    python benchmarks/salamander_steady.py optimize/salamander-swim-cpu.toml NAME=best.json ...
        [--seconds 4] [--starts 8] [--seed 1000] [--label "CPU 2-core"] [--no-record]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np
from _results import record


def steady(robot, cfg, seconds: float, starts: int, seed: int, warmup: float, world) -> dict:
    from cpgjax import sim
    from cpgjax.robots import salamander as sal

    r = sim.evaluate(robot, cfg, seconds, seed=seed, objective="forward", n_starts=starts, warmup=warmup,
                     world=world, return_outputs=True)
    o = r["outputs"]
    third = o.pos.shape[1] // 3
    speeds = [sal.speed(o.pos[k, third:], o.heading[k, third:], float(cfg.T)) for k in range(o.pos.shape[0])]
    return {"forward_m": r["objective"], "speed_bl_s": float(np.mean(speeds)),
            "speed_bl_s_min": float(np.min(speeds)), "speed_bl_s_max": float(np.max(speeds)),
            "fell": r["fell"], "diverged": r["diverged"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("job", help="the job file whose robot, world and warm-up to use (its start gait is the first row)")
    ap.add_argument("params", nargs="+", metavar="NAME=FILE", help="params files to score, each with a row name")
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1000, help="the starts' seed (the jobs' searched starts use the job's seed)")
    ap.add_argument("--label", default="")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args(argv)
    files = []
    for spec in a.params:
        name, eq, path = spec.partition("=")
        if not eq or not name or not path:
            ap.error(f"'{spec}' is not NAME=FILE")
        files.append((name, path))

    from cpgjax import cache, jobs, params, robots, sim
    from cpgjax.errors import InputError

    try:
        job = jobs.load(a.job)
        cfgs = [("start", jobs.start_config(job))] + [(name, params.load(path)) for name, path in files]
    except InputError as err:
        print(f"salamander_steady: {err}", file=sys.stderr)
        return 2
    cache.enable()
    robot = robots.get_robot(job.robot)
    warmup = job.options.get("warmup", sim.DEFAULT_WARMUP)
    world = job.options.get("world")
    rows = []
    t0 = time.perf_counter()
    for name, cfg in cfgs:
        row = {"name": name, **steady(robot, cfg, a.seconds, a.starts, a.seed, warmup, world)}
        rows.append(row)
        print(json.dumps(row), flush=True)
    out = {"benchmark": "salamander_steady", "label": a.label, "job": job.name, "seconds": a.seconds, "starts": a.starts,
           "seed": a.seed, "warmup": warmup, "world": world, "files": dict(files), "rows": rows,
           "wall_s_incl_compile": time.perf_counter() - t0,
           "speed_window": "last two thirds of the run, head displacement along its mean heading"}
    if not a.no_record:
        record([out])
    return 0 if all(not r["diverged"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
