"""Water for MJX: MuJoCo's inertia-box fluid model against cpgjax's own per-link drag
(cpgjax/media.py). What each does to a box, and what each costs on the salamander.

    python benchmarks/water.py [--batch 32] [--seconds 1.0] [--no-record]

Part 1, a 10 cm cube of half water's density released 0.5 m under water, 2 s (MJX,
float32; MuJoCo C for the inertia model's parity): where it ends up and how fast it
goes. Part 2, the salamander's MJX rollout (CPG + physics, vmapped over a batch of
amplitudes), dry / cpgjax's pool / the inertia model: compile seconds and physics steps
per second. Appends one record to benchmarks/results.json. Runs on CPU or GPU.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from cpgjax import cache, media, network, robots, sim
from cpgjax.params import CPGParams, CPGState

BOX = """
<mujoco>
  <option timestep="0.005" iterations="1" integrator="Euler" density="{density}" viscosity="{viscosity}">
    <flag eulerdamp="disable" contact="disable"/>
  </option>
  <worldbody><body pos="0 0 -0.5"><freejoint/><geom type="box" size="0.05 0.05 0.05" mass="0.5"/></body></worldbody>
</mujoco>
"""
ACTUATORS = tuple(f"joint_{i}" for i in range(1, 7)) + ("limb_lf", "limb_rf", "limb_lh", "limb_rh")


def box_runs(seconds=2.0):
    n = round(seconds / 0.005)
    out = {}
    # cpgjax's water: surface at z = 0, the box starts below it
    m = mujoco.MjModel.from_xml_string(BOX.format(density=0, viscosity=0))
    mx = mjx.put_model(m)
    medium = media.Medium(media.Water(surface_z=0.0), media.links_from_model(m))

    @jax.jit
    def own(medium):
        def step(d, _):
            d = mjx.step(mx, d.replace(xfrc_applied=media.xfrc(medium, mx, d)))
            return d, d.qpos[2]

        return jax.lax.scan(step, mjx.forward(mx, mjx.make_data(mx)), None, length=n)[1]

    z = np.asarray(own(medium))
    out["media_box_z_end_m"] = float(z[-1])
    out["media_box_floats"] = bool(z[-1] > -0.05)
    # MuJoCo's inertia model: water everywhere, no surface, no buoyancy
    m = mujoco.MjModel.from_xml_string(BOX.format(density=1000, viscosity=0.0009))
    mx = mjx.put_model(m)
    run = jax.jit(lambda d: jax.lax.scan(lambda d, _: (mjx.step(mx, d), (d.qpos[2], d.qvel[2])), d, None, length=n)[1])
    zx, vx = (np.asarray(a) for a in run(mjx.forward(mx, mjx.make_data(mx))))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    zc = []
    for _ in range(n):
        zc.append(d.qpos[2])
        mujoco.mj_step(m, d)
    out["inertia_box_z_end_m"] = float(zx[-1])
    out["inertia_box_v_end_mps"] = float(vx[-1])
    out["inertia_box_mjx_vs_c_max_dz_m"] = float(np.abs(zx - np.array(zc)).max())
    return out


def salamander_speed(batch, seconds):
    robot = robots.Robot(name="salamander", mjcf="salamander.xml", joints=tuple(robots.JointMap(a, a) for a in ACTUATORS),
                         torso="head", gaits=(), gait_fn=lambda name: None)
    n_osc = len(ACTUATORS)
    base = robots.load_model(robot.mjcf_path)
    amp = jnp.asarray(np.random.default_rng(0).uniform(0.1, 0.5, (batch, n_osc)), jnp.float32)
    phase = jnp.asarray(np.r_[-np.arange(6) * np.pi / 4, [0.0, np.pi, np.pi, 0.0]], jnp.float32)
    results = {}
    for variant in ("dry", "media_pool", "inertia_model"):
        m = robots.load_model(robot.mjcf_path)
        if variant == "inertia_model":
            m.opt.density, m.opt.viscosity = 1000.0, 0.0009
        plant = sim.plant_from_model(robot, m)
        n = plant.steps(seconds)
        medium = media.pool(media.links_from_model(base)) if variant == "media_pool" else None

        @jax.jit
        def run(amp, plant=plant, n=n, medium=medium):
            def one(R):
                p = CPGParams(jnp.full(n_osc, 2 * jnp.pi), jnp.zeros((n_osc, n_osc)), jnp.zeros((n_osc, n_osc)), R,
                              jnp.zeros(n_osc), jnp.float32(20), jnp.float32(20))
                s = CPGState(phase, R, jnp.zeros(n_osc), jnp.zeros(n_osc), jnp.zeros(n_osc))
                d0 = sim.initial_data(plant, network.output(s))
                return sim.rollout(plant, p, s, d0, n, remat=False, medium=medium)[2].pos[-1]

            return jax.vmap(one)(amp)

        t0 = time.perf_counter()
        compiled = run.lower(amp).compile()
        t_compile = time.perf_counter() - t0
        jax.block_until_ready(compiled(amp))
        t_run = math.inf
        for _ in range(5):  # best of 5: the machine may be shared
            t0 = time.perf_counter()
            jax.block_until_ready(compiled(amp))
            t_run = min(t_run, time.perf_counter() - t0)
        steps = batch * n * plant.substeps
        results[variant] = {"compile_s": round(t_compile, 1), "physics_steps_per_s": round(steps / t_run)}
        print(variant, results[variant], flush=True)
    return results


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--no-record", action="store_true")
    args = ap.parse_args(argv)
    cache.enable()
    box = box_runs()
    print(box, flush=True)
    speed = salamander_speed(args.batch, args.seconds)
    if not args.no_record:
        import _results

        _results.record([{"benchmark": "water", "box": box, "salamander": speed, "batch": args.batch,
                          "seconds": args.seconds}])


if __name__ == "__main__":
    main()
