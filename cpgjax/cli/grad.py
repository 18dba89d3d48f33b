"""cpgjax grad: the objective that ``cpgjax evaluate`` prints, and its gradient w.r.t.
the CPG parameters (autodiff through MJX)."""

from __future__ import annotations

import json

import numpy as np

from cpgjax.cli.common import add_source
from cpgjax.cli.evaluate import add_robot_args, load_robot_source

FIELDS = ("omega", "w", "phi", "R", "X")

EXAMPLE = "cpgjax grad --robot hexapod3 --params forward.json --seconds 1 --json"


def add_parser(sub):
    p = sub.add_parser("grad", help="gradient of the evaluate objective w.r.t. omega, w, phi, R, X and any drive maps "
                                    "(another model: its params)")
    add_source(p)
    add_robot_args(p, "physics duration, s (after the warm-up)")
    return p


def run(args) -> int:
    from cpgjax import sim

    robot, config = load_robot_source(args)
    value, g = sim.grad(robot, config, args.seconds, seed=args.seed, objective=args.objective, world=args.world,
                        n_starts=args.starts, warmup=args.warmup)
    fields = FIELDS if config.model == "phase" else g._fields  # another model: all its params
    grads = {k: np.asarray(getattr(g, k), float).tolist() for k in fields}
    if getattr(g, "drive", None) is not None:
        # drive maps (the salamander): at the default drive their values, not the base
        # fields, set the gait (at d >= d_hi omega and R have no effect: gradient 0)
        grads["drive"] = {k: np.asarray(getattr(g.drive, k), float).tolist() for k in g.drive._fields}
    finite = all(np.all(np.isfinite(getattr(g, k))) for k in fields)
    finite = finite and all(np.all(np.isfinite(v)) for v in grads.get("drive", {}).values())
    out = {"robot": robot.name, "objective_name": args.objective, "objective": value, "grad": grads, "finite": bool(finite)}
    args.stdout.write(json.dumps(out) + "\n")
    return 0
