"""Write the notebooks from the cell sources below (outputs are never committed).

Run ``python notebooks/_build.py`` after editing; the test suite executes every
``notebooks/*.ipynb`` so none can rot.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent


def write(name: str, cells: list[tuple[str, str]]) -> None:
    nb = new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [new_markdown_cell(src) if kind == "md" else new_code_cell(src) for kind, src in cells]
    nbformat.write(nb, HERE / name)


CPG_BASICS = [
    ("md", """# CPG basics: the seed's oscillator network

The amplitude-controlled phase oscillators of Crespi et al. (2008), as the seed report runs
them on its 3-servo hexapod: phases $\\phi_i$, critically damped amplitudes $r_i$ and offsets
$x_i$, output $\\theta_i = x_i + r_i \\sin\\phi_i$, Euler steps of $T = 10$ ms.

This notebook shows the limit cycle, phase locking and its range, and reproduces the seed's
perturbation-recovery and gait-transition figures."""),
    ("code", """import math
import numpy as np
import matplotlib.pyplot as plt
import jax

import cpgjax
from cpgjax import gaits, network
from cpgjax.params import CPGParams, CPGState

jax.config.update("jax_enable_x64", True)
print(cpgjax.__version__, gaits.GAITS)"""),
    ("md", """## The limit cycle
From any start, $(r\\cos\\phi, r\\sin\\phi)$ spirals onto the circle of radius $R$: the
amplitude equation is a critically damped second-order system with its fixed point at $R$."""),
    ("code", """config = gaits.hexapod_gait("forward")
fig, ax = plt.subplots(figsize=(4.5, 4.5))
for r0, dr0 in [(0.0, 0.0), (1.2, 0.0), (0.3, 1.5), (1.0, -1.0)]:
    init = config.init._replace(r=np.full(3, r0), dr=np.full(3, dr0))
    traj = network.rollout(config.params, init, config.T, 1500)
    r, phi = np.asarray(traj.state.r[:, 1]), np.asarray(traj.state.phi[:, 1])
    ax.plot(np.degrees(r * np.cos(phi)), np.degrees(r * np.sin(phi)), lw=0.8, label=f"r0={r0}, dr0={dr0}")
R = np.degrees(config.params.R[1])
ax.add_patch(plt.Circle((0, 0), R, fill=False, color="k", ls="--"))
ax.set_aspect("equal"); ax.set_xlabel("r cos φ (deg)"); ax.set_ylabel("r sin φ (deg)")
ax.set_title("left oscillator: limit cycle at R = 40°"); ax.legend(fontsize=7)
r_end = float(traj.state.r[-1, 1]); print(f"final r = {math.degrees(r_end):.4f} deg (R = {R:.1f} deg)")
assert abs(r_end - config.params.R[1]) < 1e-3"""),
    ("md", """## Phase locking and its range
Two oscillators with $w_{12} = w_{21} = w$ and amplitudes $r$: the phase difference
$\\psi$ obeys $\\dot\\psi = \\Delta\\omega - 2wr\\sin\\psi$ (Adler's equation). They lock at a common
frequency when $|\\Delta\\omega| \\le 2wr$ and slip at $\\sqrt{\\Delta\\omega^2 - (2wr)^2}$ otherwise."""),
    ("code", """def two(d_omega, w=0.5, r=1.0):
    p = CPGParams(np.array([5.0, 5.0 + d_omega]), np.array([[0, w], [w, 0.0]]), np.zeros((2, 2)),
                  np.full(2, r), np.zeros(2), np.float64(2.0), np.float64(2.0))
    s = CPGState(np.array([0.0, 2.0]), np.full(2, r), np.zeros(2), np.zeros(2), np.zeros(2))
    traj = network.rollout(p, s, 0.01, 20000, method="rk4")
    psi = np.asarray(traj.state.phi[:, 1] - traj.state.phi[:, 0])
    return (psi[-1] - psi[10000]) / (100.0)

d = np.linspace(0, 2.0, 21)
slip = np.array([two(x) for x in d])
theory = np.sqrt(np.clip(d**2 - 1.0, 0, None))
plt.figure(figsize=(5, 3))
plt.plot(d, slip, "o", label="simulated"); plt.plot(d, theory, "-", label="Adler: √(Δω² − (2wr)²)")
plt.axvline(1.0, color="k", ls=":", label="locking range 2wr = 1 rad/s")
plt.xlabel("Δω (rad/s)"); plt.ylabel("phase slip rate (rad/s)"); plt.legend(); plt.tight_layout()
print("max deviation from theory:", float(np.max(np.abs(slip - theory))))"""),
    ("md", """## Recovery from perturbations (the seed's recovery figure)
The forward gait at steady state; at the dashed lines the state is kicked (phases,
amplitudes, offsets). The network returns to its pattern."""),
    ("code", """settled = config.replace(init=config.init._replace(r=config.params.R))
rng = np.random.default_rng(3)
kicks = [network.Perturbation(t, {"phi": rng.normal(0, 1.0, 3), "r": rng.normal(0, 0.15, 3), "x": rng.normal(0, 0.1, 3)})
         for t in (5.0, 15.0, 25.0)]
traj = network.simulate(settled, 40.0, perturbations=kicks)
fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 5), sharex=True)
for i, j in enumerate(config.joints):
    a1.plot(traj.t, np.degrees(traj.theta[:, i]), label=j)
a1.set_ylabel("θ (deg)"); a1.legend(ncol=3)
a2.plot(traj.t, np.degrees(traj.state.r[:, 0]), label="r middle (deg)")
a2.plot(traj.t, np.degrees(traj.state.x[:, 0]), label="x middle (deg)")
a2.plot(traj.t, np.mod(traj.state.phi[:, 0], 2 * np.pi) * 10, lw=0.5, label="φ middle mod 2π (×10 rad)")
a2.set_xlabel("t (s)"); a2.legend(ncol=3)
for a in (a1, a2):
    for k in kicks:
        a.axvline(k.time, color="k", ls="--")
lag = np.angle(np.exp(1j * (traj.state.phi[-1, 1] - traj.state.phi[-1, 0] + math.pi / 2)))
print(f"left-middle phase error at the end: {lag:.2e} rad")"""),
    ("md", """## Gait transitions (the seed's transition figure)
Forward, then clockwise at $t = 12$ s, then backward at $t = 20$ s, by switching the
couplings abruptly as the seed does. Amplitudes are normalised by 40° (sides) and 12°
(middle) as in its figure.

One finding: forward → cw moves the right leg's target phase by exactly π, which is the
*repelling* fixed point of its phase equation. From a perfectly locked state the switch would
stall there; on the robot, noise pushes it off. We add a 0.05 rad nudge at each switch."""),
    ("code", """switches = [network.Switch(12.0, gaits.hexapod_params("cw")), network.Switch(20.0, gaits.hexapod_params("backward"))]
nudges = [network.Perturbation(t, {"phi": [0.0, 0.05, 0.05]}) for t in (12.0, 20.0)]
traj = network.simulate(settled, 60.0, switches=switches, perturbations=nudges)
norm = np.degrees(config.params.R)
fig, ax = plt.subplots(figsize=(10, 3.5))
for i, j in enumerate(config.joints):
    ax.plot(traj.t, np.degrees(traj.theta[:, i]) / norm[i] + 2.5 * i, label=j)
for t in (12.0, 20.0):
    ax.axvline(t, color="k", lw=2)
ax.set_yticks([0, 2.5, 5.0], config.joints); ax.set_xlabel("t (s)"); ax.set_title("normalised joint outputs θ/A")
rel = np.angle(np.exp(1j * (traj.state.phi[-1] - traj.state.phi[-1, 0])))
print("final phases relative to middle (rad):", np.round(rel, 3), "-> backward expects [0, +π/2, -π/2]")"""),
]


def main() -> int:
    write("01_cpg_basics.ipynb", CPG_BASICS)
    return 0


if __name__ == "__main__":
    sys.exit(main())
