"""Measure the exported firmware of the models other than the phase model (float C:
cpgjax/export/templates/cpg_hopf.c, cpg_matsuoka.c, cpg_kuramoto.c, cpg_leaky.c): error against the JAX rollout,
simavr cycles per 10 ms update, flash and RAM, at the hexapod's size and two larger
networks each; fits the exporter's cycle model (COST in cpgjax/export/exporter.py)
per model. Appends to benchmarks/results.json.

    python benchmarks/models_firmware.py [--only MODEL]
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record  # noqa: E402
from firmware import KEYS, _avr_gcc_version  # noqa: E402

from cpgjax import gaits  # noqa: E402
from cpgjax import params as pfile  # noqa: E402
from cpgjax.errors import ExportError  # noqa: E402
from cpgjax.export import export  # noqa: E402
from cpgjax.export.exporter import _edges  # noqa: E402
from cpgjax.export.check import firmware_check  # noqa: E402
from cpgjax.oscillators import hopf, kuramoto, leaky, matsuoka  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def chain(n: int, both_ways: bool) -> pfile.CPGConfig:
    """n Hopf oscillators in a travelling-wave chain (neighbours coupled, lag 2 pi / n)."""
    w, phi = np.zeros((n, n)), np.zeros((n, n))
    for i in range(n - 1):
        w[i + 1, i], phi[i + 1, i] = 2.0, -2 * np.pi / n
        if both_ways:
            w[i, i + 1], phi[i, i + 1] = 2.0, 2 * np.pi / n
    p = hopf.Params(mu=np.full(n, 0.1), omega=np.full(n, 2 * np.pi), gamma=np.float64(20.0), w=w, phi=phi)
    s = hopf.State(x=np.full(n, 0.01), y=np.zeros(n))
    return pfile.validate(pfile.CPGConfig(tuple(f"u{i}" for i in range(n)), p, s, 0.01, name=f"chain{n}", model="hopf"))


def matsuoka_ring(n: int, across: bool = False) -> pfile.CPGConfig:
    """n Matsuoka half-centres, each inhibiting both neighbours on a ring (and, with
    ``across``, the one opposite)."""
    c = np.zeros((n, n))
    for i in range(n):
        c[i, (i + 1) % n] = c[i, (i - 1) % n] = -0.3
        if across:
            c[i, (i + n // 2) % n] = -0.1
    o = np.ones(n)
    p = matsuoka.Params(tau=o * 0.1, tau_a=o * 0.5, beta=o * 2.5, w_inh=o * 2.0, s=o * 0.3, c=c)
    s = matsuoka.State(u1=np.linspace(0.0, 0.1, n), u2=np.zeros(n), v1=np.zeros(n), v2=np.zeros(n))
    return pfile.validate(pfile.CPGConfig(tuple(f"u{i}" for i in range(n)), p, s, 0.01, name=f"ring{n}", model="matsuoka"))


def kuramoto_hexapod() -> pfile.CPGConfig:
    g = gaits.hexapod_params("forward")
    p = kuramoto.Params(omega=g.omega, w=g.w, phi=g.phi)
    return pfile.validate(pfile.CPGConfig(gaits.HEXAPOD_JOINTS, p, kuramoto.State(phi=gaits.locked_phases("forward")), 0.01,
                                          name="forward", model="kuramoto"))


def kuramoto_all(n: int) -> pfile.CPGConfig:
    w = 0.5 * (1 - np.eye(n))
    phi = np.subtract.outer(np.arange(n), np.arange(n)) * (-2 * np.pi / n)
    p = kuramoto.Params(omega=np.full(n, 2 * np.pi), w=w, phi=phi * (1 - np.eye(n)))
    return pfile.validate(pfile.CPGConfig(tuple(f"u{i}" for i in range(n)), p, kuramoto.State(phi=np.zeros(n)), 0.01,
                                          name=f"all{n}", model="kuramoto"))


def kuramoto_chain(n: int, both_ways: bool) -> pfile.CPGConfig:
    w, phi = np.zeros((n, n)), np.zeros((n, n))
    for i in range(n - 1):
        w[i + 1, i], phi[i + 1, i] = 2.0, -2 * np.pi / n
        if both_ways:
            w[i, i + 1], phi[i, i + 1] = 2.0, 2 * np.pi / n
    p = kuramoto.Params(omega=np.full(n, 2 * np.pi), w=w, phi=phi)
    return pfile.validate(pfile.CPGConfig(tuple(f"u{i}" for i in range(n)), p, kuramoto.State(phi=np.zeros(n)), 0.01,
                                          name=f"chain{n}", model="kuramoto"))


def leaky_ring(n: int, across: bool = False) -> pfile.CPGConfig:
    """n leaky neurons with adaptation, each inhibiting both ring neighbours (and the one opposite)."""
    w = np.zeros((n, n))
    for i in range(n):
        w[i, (i + 1) % n] = w[i, (i - 1) % n] = -2.0
        if across:
            w[i, (i + n // 2) % n] = -1.0
    o = np.ones(n)
    p = leaky.Params(tau=o * 0.05, tau_a=o * 0.5, b=o * 2.5, I=o, theta=np.zeros(n), k=o * 0.1, w=w, gate=np.ones((n, n)))
    s = leaky.State(v=np.linspace(-0.3, 0.3, n), a=np.zeros(n))
    return pfile.validate(pfile.CPGConfig(tuple(f"u{i}" for i in range(n)), p, s, 0.01, name=f"ring{n}", model="leaky"))


def main(only: str | None = None) -> None:
    tuned = pfile.load(ROOT / "optimize" / "hexapod-forward-hopf.json")
    m3 = matsuoka_ring(3)
    cases = [
        ("hopf hexapod, tuned forward + seed cw", [tuned.replace(name="forward"), gaits.hexapod_gait("cw", model="hopf")], "hexapod3"),
        ("hopf chain N=8, one-way", [chain(8, False)], None),
        ("hopf chain N=12, both ways", [chain(12, True)], None),
        ("matsuoka hexapod N=3, ring of inhibition", [m3.replace(joints=gaits.HEXAPOD_JOINTS)], "hexapod3"),
        ("matsuoka ring N=8", [matsuoka_ring(8)], None),
        ("matsuoka ring N=8, and across", [matsuoka_ring(8, across=True)], None),  # N=12 (36) measured 95,563: over
        ("kuramoto hexapod N=3, seed forward couplings", [kuramoto_hexapod()], "hexapod3"),
        ("kuramoto chain N=8, one-way", [kuramoto_chain(8, False)], None),
        ("kuramoto N=5, all to all", [kuramoto_all(5)], None),
        ("leaky hexapod N=3, mutual inhibition", [leaky_ring(3).replace(joints=gaits.HEXAPOD_JOINTS)], "hexapod3"),
        ("leaky ring N=8", [leaky_ring(8)], None),
        ("leaky ring N=12, and across", [leaky_ring(12, across=True)], None),
    ]
    records, rows = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, configs, robot) in enumerate(cases):
            if only is not None and configs[0].model != only:
                continue
            out = Path(tmp) / f"h{k}"
            try:
                export(configs, out, robot=robot)
            except ExportError as err:  # the gate's estimate is over the budget: recorded, not fitted
                print(label, "refused:", err)
                records.append({"benchmark": "models_firmware", "case": label, "model": configs[0].model, "refused": str(err)})
                continue
            r = firmware_check(out, sketch=robot is not None)
            model = configs[0].model
            edges = max(_edges(c) for c in configs)
            rec = {"benchmark": "models_firmware", "case": label, "model": model, "mode": r["mode"], "n": r["n"], "edges": edges,
                   "gaits": r["gaits"], "steps": r["steps"], "robot": robot, "toolchain": _avr_gcc_version(), "flags": "-Os",
                   "budget_cycles": r["budget_cycles"], "fits_budget": r["fits_budget"]}
            rec.update({key: r[key] for key in KEYS if key in r})
            print(label, {key: rec.get(key) for key in ("n", "edges", "avr_max_err_rad", "avr_cycles_per_step", "flash_bytes", "ram_bytes")})
            records.append(rec)
            rows.setdefault(model, []).append((r["n"], edges, r["n"] ** 2 - edges, r["avr_cycles_per_step"]))
    for model, rs in rows.items():
        if len(rs) < 3:
            continue
        a = np.array([[1.0, n, e] for n, e, _, _ in rs])
        # Three sizes, four unknowns: the per-zero cost (flash reads and a compare) is
        # fixed at 40 and the rest fitted, then rounded up as the gate's margin.
        y = np.array([c - 40 * z for _, _, z, c in rs], float)
        fit = np.linalg.solve(a, y)
        cost = {"base": float(fit[0]), "per_osc": float(fit[1]), "per_zero": 40.0, "per_edge": float(fit[2])}
        print(model, "cycle model", cost)
        records.append({"benchmark": "models_firmware_cost_fit", "model": model, "fit": cost})
    record(records)


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv else None)
