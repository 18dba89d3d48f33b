"""Physics steps per second of the MJX rollout (forward) and of its gradient, against
batch size. Runs on any JAX backend; the lead runs it on the GPU too.

    python benchmarks/sim_speed.py --batch 8 32 64 --seconds 1          # CPU here
    python benchmarks/sim_speed.py --batch 256 1024 4096 8192 --seconds 1 # GPU

A batch is ``n_starts`` of the evaluation protocol (one params set, that many starts),
so a step count is batch x CPG steps x substeps. Each figure is the best of
``--repeats`` timed calls after one compile call. Memory: peak device bytes where the
backend reports them (GPU), else XLA's compiled temp size. Appends records to
benchmarks/results.json (machine and date stamped) unless --no-record.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from _results import record  # noqa: E402


def _timed(fn, arg, repeats):
    t0 = time.perf_counter()
    jax.block_until_ready(fn(arg))
    compile_s = time.perf_counter() - t0
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(arg))
        best = min(best, time.perf_counter() - t0)
    return compile_s, best


def _memory(fn, arg):
    dev = jax.devices()[0]
    stats = dev.memory_stats() if hasattr(dev, "memory_stats") else None
    if stats and "peak_bytes_in_use" in stats:
        return {"peak_bytes_in_use": int(stats["peak_bytes_in_use"])}
    try:
        ma = fn.lower(arg).compile().memory_analysis()
        return {"xla_temp_bytes": int(ma.temp_size_in_bytes), "xla_argument_bytes": int(ma.argument_size_in_bytes)}
    except Exception:  # not every backend reports it
        return {}


def _mujoco_c(robot, a, batch, physics_steps):
    import os

    import mujoco
    import numpy as np
    from mujoco import rollout

    from cpgjax import network, sim

    plant = sim.load_plant(robot)
    m = plant.mj_model
    threads = a.threads or os.cpu_count() or 1
    gait = robot.gait("forward")
    # Amplitudes already at R, as after the evaluation protocol's warm-up.
    traj = network.simulate(gait.replace(init=gait.init._replace(r=np.asarray(gait.params.R))), a.seconds)
    ctrl = np.clip(plant.sign * traj.theta[1:] + plant.offset, plant.lo, plant.hi)
    ctrl = np.repeat(ctrl, plant.substeps, axis=0)[None].repeat(batch, 0)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state0, spec)
    state0 = np.tile(state0, (batch, 1))
    datas = [mujoco.MjData(m) for _ in range(threads)]
    best = float("inf")
    for _ in range(a.repeats + 1):
        t0 = time.perf_counter()
        rollout.rollout(m, datas, state0, ctrl)
        best = min(best, time.perf_counter() - t0)
    return {"mode": "mujoco_c", "batch": batch, "seconds_s": best, "threads": threads,
            "physics_steps_per_s": round(physics_steps / best), "benchmark": "sim_speed", "robot": robot.name,
            "horizon_s": a.seconds, "physics_steps_per_call": physics_steps, "dtype": "float64", "backend": "mujoco_c"}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batch", type=int, nargs="+", default=[8, 32, 64])
    ap.add_argument("--seconds", type=float, default=1.0, help="physics horizon per rollout, s")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--modes", nargs="+", default=["forward", "gradient"], choices=["forward", "gradient", "mujoco_c"],
                    help="mujoco_c: the baseline a user would reach for, mujoco.rollout on --threads CPU threads "
                         "(same model and horizon, open-loop CPG controls; no gradient)")
    ap.add_argument("--threads", type=int, default=None, help="threads for mujoco_c (default: all CPUs)")
    ap.add_argument("--no-remat", action="store_true", help="gradient without jax.checkpoint per CPG step")
    ap.add_argument("--chunk", type=int, default=None, help="checkpoint chunks of this many CPG steps too")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args(argv)

    from cpgjax import robots, sim

    robot = robots.get_robot("hexapod3")
    params = sim._as_params(robot.gait("forward").params, jnp.float32)
    records = []
    for batch in a.batch:
        f = sim.make_objective(robot, a.seconds, "forward", n_starts=batch, remat=not a.no_remat, chunk=a.chunk)
        for mode in a.modes:
            if mode == "mujoco_c":
                records.append(_mujoco_c(robot, a, batch, f.physics_steps))
                print(records[-1], flush=True)
                continue
            fn = jax.jit(f) if mode == "forward" else jax.jit(jax.value_and_grad(f))
            try:
                compile_s, best = _timed(fn, params, a.repeats)
            except Exception as err:  # e.g. out of memory on a big batch: record it and go on
                rec = {"mode": mode, "batch": batch, "error": " ".join(str(err).split())[:300]}
            else:
                rec = {"mode": mode, "batch": batch, "seconds_s": best, "compile_s": round(compile_s, 1),
                       "physics_steps_per_s": round(f.physics_steps / best), **_memory(fn, params)}
            rec.update(benchmark="sim_speed", robot=robot.name, horizon_s=a.seconds,
                       physics_steps_per_call=f.physics_steps, remat=not a.no_remat, chunk=a.chunk,
                       dtype="float32", backend=jax.default_backend())
            print(rec, flush=True)
            records.append(rec)
    if not a.no_record:
        record(records)


if __name__ == "__main__":
    main()
