"""Braitenberg phototaxis of the boxfish (cpgjax/robots/fish3.py, docs/fish.md): the light ten
body lengths to the fish's left (90 degrees off its heading), each light sensor
releasing the opposite pectoral fin's brake; and the same with the sensors swapped.

    python benchmarks/fish_phototaxis.py [--seconds 60] [--no-record] [--figure PATH]

One MJX program, the two wirings vmapped (closed loop inside the scan, in the fish's
water). Appends one record to benchmarks/results.json (distance to the light each
second, final and closest distance, when it first came within two body lengths, in
metres and body lengths) and draws docs/img/fish-phototaxis.png. Runs on CPU or GPU.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from cpgjax import cache, media, network, sim
from cpgjax.robots import fish3

FIGURE = Path(__file__).resolve().parents[1] / "docs" / "img" / "fish-phototaxis.png"
WIRINGS = fish3.PHOTOTAXIS  # normal, swapped


def light_position(plant) -> np.ndarray:
    m = plant.mj_model
    return np.array(m.site_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, fish3.FISH3.light)])


def run(seconds: float):
    plant = sim.load_plant(fish3.FISH3)
    medium = media.default_medium(plant)
    n = plant.steps(seconds)
    batch = jax.tree.map(lambda *a: jnp.stack([jnp.asarray(x, jnp.float32) for x in a]),
                         *[fish3.params(w) for w in WIRINGS])

    @jax.jit
    def go(ps):
        def one(p):
            s = fish3.cycle_state(p, jnp.float32)
            d0 = sim.initial_data(plant, network.output(s))
            return sim.rollout(plant, p, s, d0, n, remat=False, medium=medium)[2].pos

        return jax.vmap(one)(ps)

    t0 = time.perf_counter()
    compiled = go.lower(batch).compile()
    t1 = time.perf_counter()
    pos = np.asarray(jax.block_until_ready(compiled(batch)))
    t2 = time.perf_counter()
    return plant, pos, t1 - t0, t2 - t1


def summary(plant, pos, seconds: float) -> dict:
    light = light_position(plant)
    bl = fish3.BODY_LENGTH
    every = round(1.0 / plant.T)
    out = {"benchmark": "fish_phototaxis", "seconds": seconds, "body_length_m": bl,
           "light_m": light.tolist(), "start_distance_bl": float(np.linalg.norm(pos[0, 0] - light) / bl)}
    for w, p in zip(WIRINGS, pos):
        dist = np.linalg.norm(p - light, axis=-1)
        near = np.nonzero(dist < 2 * bl)[0]
        out[w] = {
            "distance_m_each_s": [round(float(v), 4) for v in dist[::every]],
            "final_distance_m": float(dist[-1]), "final_distance_bl": float(dist[-1] / bl),
            "closest_distance_bl": float(dist.min() / bl),
            "first_within_2bl_s": float(near[0] * plant.T) if len(near) else None,
        }
    return out


def figure(plant, pos, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    light, bl = light_position(plant), fish3.BODY_LENGTH
    t = np.arange(pos.shape[1]) * plant.T
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for w, p in zip(WIRINGS, pos):
        label = "sensors crossed (phototaxis)" if w == "phototaxis" else "sensors swapped"
        a.plot(t, np.linalg.norm(p - light, axis=-1) / bl, label=label)
        b.plot(p[:, 0] / bl, p[:, 1] / bl, label=label)
    a.axhline(2, color="grey", ls=":", label="2 body lengths")
    a.set(xlabel="time (s)", ylabel="distance to the light (body lengths)")
    a.legend()
    b.plot(light[0] / bl, light[1] / bl, "o", color="gold", ms=12, mec="k", label="light")
    b.plot(0, 0, "k>", label="start (heading +x)")
    b.set(xlabel="x (body lengths)", ylabel="y (body lengths)", aspect="equal")
    b.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--no-record", action="store_true")
    ap.add_argument("--figure", type=Path, default=FIGURE)
    args = ap.parse_args(argv)
    cache.enable()
    plant, pos, compile_s, run_s = run(args.seconds)
    rec = summary(plant, pos, args.seconds)
    rec.update(compile_s=round(compile_s, 1), run_s=round(run_s, 2))
    for w in WIRINGS:
        r = rec[w]
        print(f"{w}: final {r['final_distance_bl']:.2f} BL, closest {r['closest_distance_bl']:.2f} BL, "
              f"within 2 BL at {r['first_within_2bl_s']} s")
    print(f"start {rec['start_distance_bl']:.2f} BL; compile {compile_s:.1f} s, run {run_s:.2f} s")
    figure(plant, pos, args.figure)
    if not args.no_record:
        from _results import record

        record([rec])
    return 0


if __name__ == "__main__":
    sys.exit(main())
