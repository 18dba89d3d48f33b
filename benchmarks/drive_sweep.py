"""Phase differences of a drive network against the drive (a bifurcation-style sweep):

    python benchmarks/drive_sweep.py [--params FILE] [--out docs/img/drive-sweep.png]

For each drive on a grid the CPG alone runs ``--settle`` s at that constant drive, from
the sweep's previous end state (up the grid, then down again, so hysteresis shows as two
branches), and the phase of every oscillator relative to the first is sampled at the end,
with each oscillator's amplitude. Default: the built-in ``drive`` gait. No physics; one
compiled program (the drive is data). Prints the table as JSON lines; draws the figure.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from cpgjax import cache, drive, gaits, network, params


def sweep(config, levels, settle: float):
    """[(direction, d, relative phases (N,) rad in (-pi, pi], amplitudes (N,) rad)]."""
    rows = []
    for direction, grid in (("up", levels), ("down", levels[::-1])):
        cfg = config
        for d in grid:
            traj = network.simulate(cfg, settle, drive=drive.constant_command(float(d)))
            last = traj.state
            phi = np.asarray(last.phi[-1], float)
            rel = np.mod(phi - phi[0] + np.pi, 2 * np.pi) - np.pi
            rows.append((direction, float(d), rel, np.asarray(last.r[-1], float)))
            cfg = cfg.replace(init=jax_free(last))
    return rows


def jax_free(states):
    return type(states)(*(np.asarray(a[-1], float) for a in states))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", help="a params file with drive maps (default: the built-in 'drive' gait)")
    ap.add_argument("--lo", type=float, default=0.5)
    ap.add_argument("--hi", type=float, default=3.5)
    ap.add_argument("--n", type=int, default=31)
    ap.add_argument("--settle", type=float, default=10.0, help="s at each drive")
    ap.add_argument("--out", default="docs/img/drive-sweep.png")
    args = ap.parse_args(argv)
    cache.enable()
    config = gaits.hexapod_gait("drive") if args.params is None else params.load(args.params)
    levels = np.linspace(args.lo, args.hi, args.n)
    rows = sweep(config, levels, args.settle)
    for direction, d, rel, r in rows:
        print(json.dumps({"dir": direction, "drive": round(d, 4), "phase_rad": np.round(rel, 3).tolist(), "r_rad": np.round(r, 3).tolist()}))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax_r) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, height_ratios=[2, 1])
    for k, joint in enumerate(config.joints[1:], start=1):
        for direction, marker in (("up", "o"), ("down", "x")):
            pts = [(d, np.degrees(rel[k])) for dd, d, rel, _ in rows if dd == direction]
            ax.plot(*zip(*pts), marker, ms=4, label=f"{joint} - {config.joints[0]} ({direction})", color=f"C{k}")
    for k, joint in enumerate(config.joints):
        pts = [(d, r[k]) for dd, d, _, r in rows if dd == "up"]
        ax_r.plot(*zip(*pts), "-", label=joint, color=f"C{k}")
    ax.set_ylabel("phase relative to the first oscillator (deg)")
    ax.set_yticks(range(-180, 181, 90))
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"{config.name or 'network'}: locked phases against a constant drive ({args.settle:g} s at each)")
    ax_r.set_ylabel("amplitude r (rad)")
    ax_r.set_xlabel("drive d")
    ax_r.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
