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


NOTEBOOKS = {
    "01_cpg_basics.ipynb": CPG_BASICS,
    "02_hexapod_mjx.ipynb": HEXAPOD_MJX,
    "03_optimisation.ipynb": OPTIMISATION,
    "04_export.ipynb": EXPORT,
}


def main() -> int:
    for name, cells in NOTEBOOKS.items():
        write(name, cells)
    return 0


if __name__ == "__main__":
    sys.exit(main())
