"""Gradient quality study (not a test): jax.grad of the evaluate objective vs central
finite differences of the very same function, for variants of the set-up.

For each parameter group G in (omega, w, phi) with autodiff gradient g_G, u = g_G/|g_G|:
    ratio_G = (f(p + h u) - f(p - h u)) / (2 h) / |g_G|
(1 = perfect; the test demands |ratio - 1| < 0.25). Also a fixed random direction v in
each group: ratio_rand_G = FD_v / (g . v).

Usage: python benchmarks/grad_study.py --seconds 1 --starts 32 [--x64] [--solref 0.03 ...]
Prints one JSON line per (variant, point) and appends them to benchmarks/grad_study.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

GROUPS = ("omega", "w", "phi")


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--starts", type=int, default=32)
    ap.add_argument("--x64", action="store_true")
    ap.add_argument("--solref", type=float, nargs="*", default=[None], help="contact time constant(s), s; default the MJCF's")
    ap.add_argument("--solimp", type=str, nargs="*", default=["model"],
                    help="contact solimp 'dmin,dmax,width' per variant, or 'model' for the MJCF's")
    ap.add_argument("--h", type=float, nargs="*", default=[0.01, 0.03, 0.1])
    ap.add_argument("--warmup", type=float, default=5.0)
    ap.add_argument("--chunk", type=int, default=None)
    ap.add_argument("--truncate", action="store_true")
    ap.add_argument("--points", default="fwd,q1,q2,q3")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "grad_study.json"))
    a = ap.parse_args(argv)
    if a.x64:
        jax.config.update("jax_enable_x64", True)
    from cpgjax import objectives, robots, sim
    from cpgjax.params import CPGState

    dtype = jnp.float64 if a.x64 else jnp.float32
    robot = robots.get_robot("hexapod3")
    plant = sim.load_plant(robot)
    n_steps = plant.steps(a.seconds)
    n_warm = plant.steps(a.warmup)
    shifts = sim.phase_shifts(0, a.starts, dtype)
    base_cfg = robot.gait("forward")
    init = CPGState(*(jnp.asarray(x, dtype) for x in base_cfg.init))

    def obj(params, model):
        outs = sim.run_starts(plant, params, init, shifts, n_steps, n_warm, None, model,
                              chunk=a.chunk, truncate=a.truncate)
        m = sim.batch_metrics(plant, outs)
        return jnp.mean(objectives.OBJECTIVES["forward"](m))

    vg = jax.jit(jax.value_and_grad(obj))
    fwd = jax.jit(jax.vmap(obj, in_axes=(0, None)))

    rng = np.random.default_rng(1)
    pts = {}
    p0 = sim._as_params(base_cfg.params, dtype)
    pts["fwd"] = p0
    # Phase-locked points (equal frequencies, couplings strong enough to lock): where
    # the oscillators drift apart, the objective oscillates in omega on a scale of
    # 2 pi / (warm-up + horizon) and no finite difference step resolves it.
    for i, scale in enumerate((0.75, 1.0, 1.25), start=1):
        pts[f"q{i}"] = p0._replace(
            omega=p0.omega * scale,
            w=p0.w.at[1:, 0].set(jnp.asarray(rng.uniform(0.5, 1.5, 2), dtype)),
            phi=p0.phi.at[1:, 0].add(jnp.asarray(rng.normal(0, 0.3, 2), dtype)),
        )
    dirs = {g: rng.normal(size=np.shape(getattr(p0, g))) for g in GROUPS}
    records = []
    variants = [(r, i) for r in a.solref for i in a.solimp]
    for solref, solimp in variants:
        mx = plant.mjx_model
        fields = {} if solref is None else {"pair_solref": mx.pair_solref.at[:, 0].set(solref)}
        if solimp != "model":
            fields["pair_solimp"] = mx.pair_solimp.at[:, :3].set(jnp.asarray([float(v) for v in solimp.split(",")], mx.pair_solimp.dtype))
        model = mx.tree_replace(fields) if fields else mx
        for name in a.points.split(","):
            p = pts[name]
            t0 = time.time()
            value, g = vg(p, model)
            t_grad = time.time() - t0
            batch, meta = [], []
            for grp in GROUPS:
                gg = np.asarray(getattr(g, grp), float)
                u = gg / (np.linalg.norm(gg) + 1e-30)
                v = dirs[grp] / np.linalg.norm(dirs[grp])
                for kind, d in (("grad", u), ("rand", v)):
                    for h in a.h:
                        for s in (+1, -1):
                            batch.append(p._replace(**{grp: getattr(p, grp) + jnp.asarray(s * h * d, dtype)}))
                        meta.append((grp, kind, h, float(np.sum(gg * d))))
            stacked = jax.tree.map(lambda *x: jnp.stack(x), *batch)
            t0 = time.time()
            vals = np.asarray(fwd(stacked, model), float)
            t_fd = time.time() - t0
            rec = {"variant": {"seconds": a.seconds, "starts": a.starts, "x64": a.x64, "solref": solref, "solimp": solimp,
                               "chunk": a.chunk, "truncate": a.truncate, "warmup": a.warmup},
                   "point": name, "objective": float(value), "grad_finite": bool(all(np.all(np.isfinite(x)) for x in g)),
                   "grad_norm": {grp: float(np.linalg.norm(getattr(g, grp))) for grp in GROUPS},
                   "ratios": {}, "t_grad_s": round(t_grad, 1), "t_fd_s": round(t_fd, 1)}
            for i, (grp, kind, h, gd) in enumerate(meta):
                fd = (vals[2 * i] - vals[2 * i + 1]) / (2 * h)
                rec["ratios"][f"{grp}/{kind}/h={h:g}"] = round(fd / gd, 3) if gd != 0 else None
            print(json.dumps(rec), flush=True)
            records.append(rec)
    path = Path(a.out)
    old = json.loads(path.read_text()) if path.exists() else []
    path.write_text(json.dumps(old + records, indent=1) + "\n")


if __name__ == "__main__":
    main()
