"""The salamander's gradient through MJX against central finite differences of the same
objective (issue 15 item 4; the hexapod's check is tests/test_sim_grad.py).

The objective is ``cpgjax grad --robot salamander``'s (``sim.grad``: the swim gait's drive
maps at their default drive, d = 5 = d_hi, so the drive maps' high values are what moves
the gait). Per group of what optimize/salamander-swim.toml searches (every phase bias
``phi``, the body's ``drive.R_hi``, its tied ``drive.omega_hi``) and a direction d (the
group's normalised gradient, and a fixed random unit vector): the central difference
(f(p + h d) - f(p - h d)) / 2h against the autodiff directional derivative g . d. One
gradient compile, one forward compile (every perturbed point in one vmapped batch).

Usage:
  python benchmarks/salamander_grad.py [--seconds 0.5 --starts 2 --warmup 1 --h 0.01] [--profile 0.05] [--no-record]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record

BODY = tuple(f"body_{s}{k}" for s in "lr" for k in range(8))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=0.5)
    ap.add_argument("--starts", type=int, default=2)
    ap.add_argument("--warmup", type=float, default=1.0)
    ap.add_argument("--world", default="water")
    ap.add_argument("--h", type=float, default=0.01, help="FD step along a unit direction (rad, rad/s)")
    ap.add_argument("--profile", type=float, default=0.0, metavar="SPAN",
                    help="also f at 10 points in [-SPAN, SPAN] along each group's direction, and the fitted slope")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args(argv)

    import jax
    import jax.numpy as jnp
    import numpy as np

    from cpgjax import cache, robots, sim
    from cpgjax import drive as drive_mod

    cache.enable()
    robot = robots.get_robot("salamander")
    cfg = robot.gait("swim")
    body = np.asarray([cfg.joints.index(j) for j in BODY])
    t0 = time.perf_counter()
    value, g = sim.grad(robot, cfg, a.seconds, seed=0, n_starts=a.starts, warmup=a.warmup, world=a.world)
    t_grad = time.perf_counter() - t0

    f = sim.make_objective(robot, a.seconds, "forward", a.starts, 0, init=cfg.init, warmup=a.warmup, T=float(cfg.T),
                           drive=drive_mod.constant_command(cfg.default_drive), world=a.world)
    p = jax.tree.map(jnp.asarray, cfg.params)

    # (name, gradient restricted to the group as a full-shape array, how to add a step to p)
    def phi_add(p, d):
        return p._replace(phi=p.phi + d)

    def r_hi_add(p, d):
        return p._replace(drive=p.drive._replace(R_hi=p.drive.R_hi + d))

    def om_add(p, d):  # tied, as the job searches it: one number moves every body frequency
        return p._replace(drive=p.drive._replace(omega_hi=p.drive.omega_hi + d))

    g_r = np.zeros_like(np.asarray(g.drive.R_hi, float))
    g_r[body] = np.asarray(g.drive.R_hi, float)[body]
    tied = np.zeros_like(g_r)
    tied[body] = 1.0
    g_om = float(np.sum(np.asarray(g.drive.omega_hi)[body]))  # d f / d (the tied body frequency)
    rng = np.random.default_rng(7)
    v_phi, v_r = rng.normal(size=g.phi.shape), rng.normal(size=g_r.shape) * tied
    # group -> (how a step enters p, its autodiff gradient as a full array, directions: name -> unit vector)
    groups = {
        "phi": (phi_add, np.asarray(g.phi, float), {"grad": g.phi / np.linalg.norm(g.phi), "rand": v_phi / np.linalg.norm(v_phi)}),
        "drive.R_hi[body]": (r_hi_add, g_r, {"grad": g_r / np.linalg.norm(g_r), "rand": v_r / np.linalg.norm(v_r)}),
        "drive.omega_hi[body, tied]": (om_add, tied * g_om / 16, {"tied": tied}),  # d = one unit of the tied variable
    }
    fwd = jax.jit(jax.vmap(f))
    stack = lambda pts: jax.tree.map(lambda *x: jnp.stack(x), *pts)
    rows, profiles = [], []
    t0 = time.perf_counter()
    batch, meta = [], []
    for name, (add, gg, dirs) in groups.items():
        for kind, d in dirs.items():
            batch += [add(p, jnp.asarray(s * a.h * d, jnp.float32)) for s in (1, -1)]
            meta.append((name, kind, float(np.sum(gg * d)), float(np.linalg.norm(gg)) if kind != "tied" else abs(g_om)))
    vals = np.asarray(fwd(stack(batch)), float)
    t_fwd = time.perf_counter() - t0
    for i, (name, kind, gd, norm) in enumerate(meta):
        fd = (vals[2 * i] - vals[2 * i + 1]) / (2 * a.h)
        rows.append({"group": name, "direction": kind, "fd": fd, "autodiff": gd, "group_grad_norm": norm,
                     "rel_err_of_norm": abs(fd - gd) / norm if norm else None})
    if a.profile:  # f at len(batch) points along each group's first direction: the same batch shape, the same program
        for name, (add, gg, dirs) in groups.items():
            kind, d = next(iter(dirs.items()))
            t = np.linspace(-a.profile, a.profile, len(batch))
            fv = np.asarray(fwd(stack([add(p, jnp.asarray(tk * d, jnp.float32)) for tk in t])), float)
            lin = np.polyfit(t, fv, 1)
            quad = np.polyfit(t, fv, 2)
            profiles.append({"group": name, "direction": kind, "span": a.profile, "t": t.tolist(), "f": fv.tolist(),
                             "slope_linear_fit": float(lin[0]), "slope_at_0_quadratic_fit": float(quad[1]),
                             "residual_std_quadratic_fit": float(np.std(fv - np.polyval(quad, t))),
                             "autodiff": float(np.sum(gg * d))})
    finite = all(bool(np.all(np.isfinite(np.asarray(x)))) for x in jax.tree.leaves(g))
    # What the CLI prints for a phase model (cli/grad.FIELDS) against what moves the gait at d = d_hi.
    norms = {k: float(np.linalg.norm(np.asarray(getattr(g, k)))) for k in ("omega", "w", "phi", "R", "X")}
    norms |= {f"drive.{k}": float(np.linalg.norm(np.asarray(getattr(g.drive, k)))) for k in g.drive._fields}
    rec = {"benchmark": "salamander_grad_fd", "seconds": a.seconds, "starts": a.starts, "warmup": a.warmup, "world": a.world,
           "h": a.h, "objective": value, "finite": finite, "rows": rows, "profiles": profiles, "grad_norms": norms,
           "grad_wall_s_incl_compile": t_grad, "fd_batch_wall_s_incl_compile": t_fwd, "backend": jax.default_backend()}
    print(json.dumps(rec, indent=1))
    if not a.no_record:
        record([rec])
    return 0 if finite else 1


if __name__ == "__main__":
    sys.exit(main())
