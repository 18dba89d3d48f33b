"""Batched MJX rollouts and gradients at scale, side by side with MuJoCo C (issue 7).

In one run on one machine, for each batch size:
  (a) forward physics steps per second of the batched hexapod objective,
  (b) gradient (forward plus backward) physics steps per second,
  (c) peak device memory,
and once: (d) MuJoCo C's multithreaded ``mujoco.rollout`` on all CPU cores with the same
model and the same open-loop controls (the CPG has no feedback, so its set-points can be
computed first), its forward steps per second, and what one central finite-difference
gradient of the same objective costs with it.

    python benchmarks/gpu_scale.py --batch 1024 4096 8192 16384 32768     # on the GPU
    python benchmarks/gpu_scale.py --batch 16 64 --seconds 0.5            # CPU smoke run

Records ``{name, kind, device, batch, steps_per_s, peak_mem_bytes, speedup_vs_mujoco_fd,
date}`` (plus context) go to benchmarks/results.json; ``--table`` rewrites the table in
benchmarks/README.md from all gpu_scale records.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from _results import RESULTS, record  # noqa: E402
from sim_speed import _timed as _best_time  # noqa: E402  (compile call, then best of repeats)

# omega (3) + w (9) + phi (9): what `cpgjax grad` differentiates that a search moves most.
FD_PARAMS = 21


def _device_name() -> str:
    import jax

    d = jax.devices()[0]
    return f"{jax.default_backend()}:{getattr(d, 'device_kind', str(d))}"


def _peak_bytes() -> int | None:
    import jax

    stats = jax.devices()[0].memory_stats() or {}
    return int(stats["peak_bytes_in_use"]) if "peak_bytes_in_use" in stats else None


def _in_subspace(f, params, tangents: int | None):
    """``(g, x0)``: the objective as a function of ``tangents`` variables moving the params
    along fixed random directions (a search's free variables), at ``x0``; with ``None``,
    ``f`` itself over every params leaf."""
    import jax
    import jax.numpy as jnp
    from jax.flatten_util import ravel_pytree

    if tangents is None:
        return f, params
    flat, unravel = ravel_pytree(params)
    basis = jax.random.normal(jax.random.PRNGKey(0), (flat.size, tangents), flat.dtype) * 0.01
    return (lambda z: f(unravel(flat + basis @ z))), jnp.zeros(tangents, flat.dtype)


def mjx_figures(batches, seconds, repeats, remat, chunk, unroll=1, mode="reverse", tangents=None,
                kinds=("forward", "gradient")):
    """Forward and gradient throughput of the objective for each batch (ascending, so the
    process-wide peak memory after each is that batch's). Yields each figure when measured.

    ``mode``: the gradient by reverse or forward mode (:mod:`cpgjax.autodiff`);
    ``tangents``: differentiate with respect to that many variables instead of every
    params leaf (forward mode's cost grows with it, reverse mode's hardly)."""
    import jax
    import jax.numpy as jnp

    from cpgjax import autodiff, robots, sim

    robot = robots.get_robot("hexapod3")
    params = sim._as_params(robot.gait("forward").params, jnp.float32)
    for batch in sorted(batches):
        f = sim.make_objective(robot, seconds, "forward", n_starts=batch, remat=remat, chunk=chunk, unroll=unroll)
        g, x0 = _in_subspace(f, params, tangents)
        fns = {"forward": jax.jit(f), "gradient": jax.jit(autodiff.value_and_grad(g, mode))}
        for kind in kinds:
            fn, arg = fns[kind], (params if kind == "forward" else x0)
            try:
                compile_s, best = _best_time(fn, arg, repeats)
            except Exception as err:  # out of memory at the largest batches: say so and go on
                fig = {"kind": kind, "batch": batch, "error": " ".join(str(err).split())[:240]}
                print(f"{kind:8s} batch {batch:6d}: failed ({fig['error'][:80]})", flush=True)
                yield fig
                continue
            rate = f.physics_steps / best
            fig = {"kind": kind, "batch": batch, "steps_per_s": rate, "seconds_per_call": best,
                   "compile_s": round(compile_s, 1), "peak_mem_bytes": _peak_bytes()}
            print(f"{kind:8s} batch {batch:6d}: {rate / 1e6:7.3f} M steps/s  ({best * 1e3:8.1f} ms/call, "
                  f"compile {compile_s:5.1f} s, peak {fig['peak_mem_bytes']})", flush=True)
            yield fig


def mujoco_c_figures(plant, seconds, batch, threads):
    """MuJoCo C on ``threads`` CPU threads, same model, the CPG's set-points as open-loop
    controls held over each CPG step's physics substeps."""
    import jax
    import jax.numpy as jnp
    import mujoco
    from mujoco import rollout

    from cpgjax import network, sim

    robot = plant.robot
    gait = robot.gait("forward")
    n_cpg = plant.steps(seconds)
    shifts = np.asarray(sim.phase_shifts(0, batch))

    def theta_of(shift):
        init = gait.init._replace(phi=jnp.asarray(gait.init.phi) + shift)
        return network.rollout(gait.params, init, plant.T, n_cpg).theta[1:]

    theta = np.asarray(jax.jit(jax.vmap(theta_of))(jnp.asarray(shifts)))  # (batch, n_cpg, N)
    ctrl_osc = np.asarray(sim.controls(plant, jnp.asarray(theta)))
    m = plant.mj_model
    ctrl = np.zeros((batch, n_cpg, m.nu))
    ctrl[..., plant.actuators] = ctrl_osc
    ctrl = np.repeat(ctrl, plant.substeps, axis=1)
    d0 = sim.initial_data(plant, jnp.asarray(theta[0, 0]))
    data = mujoco.MjData(m)
    data.qpos[:] = np.asarray(d0.qpos)
    mujoco.mj_forward(m, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, data, state, spec)
    datas = [mujoco.MjData(m) for _ in range(threads)]
    nstep = ctrl.shape[1]
    rollout.rollout(m, datas, state[None], ctrl[:1, :10])  # warm the pool
    best = float("inf")
    for _ in range(2):
        t0 = time.perf_counter()
        rollout.rollout(m, datas, np.tile(state, (batch, 1)), ctrl)
        best = min(best, time.perf_counter() - t0)
    rate = batch * nstep / best
    fd_seconds = 2 * FD_PARAMS * best  # central differences: two batched rollouts per parameter
    print(f"MuJoCo C  batch {batch:6d}: {rate / 1e6:7.3f} M steps/s on {threads} threads; "
          f"one central-FD gradient ({FD_PARAMS} params) {fd_seconds:.2f} s", flush=True)
    return {"batch": batch, "steps_per_s": rate, "threads": threads, "seconds_per_rollout": best, "fd_gradient_s": fd_seconds}


def _variant(r: dict) -> str:
    """How a record's program differed from the default (remat on, no chunk, unroll 1)."""
    if r["device"].startswith("cpu:mujoco-c"):
        return "MuJoCo C"
    parts = [] if r.get("remat", True) else ["no remat"]
    parts += [f"chunk {r['chunk']}"] if r.get("chunk") else []
    parts += [f"unroll {r['unroll']}"] if r.get("unroll", 1) > 1 else []
    if r["kind"] == "gradient" and r.get("grad_mode", "reverse") != "reverse":
        parts += [f"{r['grad_mode']} mode"]
    if r["kind"] == "gradient" and r.get("tangents"):
        parts += [f"{r['tangents']} variables"]
    parts += [r["label"]] if r.get("label") else []
    return ", ".join(parts) or "default"


def write_table(path: Path = Path(__file__).with_name("README.md")) -> None:
    """The gpu_scale records as a markdown table between markers in benchmarks/README.md."""
    import json

    recs = [r for r in json.loads(RESULTS.read_text()) if r.get("benchmark") == "gpu_scale" and "steps_per_s" in r]
    lines = ["| date | device | kind | batch | variant | steps/s | peak memory | x over MuJoCo C FD |",
             "|---|---|---|---|---|---|---|---|"]
    for r in recs:
        mem = f"{r['peak_mem_bytes'] / 2**30:.2f} GiB" if r.get("peak_mem_bytes") else "-"
        sp = f"{r['speedup_vs_mujoco_fd']:.0f}" if r.get("speedup_vs_mujoco_fd") else "-"
        lines.append(f"| {r['date'][:10]} | {r['device']} | {r['kind']} | {r['batch']} | {_variant(r)} | "
                     f"{r['steps_per_s'] / 1e6:.2f} M | {mem} | {sp} |")
    begin, end = "<!-- gpu_scale:begin -->", "<!-- gpu_scale:end -->"
    text = path.read_text() if path.exists() else ""
    block = "\n".join([begin, *lines, end])
    if begin in text:
        text = text[: text.index(begin)] + block + text[text.index(end) + len(end):]
    else:
        text = text + ("\n" if text else "") + "## MJX at scale (benchmarks/gpu_scale.py)\n\n" + block + "\n"
    from cpgjax._io import atomic_write_text

    atomic_write_text(path, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batch", type=int, nargs="+", default=[1024, 4096, 8192])
    ap.add_argument("--seconds", type=float, default=1.0, help="physics horizon per rollout, s")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-remat", action="store_true")
    ap.add_argument("--chunk", type=int, default=None)
    ap.add_argument("--unroll", type=int, default=1, help="CPG steps per scan iteration")
    ap.add_argument("--mode", choices=("reverse", "forward"), default="reverse", help="gradient by reverse or forward mode")
    ap.add_argument("--tangents", type=int, default=None, help="differentiate w.r.t. this many variables (default: every params leaf)")
    ap.add_argument("--kinds", nargs="+", choices=("forward", "gradient"), default=["forward", "gradient"])
    ap.add_argument("--label", default="", help="names a variant in the records (e.g. an XLA flag tried)")
    ap.add_argument("--c-batch", type=int, default=1024, help="batch for MuJoCo C (0 skips it)")
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--name", default="hexapod3-forward")
    ap.add_argument("--no-record", action="store_true")
    ap.add_argument("--table", action="store_true", help="only rewrite benchmarks/README.md's table")
    a = ap.parse_args(argv)
    if a.table:
        write_table()
        return 0
    from cpgjax import robots, sim

    device = _device_name()
    plant = sim.load_plant(robots.get_robot("hexapod3"))
    context = {"benchmark": "gpu_scale", "name": a.name, "horizon_s": a.seconds, "remat": not a.no_remat,
               "chunk": a.chunk, "unroll": a.unroll, "substeps": plant.substeps, "timestep_s": plant.timestep,
               "xla_flags": os.environ.get("XLA_FLAGS", ""), "label": a.label,
               "grad_mode": a.mode, "tangents": a.tangents}
    # MuJoCo C first (seconds on the CPU), then each MJX figure is recorded as it comes,
    # so a run cut short by a time limit keeps what it measured.
    c = mujoco_c_figures(plant, a.seconds, a.c_batch, a.threads) if a.c_batch else None
    keep = (lambda recs: None) if a.no_record else record
    if c:
        keep([{**context, "kind": "forward", "device": f"cpu:mujoco-c-{c['threads']}-threads", "batch": c["batch"],
               "steps_per_s": c["steps_per_s"], "peak_mem_bytes": None, "fd_gradient_s": c["fd_gradient_s"],
               "fd_params": FD_PARAMS}])
    for fig in mjx_figures(a.batch, a.seconds, a.repeats, not a.no_remat, a.chunk, a.unroll, a.mode, a.tangents, a.kinds):
        rec = {**context, "device": device, **fig}
        if c and fig["kind"] == "gradient" and "seconds_per_call" in fig:
            # Gradients per second of the same batched objective: autodiff vs MuJoCo C central FD
            # (FD's cost scales with the batch: 2 x params rollouts of `batch` starts).
            fd_s = c["fd_gradient_s"] * fig["batch"] / c["batch"]
            rec["speedup_vs_mujoco_fd"] = fd_s / fig["seconds_per_call"]
            print(f"gradient batch {fig['batch']}: {rec['speedup_vs_mujoco_fd']:.0f}x faster than MuJoCo C central FD", flush=True)
        keep([rec])
    if not a.no_record:
        write_table()
    return 0


if __name__ == "__main__":
    sys.exit(main())
