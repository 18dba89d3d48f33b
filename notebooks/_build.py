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


def build(name: str, cells: list[tuple[str, str]]) -> nbformat.NotebookNode:
    nb = new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [new_markdown_cell(src) if kind == "md" else new_code_cell(src) for kind, src in cells]
    for k, cell in enumerate(nb.cells):  # stable ids, so a rebuild changes only the cells edited
        cell.id = f"{Path(name).stem[:2]}-{k:02d}"
    return nb


def write(name: str, cells: list[tuple[str, str]]) -> None:
    nbformat.write(build(name, cells), HERE / name)


# First code cell of every notebook. The test suite sets CPGJAX_REPO to the checkout whose
# notebooks it runs, so they import that checkout's cpgjax (not whichever one is installed),
# and CPGJAX_NOTEBOOK_OUT to a temporary folder for the files they write.
SETUP = """import os
import sys
from pathlib import Path

if os.environ.get("CPGJAX_REPO"):
    sys.path.insert(0, os.environ["CPGJAX_REPO"])
import cpgjax
from cpgjax import cache, render

render.configure_gl()  # MuJoCo chooses its GL when first imported: OSMesa on a machine without a screen
cache.enable()  # JAX's persistent compilation cache: a program compiled once loads from disk next time
OUT = Path(os.environ.get("CPGJAX_NOTEBOOK_OUT", "notebook_out"))
OUT.mkdir(parents=True, exist_ok=True)
print("cpgjax", cpgjax.__version__, "from", Path(cpgjax.__file__).parent)
"""

CPG_BASICS = [
    ("md", """# CPG basics: the seed's oscillator network

The amplitude-controlled phase oscillators of Crespi et al. (2008), as the seed report runs
them on its 3-servo hexapod: phases $\\phi_i$, critically damped amplitudes $r_i$ and offsets
$x_i$, output $\\theta_i = x_i + r_i \\sin\\phi_i$, Euler steps of $T = 10$ ms.

This notebook shows the limit cycle, phase locking and its range, and reproduces the seed's
perturbation-recovery and gait-transition figures."""),
    ("code", SETUP),
    ("code", """import math
import numpy as np
import matplotlib.pyplot as plt
import jax

from cpgjax import gaits, network
from cpgjax.params import CPGParams, CPGState

jax.config.update("jax_enable_x64", True)
print(gaits.GAITS)"""),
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


HEXAPOD_MJX = [
    ("md", """# The hexapod in MJX: four gaits, joint traces, paths, a gait diagram, a video

The seed's micro hexapod (`mjcf/hexapod3.xml`: three SG90-class servos, a middle bar that
tilts the body onto one side's feet, the front and back legs of a side coupled) driven by the
seed's four gaits, each run through the evaluation protocol of `cpgjax evaluate`
(`sim.evaluate`): 10 s of CPG alone so that amplitudes and phases settle, then the robot is
placed on the floor and CPG and physics run together. Details: `docs/sim.md`.

One MJX program serves all four gaits (the gait parameters are arguments, not constants);
it compiles in about 10 s on a laptop CPU, once: JAX's persistent cache keeps it."""),
    ("code", SETUP),
    ("code", """import numpy as np
import matplotlib.pyplot as plt
from IPython.display import Image, display

from cpgjax import plots, robots, sim

robot = robots.get_robot("hexapod3")
plant = sim.load_plant(robot)
GAITS = ("forward", "backward", "cw", "ccw")
SECONDS = 3.0  # of physics, after the warm-up

results = {g: sim.evaluate(robot, robot.gait(g), SECONDS, n_starts=1, return_outputs=True) for g in GAITS}
outs = {g: r.pop("outputs") for g, r in results.items()}
print(f"{'gait':9s} {'forward (cm)':>12s} {'lateral (cm)':>12s} {'yaw (deg)':>10s} {'energy (J)':>10s}  fell")
for g, r in results.items():
    print(f"{g:9s} {100 * r['forward_m']:12.1f} {100 * r['lateral_m']:12.1f} {np.degrees(r['yaw_rad']):10.1f} {r['energy_j']:10.2f}  {r['fell']}")

# The gaits do what their names say (docs/sim.md: about 3.6-4 cm/s and 0.7 rad/s once warmed up).
assert results["forward"]["forward_m"] > 0.05 and results["backward"]["forward_m"] < -0.05
assert results["cw"]["yaw_rad"] < -0.5 and results["ccw"]["yaw_rad"] > 0.5
assert not any(r["fell"] for r in results.values())"""),
    ("md", """## Joint traces
The CPG set-points $\\theta_i$ (what the oscillators ask for) against the angles the servos
reach in the physics. The side servos saturate at about 10° of error (SG90 stall torque), so
the legs lag their set-points while they carry the body. In forward and backward the left and
right servos turn the same way (they are mirrored, so the CPG's left and right outputs are in
antiphase), and the right trace hides the left one."""),
    ("code", """t = np.arange(1, plant.steps(SECONDS) + 1) * plant.T
jnt = plant.mj_model.jnt_qposadr[[plant.mj_model.actuator_trnid[a, 0] for a in range(plant.mj_model.nu)]]
fig, axes = plt.subplots(len(GAITS), 1, figsize=(10, 8), sharex=True)
for ax, g in zip(axes, GAITS):
    o = outs[g]
    for i, name in enumerate(robot.oscillators):
        ax.plot(t, np.degrees(o.ctrl[0, :, i]), color=f"C{i}", lw=0.8, ls="--")
        ax.plot(t, np.degrees(o.qpos[0, :, jnt[i]]), color=f"C{i}", label=name)
    ax.set_ylabel(f"{g}\\n(deg)")
    ax.grid(alpha=0.3)
axes[0].legend(ncol=3, loc="upper right", title="joint angle (solid), servo target (dashed)", fontsize=8, title_fontsize=8)
axes[-1].set_xlabel("time after the warm-up (s)")
fig.suptitle("joint angles in the physics and the CPG's servo targets (deg)")
fig.tight_layout()"""),
    ("md", """## Trajectories
The torso seen from above: forward and backward walk along the heading they start with,
cw and ccw turn in place."""),
    ("code", """fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
for k, g in enumerate(GAITS):
    xy = 100 * outs[g].pos[0, :, :2]
    ax1.plot(xy[:, 0], xy[:, 1], color=f"C{k}", label=g)
    ax1.plot(*xy[0], "o", color=f"C{k}", ms=4)
    ax1.plot(*xy[-1], "s", color=f"C{k}", ms=4)
    yaw = np.unwrap(outs[g].heading[0])
    ax2.plot(np.arange(len(yaw)) * plant.T, np.degrees(yaw - yaw[0]), color=f"C{k}", label=g)
ax1.set_aspect("equal", adjustable="datalim"); ax1.set_xlabel("x (cm)"); ax1.set_ylabel("y (cm)")
ax1.set_title("torso path (o start, □ end)"); ax1.legend(); ax1.grid(alpha=0.3)
ax2.set_xlabel("time after the warm-up (s)"); ax2.set_ylabel("heading change (deg, ccw positive)")
ax2.set_title("yaw"); ax2.legend(); ax2.grid(alpha=0.3)
fig.tight_layout()"""),
    ("md", """## Gait diagrams
Which feet touch the ground when (black: on the ground). Forward walks on two tripods: left
front, left back and right middle together, then right front, right back and left middle.
Turning clockwise puts the feet down in the same pattern: what differs is which way each side
sweeps while it stands."""),
    ("code", """feet = sim.foot_names(plant)
fig, axes = plt.subplots(1, 2, figsize=(12, 2.8), sharey=True)
for ax, g in zip(axes, ("forward", "cw")):
    c = np.asarray(outs[g].contact[0], bool)
    for k in range(len(feet)):
        on = c[:, k]
        starts = np.flatnonzero(on & ~np.r_[False, on[:-1]])
        ends = np.flatnonzero(on & ~np.r_[on[1:], False])
        ax.broken_barh([(t[s], t[e] - t[s] + plant.T) for s, e in zip(starts, ends)], (k - 0.4, 0.8), color="k")
    ax.set_yticks(range(len(feet)), feet); ax.set_xlabel("time after the warm-up (s)"); ax.set_title(g)
fig.tight_layout()
fwd = np.asarray(outs["forward"].contact[0], bool)
tripod_a = fwd[:, [0, 1, 5]].all(axis=1).mean()  # lf, lb, mr down together
tripod_b = fwd[:, [2, 3, 4]].all(axis=1).mean()  # rf, rb, ml down together
print(f"tripod A (lf, lb, mr) down {100 * tripod_a:.0f} % of the time, tripod B (rf, rb, ml) {100 * tripod_b:.0f} %")
assert (fwd[:, 0] & fwd[:, 2]).mean() < 0.35  # the two front feet are rarely down together"""),
    ("md", """The same run as `cpgjax evaluate --gait forward --seconds 3 --starts 1 --save f.npz`
followed by `cpgjax plot f.npz --out f.png` draws it (joint traces, phase differences, the
gait diagram and the torso path):"""),
    ("code", """run = sim.to_run(plant, robot.gait("forward"), outs["forward"])
plots.plot_run(OUT / "forward.png", run)
display(Image(filename=str(OUT / "forward.png"), width=700))"""),
    ("md", """## A rendered video
MuJoCo's offscreen renderer (OSMesa here), the camera following the torso, as
`cpgjax render --gait forward --seconds 3 --out forward.gif` writes it."""),
    ("code", """gif = OUT / "forward.gif"
render.write_rollout_video(plant, outs["forward"].qpos[0], gif, fps=12.5, width=240, height=180)
print(f"{gif.name}: {gif.stat().st_size / 1e3:.0f} kB")
display(Image(filename=str(gif)))
frames = render.render_frames(plant.mj_model, outs["cw"].qpos[0, ::60], 240, 180, distance=0.3, track_body=plant.torso)
fig, axes = plt.subplots(1, len(frames), figsize=(2.4 * len(frames), 2.2))
for ax, f, k in zip(axes, frames, range(len(frames))):
    ax.imshow(f); ax.set_axis_off(); ax.set_title(f"cw, t = {0.6 * k + plant.T:.2f} s", fontsize=9)
fig.tight_layout()"""),
]


EXPORT = [
    ("md", """# Export: a C header, a C99 update and an Arduino sketch, checked against JAX

`cpgjax export` turns gaits into firmware for the seed's robot (an ATmega328P at 16 MHz);
`cpgjax firmware-check` builds what was exported with gcc on the host and avr-gcc for the
ATmega328P, runs it (natively and in the simavr simulator) and compares every step with the
float64 JAX rollout. Here both run from Python, the way the commands call them:

```bash
cpgjax gait forward > forward.json && cpgjax gait cw > cw.json
cpgjax export forward.json cw.json --out hexapod   # robot hexapod3: its servo signs and joint ranges
cpgjax firmware-check hexapod --json
```

Besides two of the seed's gaits, the export holds an optimised one: the result of the
CPG-only job `optimize/cpg-track.toml` (the forward gait retuned to 1.5 Hz by gradient
search, a few seconds; see notebook 03), as `best.json` of `cpgjax optimize` would give it.
Number formats, budgets and measured figures: `docs/firmware.md`."""),
    ("code", SETUP),
    ("code", """import numpy as np
import matplotlib.pyplot as plt
from IPython.display import Markdown, display

from cpgjax import gaits, jobs
from cpgjax.export import export
from cpgjax.export.check import firmware_check

REPO = Path(cpgjax.__file__).resolve().parents[1]
tuned = jobs.run_job(jobs.load(REPO / "optimize" / "cpg-track.toml"), OUT / "cpg-track", force=True)
print(f"tuned: omega {tuned.best.params.omega[0]:.3f} rad/s (seed: {gaits.hexapod_gait('forward').params.omega[0]:.3f}), "
      f"objective {tuned.best_value:.1e} rad² from {tuned.start_value:.1e}")
configs = [gaits.hexapod_gait("forward"), gaits.hexapod_gait("cw"), tuned.best]
# C names for the gaits: a job's best.json is named after the job ('cpg-track'), not a C identifier.
exported = export(configs, OUT / "hexapod", names=["forward", "cw", "tuned"], robot="hexapod3")
print(exported.summary())
header = (OUT / "hexapod" / "cpg_gaits.h").read_text().splitlines()
print("\\n".join(line for line in header[:60] if line.strip())[:2500])"""),
    ("md", """## The firmware check
Each gait for 1,000 steps (10 s) from its initial state, then a run that switches
forward -> cw -> tuned every 300 steps: on the host, on the ATmega328P in simavr, and in JAX (float64).
The sketch itself (with the Arduino core and the servo driver) is built and run in simavr for
3 s too."""),
    ("code", """check = firmware_check(OUT / "hexapod", traces=True)
tr = check.pop("traces")
for key in ("host_max_err_rad", "avr_max_err_rad", "host_avr_max_diff_rad", "avr_cycles_per_step", "budget_cycles",
            "fits_budget", "flash_bytes", "ram_bytes", "stack_bytes_cpg_step", "sketch_flash_bytes", "sketch_ram_bytes",
            "sketch_servo_max_err_us"):
    print(f"{key:24s} {check.get(key)}")
assert check["host_max_err_rad"] < 1e-4 and check["avr_max_err_rad"] < 1e-4 and check["fits_budget"]"""),
    ("md", """## Error over time
$|\\\\theta_\\\\mathrm{C} - \\\\theta_\\\\mathrm{JAX}|$, the largest over the three joints at each step, for
the float32 C update on the host (gcc, glibc's libm) and on the AVR (avr-gcc, avr-libc's libm):
float32 rounding, far below a servo's resolution (about 1e-2 rad)."""),
    ("code", """T = configs[0].T
labels = [f"{r['kind']}: {' -> '.join(r['gaits'])}" for r in check["runs"]]
fig, axes = plt.subplots(1, len(labels), figsize=(3.6 * len(labels), 3.2), sharey=True)
for ax, label, ref, host, avr in zip(axes, labels, tr["reference"], tr["host"], tr["avr"]):
    t = np.arange(1, len(ref)) * T  # row 0 is the state cpg_init sets, equal in both
    ax.semilogy(t, np.abs(host - ref).max(axis=1)[1:], lw=0.7, label="host (gcc)")
    ax.semilogy(t, np.abs(avr - ref).max(axis=1)[1:], lw=0.7, ls="--", label="AVR (simavr)")
    ax.set_title(label); ax.set_xlabel("time (s)"); ax.grid(alpha=0.3, which="both")
axes[0].set_ylabel("|θ_C − θ_JAX|, max over joints (rad)"); axes[0].legend()
fig.tight_layout()"""),
    ("md", """## Cycles per update on the ATmega328P
Counted by simavr between the edges of a pin the check firmware raises around each
`cpg_step`. The budget is half of the 10 ms step at 16 MHz."""),
    ("code", """fig, ax = plt.subplots(figsize=(10, 3.2))
for label, c in zip(labels, tr["avr_cycles"]):
    ax.plot(np.arange(1, len(c) + 1) * T, c, lw=0.7, label=label)
ax.axhline(check["budget_cycles"], color="r", ls="--", label=f"budget {check['budget_cycles']:,} cycles")
ax.set_ylim(0, 1.1 * check["budget_cycles"]); ax.set_xlabel("time (s)"); ax.set_ylabel("cycles per cpg_step")
ax.set_title(f"max {check['avr_cycles_per_step']:,} cycles = {check['avr_ms_per_step']:.2f} ms at 16 MHz"); ax.legend(fontsize=8)
ax.grid(alpha=0.3); fig.tight_layout()"""),
    ("md", """## Float against fixed point
The same three gaits exported with `--fixed-point` (integer phases, a Q15 sine table):
larger error, bit-identical on host and AVR, and far fewer cycles. The table gives flash and
static RAM of the check firmware (the CPG and a small main) and of the whole sketch."""),
    ("code", """fixed = firmware_check(export(configs, OUT / "hexapod_fixed", names=["forward", "cw", "tuned"], fixed_point=True,
                             robot="hexapod3").out)
rows = [("max error vs JAX, host (rad)", "host_max_err_rad", "{:.1e}"), ("max error vs JAX, AVR (rad)", "avr_max_err_rad", "{:.1e}"),
        ("host vs AVR (rad)", "host_avr_max_diff_rad", "{:.1e}"), ("cycles per step (max)", "avr_cycles_per_step", "{:,}"),
        ("flash, check firmware (B)", "flash_bytes", "{:,}"), ("static RAM, check firmware (B)", "ram_bytes", "{:,}"),
        ("stack of cpg_step (B)", "stack_bytes_cpg_step", "{:,}"), ("flash, sketch (B of 28,672)", "sketch_flash_bytes", "{:,}"),
        ("static RAM, sketch (B of 2,048)", "sketch_ram_bytes", "{:,}")]
table = ["| | float | fixed point |", "|---|---|---|"]
table += [f"| {name} | {fmt.format(check[key])} | {fmt.format(fixed[key])} |" for name, key, fmt in rows]
display(Markdown("\\n".join(table)))
assert fixed["host_avr_max_diff_rad"] == 0.0 and fixed["avr_cycles_per_step"] < check["avr_cycles_per_step"]
fig, ax = plt.subplots(figsize=(6, 2.6))
names = ["flash (check)", "flash (sketch)", "RAM (check)", "RAM (sketch)"]
keys = ["flash_bytes", "sketch_flash_bytes", "ram_bytes", "sketch_ram_bytes"]
y = np.arange(len(keys))
ax.barh(y - 0.2, [check[k] for k in keys], 0.4, label="float"); ax.barh(y + 0.2, [fixed[k] for k in keys], 0.4, label="fixed point")
ax.set_yticks(y, names); ax.set_xscale("log"); ax.set_xlabel("bytes"); ax.legend(); ax.grid(alpha=0.3, axis="x")
fig.tight_layout()"""),
]


OPTIMISATION = [
    ("md", """# Optimisation jobs: objective curves, gradient search against CMA-ES and random search

`cpgjax optimize JOB.toml` runs a job file (`optimize/*.toml`): a robot and an objective, the
start gait, which parameters vary within which bounds, a method (`gradient`, `cmaes` or
`random`) and a budget in simulator steps that every method gets in full. Here the jobs run
from Python (`cpgjax.jobs.run_job`, what the command calls), with each method on the same
budget.

1. A CPG-only job (`optimize/cpg-track.toml`, no physics: seconds per method): tune frequency
   and phase lags so that the joints follow the forward gait at 1.5 Hz.
2. The hexapod job (`optimize/hexapod-forward.toml`) in MJX, shrunk to a smoke-test size so
   that it runs in CI in seconds; set `CPGJAX_NOTEBOOK_FULL=1` to run the shipped budget with
   all three methods instead (recorded on a 2-core CPU: about 3 minutes for the gradient
   search, half a minute each for CMA-ES and random search).
3. The comparison on the shipped hexapod job as `benchmarks/optim_compare.py` recorded it."""),
    ("code", SETUP),
    ("code", """import json

import numpy as np
import matplotlib.pyplot as plt
from IPython.display import Image, Markdown, display

from cpgjax import jobs
from cpgjax.optim import report

REPO = Path(cpgjax.__file__).resolve().parents[1]
METHODS = ("gradient", "cmaes", "random")
FULL = os.environ.get("CPGJAX_NOTEBOOK_FULL") == "1"


def read_log(folder):
    return [json.loads(line) for line in (Path(folder) / "log.jsonl").read_text().splitlines()]"""),
    ("md", """## 1. A CPG-only job: the three methods on one budget
The objective is minus the mean squared difference (rad²) between the joint angles and the
target gait's over 2 s, so 0 is perfect. The methods agree on the frequency, not on the phase
lag: over 2 s the lag barely changes the joint angles, because the seed's weak couplings lock
phases over tens of seconds (`docs/sim.md`)."""),
    ("code", """track = jobs.load(REPO / "optimize" / "cpg-track.toml")
print(f"{track.name}: {track.objective}, population {track.population}, budget {track.budget_sim_steps:,} steps, "
      f"varies {[v.param for v in track.vary]}")
runs = {m: jobs.run_job(track, OUT / "track" / m, method=m, force=True) for m in METHODS}
for m, o in runs.items():
    print(f"{m:9s} best {o.best_value:10.2e} rad²  (start {o.start_value:.2e})  {o.iterations} iterations, {o.sim_steps:,} steps  "
          f"{o.summary['variables']}")
assert len({o.sim_steps for o in runs.values()}) == 1  # the same budget for every method
assert all(o.best_value > o.start_value for o in runs.values())
assert runs["gradient"].best_value > runs["random"].best_value  # the gradient gets closer than random sampling"""),
    ("code", """FLOOR = 1e-16
fig, ax = plt.subplots(figsize=(8, 4))
for k, (m, o) in enumerate(runs.items()):
    log = read_log(o.out)
    steps = np.array([line["sim_steps"] for line in log])
    # An exact match (error 0) is drawn at the floor of the axis.
    ax.semilogy(steps, np.maximum([-line["best"] for line in log], FLOOR), color=f"C{k}", label=f"{m}: best so far")
    ax.semilogy(steps, np.maximum([-line["f_max"] for line in log], FLOOR), color=f"C{k}", alpha=0.3, lw=0.8)
ax.set_xlabel("simulator steps (CPG steps, all members together)"); ax.set_ylabel("tracking error, −objective (rad²)")
ax.set_ylim(FLOOR / 3, None)
ax.set_title(f"{track.name}: same budget for each method (faint: each iteration's best)"); ax.grid(alpha=0.3, which="both"); ax.legend()
fig.tight_layout()"""),
    ("md", """## 2. The hexapod in MJX
The shipped job (2 s horizon, 4 starts, 30 s warm-up, population 8, 10⁶ physics steps)
shrunk to the settings of the optimiser's end-to-end test (`tests/test_optim_mjx.py`:
population 2, one start, a 0.1 s horizon, a 0.5 s warm-up), so that the MJX program that test
compiled loads from JAX's cache. A 0.1 s horizon scores a lurch, not a gait: this shows the
mechanics of a job (the files it writes, its figures), not what the search finds; section 3
does."""),
    ("code", """text = (REPO / "optimize" / "hexapod-forward.toml").read_text()
if FULL:
    hex_methods, n_iter = METHODS, None  # the shipped budget
else:
    hex_methods, n_iter = ("cmaes", "random"), 15  # the same tiny budget for each
    for old, new in [("horizon = 2.0", "horizon = 0.1"), ("population = 8", "population = 2"), ("n_starts = 4", "n_starts = 1"),
                     ("warmup = 30.0", "warmup = 0.5"), ('method = "gradient"', 'method = "cmaes"'), ("sim_steps = 1_000_000", "iterations = 2")]:
        assert old in text, old
        text = text.replace(old, new)
path = OUT / "hexapod.toml"
path.write_text(text)
hexjob = jobs.load(path)
hex_runs = {m: jobs.run_job(hexjob, OUT / "hexapod" / m, method=m, iterations=n_iter, force=True) for m in hex_methods}
for m, o in hex_runs.items():
    print(f"{m:9s} best {100 * o.best_value:6.2f} cm in {hexjob.horizon:g} s (start gait {100 * o.start_value:.2f} cm), "
          f"{o.iterations} iterations, {o.sim_steps:,} physics steps")
    assert o.best_value >= o.start_value - 1e-6 or o.iterations == 0
print("files:", sorted(p.name for p in hex_runs["cmaes"].out.iterdir()))
report.plot_objective(OUT / "hexapod_objective.png", {m: read_log(o.out) for m, o in hex_runs.items()},
                      title=f"{hexjob.name}: {hexjob.horizon:g} s, population {hexjob.population}", unit="m")
display(Image(filename=str(OUT / "hexapod_objective.png"), width=600))
display(Image(filename=str(hex_runs["cmaes"].out / "trajectory.png"), width=420))"""),
    ("md", """## 3. Gradient search, CMA-ES and random search on the shipped job (recorded)
`python benchmarks/optim_compare.py optimize/hexapod-forward.toml --seeds 0 1 2` runs the
shipped job with each method and seed and records, per run, the best objective (forward
metres in 2 s, mean of 4 starts), the same gait re-evaluated on 16 held-out starts, and the
simulator steps until the best-so-far first reached 90 % of the best any method found.
Steps are forward steps for every method; a gradient step also costs its backward pass
(the recorded cost factor)."""),
    ("code", """records = json.loads((REPO / "benchmarks" / "results.json").read_text())
rec = [r for r in records if r.get("benchmark") == "optim_compare" and r.get("job") == "hexapod-forward" and "variant" not in r]
if not rec:
    print("no recorded optim_compare runs in benchmarks/results.json")
else:
    latest = max(r["date"] for r in rec)
    rec = [r for r in rec if r["date"] == latest]
    summary = next((r for r in records if r.get("benchmark") == "optim_compare_summary" and r.get("date") == latest), {})
    rows = ["| method | seed | best (cm) | held-out (cm) | start (cm) | steps to 90 % target |", "|---|---|---|---|---|---|"]
    for r in rec:
        reach = "not reached" if r["steps_to_target"] is None else f"{r['steps_to_target']:,}"
        rows.append(f"| {r['method']} | {r['seed']} | {100 * r['best']:.2f} | {100 * r['holdout_best']:.2f} | {100 * r['start_value']:.2f} | {reach} |")
    display(Markdown(f"Recorded {latest} on {rec[0].get('backend', '?')}:\\n\\n" + "\\n".join(rows)))
    if summary:
        print(f"gradient wall time per forward step / CMA-ES's: {summary['gradient_cost_factor_wall_per_forward_step_vs_cmaes']:.1f}")
    fig, ax = plt.subplots(figsize=(6, 3))
    for k, m in enumerate(METHODS):
        mine = [r for r in rec if r["method"] == m]
        ax.scatter([k] * len(mine), [100 * r["holdout_best"] for r in mine], color=f"C{k}", label=m, zorder=3)
    ax.axhline(100 * np.mean([r["holdout_start"] for r in rec]), color="k", ls="--", label="start gait")
    ax.set_xticks(range(len(METHODS)), METHODS); ax.set_ylabel("forward in 2 s, held-out starts (cm)")
    ax.set_title("best gait per run"); ax.grid(alpha=0.3); ax.legend(fontsize=8); fig.tight_layout()"""),
]


DRIVE = [
    ("md", """# The drive gait: one parameter set that turns at low drive and walks at high drive

One scalar drive $d$ sets every oscillator's frequency $\\omega_i(d)$, amplitude $R_i(d)$ and
offset $X_i(d)$ (drive maps, after Ijspeert's salamander; `docs/cpg.md`). The built-in gait
`drive` (`cpgjax gait drive --json`, tuned by `optimize/hexapod-drive.toml`) has the seed's
three oscillators (`middle`, `left`, `right`) and a hidden fourth, `q`, which couples like the
others but drives no servo. Its couplings and phase biases are the same at every drive: the
gait changes because `q`'s amplitude fades as the drive rises. At $d = 1$ the hexapod turns
clockwise in place, at $d = 3$ it walks forward.

1. The drive maps: $\\omega$ and $R$ of each oscillator against $d$.
2. The CPG alone, settled at each drive: which oscillator locks where, and which fades.
3. The hexapod in MJX under a drive ramp 1 → 3: the turn, then the walk.
4. The transition as a video.

By default this runs a small version (a 4.5 s run, 17 drive levels, a 5 fps video of
160×120 pixels) so that the test suite executes it in seconds; `CPGJAX_NOTEBOOK_FULL=1` runs
a 9 s run, 37 levels and a 12.5 fps video of 320×240."""),
    ("code", SETUP),
    ("code", """import numpy as np
import matplotlib.pyplot as plt
import jax
from IPython.display import Video, display

from cpgjax import drive, gaits, network, robots, sim

FULL = os.environ.get("CPGJAX_NOTEBOOK_FULL") == "1"
robot = robots.get_robot("hexapod3")
config = gaits.hexapod_gait("drive")
P, maps, names = config.params, config.params.drive, config.joints
I = {n: i for i, n in enumerate(names)}
print(f"oscillators {names}, hidden {robot.hidden(config)}, default drive {config.default_drive:g}")
for n, i in I.items():
    print(f"{n:6s} omega {P.omega[i]:5.2f} -> {maps.omega_hi[i]:5.2f} rad/s, R {np.degrees(P.R[i]):5.1f} -> "
          f"{np.degrees(maps.R_hi[i]):5.1f} deg as d goes {maps.d_lo[i]:g} -> {maps.d_hi[i]:.2f}")
print("couplings into right: from middle", round(float(P.w[I['right'], I['middle']]), 2), "from q", round(float(P.w[I['right'], I['q']]), 2))"""),
    ("md", """## 1. The drive maps
Each oscillator's $\\omega$ and $R$ are linear in $d$ between its thresholds `d_lo` and `d_hi`
and held outside. The robot's three slow from 11.98 to 10.28 rad/s between $d = 1$ and 2;
their amplitudes do not change. `q` starts and ends at the same frequencies but gets there
by $d = 1.2$ already, where its amplitude, 1 rad at $d = 1$, has fallen to 0.

In the phase model oscillator $j$ pulls on $i$ with strength $w_{ij} r_j$, the sender's
amplitude times the coupling. The right oscillator has two senders with opposite aims: the
middle pulls it towards the forward pattern (a quarter cycle ahead of the middle), `q`
towards the clockwise pattern (a quarter cycle behind). The right panel shows both pulls at
the settled amplitudes $r = R(d)$: `q`'s wins at low drive and is gone above 1.2."""),
    ("code", """grid = np.linspace(0.0, 4.0, 401)
omega, R, _ = (np.asarray(a) for a in jax.jit(jax.vmap(lambda d: drive.evaluate(P, d)))(grid))  # X: 0 at every drive
pull_m = P.w[I["right"], I["middle"]] * R[:, I["middle"]]
pull_q = P.w[I["right"], I["q"]] * R[:, I["q"]]
fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
for n, i in I.items():
    style = dict(ls="--" if n == "q" else "-", color=f"C{i}", label=n + (" (hidden)" if n == "q" else ""))
    axes[0].plot(grid, omega[:, i], **style)
    axes[1].plot(grid, np.degrees(R[:, i]), **style)
axes[0].set_ylabel("ω (rad/s)"); axes[1].set_ylabel("R (deg)")
axes[2].plot(grid, pull_m, color=f"C{I['middle']}", label="middle → right: w·R_middle (forward)")
axes[2].plot(grid, pull_q, color=f"C{I['q']}", ls="--", label="q → right: w·R_q (clockwise)")
axes[2].set_ylabel("pull on the right (1/s)")
for ax in axes:
    ax.set_xlabel("drive d"); ax.grid(alpha=0.3); ax.legend(fontsize=7)
axes[1].set_title("amplitude: only the hidden q changes (left = right)")
axes[0].set_title("frequency (the robot's three coincide)"); axes[2].set_title("the right's two pulls")
fig.tight_layout()
cross = grid[np.argmax(pull_q < pull_m)]
print(f"q's pull drops below the middle's at d = {cross:.3f}")
at3 = np.searchsorted(grid, 3.0)
assert np.allclose(omega[at3, :3], maps.omega_hi[:3], rtol=1e-5) and R[at3, I["q"]] == 0.0 and 1.0 < cross < 1.2"""),
    ("md", """## 2. The CPG alone: locked phases against the drive
At each drive level the four oscillators run 10 s from the gait's initial state at that
constant drive (no physics: one compiled program, vmapped over the levels). Plotted: each
oscillator's phase relative to the middle at the end, filled where it is locked (its
relative phase moved less than 0.05 rad over the last 2 s), hollow where it still drifts,
and its amplitude $r$. `benchmarks/drive_sweep.py` draws the same swept up and then down, each
level starting from the last one's state (`docs/img/drive-sweep.png`: the two sweeps agree
for the robot's three, no hysteresis)."""),
    ("code", """levels = np.unique(np.round(np.r_[np.linspace(0.5, 3.5, 31 if FULL else 13), np.linspace(1.0, 1.2, 9 if FULL else 5)], 6))  # denser where q fades
n_settle, n_last = round(10.0 / config.T), round(2.0 / config.T)


@jax.jit
@jax.vmap
def settle(d):
    traj = network.rollout(drive.at(P, d), config.init, config.T, n_settle)
    return traj.state.phi[-n_last:], traj.state.r[-1]


phi, r = (np.asarray(a, float) for a in settle(levels))
rel = np.unwrap(phi - phi[..., :1], axis=1)  # (levels, last steps, oscillators), rad
spread = rel.max(axis=1) - rel.min(axis=1)
locked = spread < 0.05
final = np.degrees(np.angle(np.exp(1j * rel[:, -1])))
fig, (ax, ax_r) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, height_ratios=[2, 1])
for n in ("left", "right", "q"):
    i = I[n]
    ax.plot(levels, final[:, i], "-", color=f"C{i}", lw=0.6, alpha=0.5)
    ax.plot(levels[locked[:, i]], final[locked[:, i], i], "o", color=f"C{i}", label=f"{n} − middle, locked")
    ax.plot(levels[~locked[:, i]], final[~locked[:, i], i], "o", mfc="none", color=f"C{i}", label=f"{n} − middle, drifting")
for ax_ in (ax, ax_r):
    ax_.axvspan(levels[0], 1.0, color="C3", alpha=0.07); ax_.axvspan(1.2, levels[-1], color="C2", alpha=0.07)
    ax_.grid(alpha=0.3)
ax.set_yticks(range(-180, 181, 90)); ax.set_ylabel("phase − middle's (deg)"); ax.legend(fontsize=7, ncol=3)
ax.set_title("red: q strong, clockwise pattern; green: q off, forward pattern")
for n, i in I.items():
    ax_r.plot(levels, np.degrees(r[:, i]), ls="--" if n == "q" else "-", color=f"C{i}", label=n)
ax_r.set_ylabel("amplitude r (deg)"); ax_r.set_xlabel("drive d"); ax_r.legend(fontsize=7, ncol=4)
fig.tight_layout()
print("    d   left  right      q (deg from middle)   r_q (deg)   drifting")
for d, f, rr, lk in zip(levels, final, r, locked):
    print(f"{d:5.3f} {f[1]:6.0f} {f[2]:6.0f} {f[3]:6.0f} {np.degrees(rr[3]):20.1f}   {[n for n, k in zip(names, lk) if not k]}")
low, high = levels <= 1.0, levels >= 1.25
assert locked[low | high, :3].all()  # the robot's three lock, except where q's and the middle's pulls balance
assert np.all(np.abs(final[:, 1] + 90) < 5)  # the left: a quarter cycle behind, always
assert np.all((final[low, 2] > -125) & (final[low, 2] < -75))  # right behind the middle: the cw turn
assert np.all(np.abs(final[high, 2] - 90) < 10)  # right ahead of the middle: the forward walk
assert np.all(r[high, 3] < 1e-3)  # q has faded"""),
    ("md", """What the sweep says:

- **$d \\le 1$**: `q` at full amplitude outpulls the middle on the right, which locks about a
  quarter cycle *behind* the middle (−102°; the seed's cw gait has −90°): the clockwise turn.
- **$1 < d < 1.2$**: `q`'s amplitude falls, the two pulls balance at other phases and the
  right's lock swings round through ±180°; where they nearly cancel (d = 1.175, in the full
  sweep) the right has not settled after 10 s.
- **$d \\ge 1.2$**: `q` has faded to 0 and pulls no more; the middle alone locks the right a
  quarter cycle *ahead* (+90°): the forward walk. `q`'s own phase still follows the middle,
  but between 1.2 and about 1.4 the robot's frequency (still above `q`'s, which reached
  `omega_hi` at 1.2) is too far from `q`'s for its weak coupling from the middle
  ($|\\Delta\\omega| > w r_\\mathrm{middle} \\approx 1$ rad/s): `q` slips, harmlessly, since it has no
  amplitude to pull with.
- The left (a quarter cycle behind the middle) and every servo amplitude are the same at
  every drive."""),
    ("md", """## 3. The hexapod in MJX under a drive ramp
`sim.evaluate` is the protocol of `cpgjax evaluate` (10 s of CPG alone at the drive of
$t = 0$, then CPG and physics together), here with one start and the drive held at 1, ramped
to 3 and held there. As a command:
`cpgjax evaluate --gait drive --seconds 4.5 --drive 0=1,1.5=1,2.5=3 --starts 1 --json`
(the full version: `--seconds 9 --drive 0=1,3=1,5=3`). The metrics come per drive segment."""),
    ("code", """SECONDS, RAMP = (9.0, "0=1,3=1,5=3") if FULL else (4.5, "0=1,1.5=1,2.5=3")
command = drive.parse(RAMP)
res = sim.evaluate(robot, config, SECONDS, n_starts=1, drive=command, return_outputs=True)
out = res.pop("outputs")
print(f"{'t (s)':>10s} {'d':>9s} {'forward (cm)':>13s} {'yaw (deg)':>10s} {'(cm/s)':>7s} {'(deg/s)':>8s}  fell")
for s in res["segments"]:
    dt = s["t1"] - s["t0"]
    print(f"{s['t0']:4.1f}-{s['t1']:4.1f} {s['d0']:4.1f}-{s['d1']:3.1f} {100 * s['forward_m']:13.1f} {np.degrees(s['yaw_rad']):10.1f} "
          f"{100 * s['forward_m'] / dt:7.1f} {np.degrees(s['yaw_rad']) / dt:8.1f}  {s['fell']}")
turn, walk = res["segments"][0], res["segments"][-1]
rate = {k: {m: seg[m] / (seg["t1"] - seg["t0"]) for m in ("forward_m", "yaw_rad")} for k, seg in (("turn", turn), ("walk", walk))}
assert rate["turn"]["yaw_rad"] < -0.4 and abs(turn["forward_m"]) < 0.03  # turns clockwise in place (seed's cw: -0.64 rad/s)
assert rate["walk"]["forward_m"] > 0.02 and abs(rate["walk"]["yaw_rad"]) < 0.15  # then walks, nearly straight
assert not res["fell"] and not res["diverged"]"""),
    ("code", """plant = sim.load_plant(robot)
t = np.arange(out.heading.shape[1]) * plant.T  # pose samples, 0 = the end of the warm-up
yaw = np.unwrap(out.heading[0]) - out.heading[0, 0]
xy = out.pos[0, :, :2] - out.pos[0, 0, :2]
# distance walked along the torso's own heading at each step (its initial heading is meaningless after the turn)
h = out.heading[0, :-1]
forward = np.r_[0.0, np.cumsum(np.sum(np.diff(xy, axis=0) * np.stack([np.cos(h), np.sin(h)], axis=1), axis=1))]
phase = np.degrees(np.angle(np.exp(1j * (out.phase[0] - out.phase[0, :, :1]))))  # CPG phases in the run, steps 1..n
fig, axes = plt.subplot_mosaic([["d", "xy"], ["yaw", "xy"], ["fwd", "xy"], ["phase", "xy"]], figsize=(12, 7.5),
                               width_ratios=[2, 1], sharex=False)
axes["d"].plot(t, command.at(t), color="k"); axes["d"].set_ylabel("drive d")
axes["yaw"].plot(t, np.degrees(yaw), color="C3"); axes["yaw"].set_ylabel("yaw (deg, ccw +)")
axes["fwd"].plot(t, 100 * forward, color="C2"); axes["fwd"].set_ylabel("walked forward (cm)")
for n in ("left", "right"):
    axes["phase"].plot(t[1:], phase[:, I[n]], ".", ms=1.5, color=f"C{I[n]}", label=f"{n} − middle")
axes["phase"].set_yticks(range(-180, 181, 90)); axes["phase"].set_ylabel("CPG phase (deg)")
axes["phase"].legend(fontsize=7, markerscale=6); axes["phase"].set_xlabel("time after the warm-up (s)")
for k in ("d", "yaw", "fwd", "phase"):
    axes[k].grid(alpha=0.3)
    if k != "d":
        axes[k].sharex(axes["d"])
    for tb in command.times[1:]:
        axes[k].axvline(tb, color="k", ls=":", lw=0.8)
sc = axes["xy"].scatter(100 * xy[:, 0], 100 * xy[:, 1], c=command.at(t), s=3, cmap="viridis")
axes["xy"].set_aspect("equal", adjustable="datalim"); axes["xy"].set_xlabel("x (cm)"); axes["xy"].set_ylabel("y (cm)")
axes["xy"].set_title("torso from above"); fig.colorbar(sc, ax=axes["xy"], label="drive d", shrink=0.6)
fig.tight_layout()"""),
    ("md", """## 4. The transition as a video
MuJoCo's offscreen renderer (OSMesa here) draws the run, the camera following the torso,
with the time and drive written on each frame; `cpgjax render --gait drive --drive 0=1,1.5=1,2.5=3
--seconds 4.5 --fps 5 --size 160x120 --out drive.mp4` renders the small version's run without
the labels."""),
    ("code", """from PIL import Image as PILImage, ImageDraw

FPS, SIZE = (12.5, (320, 240)) if FULL else (5.0, (160, 120))
every = round(1 / (FPS * plant.T))  # CPG steps per frame: the video plays in real time
rows = np.arange(every - 1, out.qpos.shape[1], every)  # qpos row k is the pose after step k + 1
frames = render.render_frames(plant.mj_model, out.qpos[0, rows], *SIZE, distance=0.3, track_body=plant.torso)
for f, k in zip(frames, rows):
    tk = (k + 1) * plant.T
    img = PILImage.fromarray(f)
    draw = ImageDraw.Draw(img)
    draw.rectangle((0, 0, SIZE[0], 13), fill=(0, 0, 0))
    draw.text((3, 1), f"t {tk:4.1f} s  drive {float(command.at(tk)):.2f}", fill=(255, 255, 255))
    f[:] = np.asarray(img)
video = OUT / "drive_transition.mp4"
render.write_video(frames, video, 1 / (every * plant.T))
print(f"{video.name}: {len(frames)} frames, {video.stat().st_size / 1e3:.0f} kB")
assert video.read_bytes()[4:8] == b"ftyp"  # an MP4 container
display(Video(str(video), embed=True, width=2 * SIZE[0], html_attributes="controls autoplay loop muted"))
pick = np.linspace(0, len(frames) - 1, 5).round().astype(int)
fig, axes = plt.subplots(1, len(pick), figsize=(2.6 * len(pick), 2.3))
for ax, j in zip(axes, pick):
    ax.imshow(frames[j]); ax.set_axis_off()
fig.suptitle("frames of the video, turning (d = 1) to walking (d = 3)", fontsize=10)
fig.tight_layout()"""),
]


NOTEBOOKS = {
    "01_cpg_basics.ipynb": CPG_BASICS,
    "02_hexapod_mjx.ipynb": HEXAPOD_MJX,
    "03_optimisation.ipynb": OPTIMISATION,
    "04_export.ipynb": EXPORT,
    "05_drive.ipynb": DRIVE,
}


def main() -> int:
    for name, cells in NOTEBOOKS.items():
        write(name, cells)
    return 0


if __name__ == "__main__":
    sys.exit(main())
