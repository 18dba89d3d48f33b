"""Measure the exported firmware's feedback terms and Rulkov's map (float C): error
against the JAX step fed the same recorded sensor rows (Rulkov: the one-step map error
and the free-running one), simavr cycles per 10 ms update, flash and RAM. Appends to
benchmarks/results.json (docs/firmware.md, "Feedback" and "Models").

    python benchmarks/feedback_firmware.py [--only SUBSTRING-OF-A-CASE]
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path
from unittest import mock

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record
from firmware import KEYS, _avr_gcc_version

from cpgjax import feedback, gaits
from cpgjax import params as pfile
from cpgjax.errors import ExportError
from cpgjax.export import export, exporter
from cpgjax.export.check import firmware_check
from cpgjax.export.exporter import _edges
from cpgjax.oscillators import rulkov

TEG = {"name": "teg_l", "sensor": "contact", "source": ["foot_lf", "foot_lb"], "target": "left", "term": "tegotae", "gain": -1.0}
TEG_R = {"name": "teg_r", "sensor": "contact", "source": ["foot_rf", "-foot_rb"], "target": "right", "term": "tegotae", "gain": 2.0}
OFFSET = {"name": "tilt", "sensor": "imu", "source": ["-roll"], "target": "middle", "term": "offset", "gain": 0.5}
FREQ = {"name": "go", "sensor": "joint", "source": "left", "target": "middle", "term": "frequency", "gain": 3.0}
AMP = {"name": "amp", "sensor": "contact", "source": "foot_lf", "target": "right", "term": "amplitude", "gain": 0.5}
MORE_KEYS = ("host_map_step_max_err", "avr_map_step_max_err", "sensor_channels", "sensor_rows")


def with_feedback(config, items):
    fb = feedback.from_list(items, config.joints)
    return pfile.validate(config.replace(params=config.params._replace(feedback=fb)))


def rulkov_ring(n: int, across: bool = False, g: float = 0.1) -> pfile.CPGConfig:
    """Bursting Rulkov neurons (alpha 4.1, sigma -1.5), each synapsing on both ring
    neighbours (and, with ``across``, the one opposite)."""
    G = np.zeros((n, n))
    for i in range(n):
        G[i, (i + 1) % n] = G[i, (i - 1) % n] = g
        if across:
            G[i, (i + n // 2) % n] = g / 2
    o = np.ones(n)
    p = rulkov.Params(alpha=o * 4.1, mu=o * 1e-3, sigma=o * -1.5, beta_e=np.float64(0.1), sigma_e=np.float64(0.1), g=G,
                      x_rp=np.full((n, n), -1.8), x_th=np.float64(0.0))
    s = rulkov.State(x=np.linspace(-1.0, 0.5, n), y=o * -3.0)
    joints = gaits.HEXAPOD_JOINTS if n == 3 else tuple(f"u{i}" for i in range(n))
    return pfile.validate(pfile.CPGConfig(joints, p, s, 0.01, name=f"ring{n}", model="rulkov"))


def main(only: str | None = None) -> None:
    fwd = gaits.hexapod_gait("forward")
    cases = [
        ("phase hexapod forward, open loop", [fwd], 0),
        ("phase hexapod forward, 1 tegotae term (2 feet)", [with_feedback(fwd, [TEG])], 0),
        ("phase hexapod forward, 1 frequency term (joint)", [with_feedback(fwd, [FREQ])], 0),
        ("phase hexapod forward, 1 amplitude term (1 foot)", [with_feedback(fwd, [AMP])], 0),
        ("phase hexapod forward, 1 offset term (imu roll)", [with_feedback(fwd, [OFFSET])], 0),
        ("phase hexapod forward, 5 terms, 6 channels", [with_feedback(fwd, [TEG, TEG_R, OFFSET, FREQ, AMP])], 0),
        ("phase hexapod, 5 seed gaits, tegotae on both sides in each", [with_feedback(gaits.hexapod_gait(g), [TEG, TEG_R])
                                                                          for g in gaits.GAITS], 0),
        ("fixed point: phase hexapod forward, open loop", [fwd], 0),
        ("fixed point: phase hexapod forward, 5 terms, 6 channels", [with_feedback(fwd, [TEG, TEG_R, OFFSET, FREQ, AMP])], 0),
        ("rulkov hexapod N=3, ring", [rulkov_ring(3)], 0),
        ("rulkov N=3 uncoupled", [rulkov_ring(3, g=0.0)], 0),
        ("rulkov ring N=8", [rulkov_ring(8)], 0),
        ("rulkov ring N=8 and across", [rulkov_ring(8, across=True)], 0),
        ("rulkov ring N=12", [rulkov_ring(12)], 0),  # refused by the gate
        ("rulkov ring N=12, gate lifted to measure it", [rulkov_ring(12)], 1),
    ]
    records = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, configs, lift) in enumerate(cases):
            if only is not None and only not in label:
                continue
            out = Path(tmp) / f"f{k}"
            robot = "hexapod3" if configs[0].n == 3 else None
            try:
                with mock.patch.dict(exporter.COST, {configs[0].model: dict.fromkeys(exporter.COST["hopf"], 0)} if lift else {}):
                    export(configs, out, robot=robot, fixed_point=label.startswith("fixed point"))
            except ExportError as err:
                print(label, "refused:", err)
                records.append({"benchmark": "feedback_firmware", "case": label, "model": configs[0].model, "refused": str(err)})
                continue
            r = firmware_check(out, sketch=robot is not None and configs[0].model == "phase")
            fb = configs[0].params.feedback if configs[0].model == "phase" else None
            rec = {"benchmark": "feedback_firmware", "case": label, "model": configs[0].model, "mode": r["mode"], "n": r["n"],
                   "edges": max(_edges(c) for c in configs), "terms": 0 if fb is None else len(fb.specs), "gaits": r["gaits"],
                   "steps": r["steps"], "robot": robot, "toolchain": _avr_gcc_version(), "flags": "-Os",
                   "budget_cycles": r["budget_cycles"], "fits_budget": r["fits_budget"]}
            rec.update({key: r[key] for key in KEYS + MORE_KEYS if key in r})
            print(label, {key: rec.get(key) for key in ("n", "edges", "terms", "host_max_err_rad", "avr_max_err_rad",
                                                        "avr_map_step_max_err", "avr_cycles_per_step",
                                                        "estimated_cycles_per_step", "flash_bytes", "ram_bytes",
                                                        "sketch_servo_max_err_us")})
            records.append(rec)
    record(records)


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv else None)
