"""The boxfish robot (mjcf/fish3.xml, cpgjax/robots/fish3.py) in its water (cpgjax/media.py).

MuJoCo C: the model floats, upright, and swims with the water's forces applied by
hand, and replays an MJX run's controls to the same trajectory. MJX: one compiled program (module fixture) runs every case vmapped, 6 s each,
from the CPG's locked cycle: the three gaits (swims forward, turns left and right) and
phototaxis with the light sensors crossed and swapped (closed loop, the light 90
degrees to the left). Every case carries the same four light terms (zero gains for
the gaits: open loop, bit for bit), so one program runs them all."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from cpgjax import media, network, params, robots, sim
from cpgjax.robots import fish3
from cpgjax.errors import InputError

SECONDS = 6.0
CASES = fish3.GAITS  # forward, turn_left, turn_right, phototaxis, phototaxis_swapped


def _params(name):
    p = fish3.params(name)
    return p if p.feedback is not None else p._replace(feedback=fish3.light_feedback(0.0, 0.0))


@pytest.fixture(scope="module")
def plant():
    return sim.load_plant(fish3.FISH3)


@pytest.fixture(scope="module")
def runs(plant):
    medium = media.default_medium(plant)
    n = plant.steps(SECONDS)
    batch = jax.tree.map(lambda *a: jnp.stack([jnp.asarray(x, jnp.float32) for x in a]), *[_params(g) for g in CASES])

    @jax.jit
    def run(ps):
        def one(p):
            s = fish3.cycle_state(p, jnp.float32)
            d0 = sim.initial_data(plant, network.output(s))
            _, _, out = sim.rollout(plant, p, s, d0, n, remat=False, medium=medium)
            return out.pos, out.heading, out.up_z, out.ctrl, d0.qpos, out.qpos

        return jax.vmap(one)(ps)

    pos, heading, up, ctrl, qpos0, qpos = (np.asarray(a) for a in run(batch))
    return {k: (pos[i], np.unwrap(heading[i]), up[i], ctrl[i], qpos0[i], qpos[i]) for i, k in enumerate(CASES)}


def test_registry_and_water(plant):
    assert robots.get_robot("fish3") is fish3.FISH3
    assert fish3.FISH3.water == fish3.WATER
    medium = media.default_medium(plant)
    assert medium.water.surface_z == fish3.WATER.surface_z
    # every body but the world is a link the water sees
    assert list(medium.links.body) == list(range(1, plant.mj_model.nbody))
    assert getattr(robots.get_robot("hexapod3"), "water", None) is None  # walkers get no medium


def test_gaits_and_the_phototaxis_params_file(tmp_path):
    for g in fish3.GAITS:
        fish3.FISH3.check_config(fish3.FISH3.gait(g))
    config = fish3.FISH3.gait("phototaxis")
    params.save(config, tmp_path / "photo.json")
    back = params.load(tmp_path / "photo.json")
    assert back.params.feedback.specs == fish3.light_feedback().specs
    np.testing.assert_array_equal(back.params.feedback.gain, [-fish3.LIGHT_GAIN] * 2 + [0.0] * 2)
    swapped = fish3.params("phototaxis_swapped").feedback.gain
    np.testing.assert_array_equal(swapped, [0.0] * 2 + [-fish3.LIGHT_GAIN] * 2)
    with pytest.raises(InputError, match=r"robot 'fish3' has no gait 'walk'"):
        fish3.FISH3.gait("walk")


def test_about_neutrally_buoyant(plant):
    m = plant.mj_model
    displaced = media.WATER_DENSITY * float(np.sum(media.links_from_model(m).volume))
    mass = float(m.body_subtreemass[plant.torso])
    # 1 % lighter than the water it displaces (mjcf/fish3.xml says why)
    assert 0.985 < mass / displaced < 0.995


def _c_swim(m, ctrl_fn, seconds, qpos0=None):
    """MuJoCo C, the water's forces applied by hand each step (cpgjax.media's maths,
    from the kinematics the last step left, as the MJX rollout does)."""
    links = media.links_from_model(m)
    b = links.body

    @jax.jit
    def forces(xpos, xmat, xipos, cvel, com):
        ang, lin = media.point_velocity(cvel, xipos, com)
        return media.forces(fish3.WATER, links, xpos, xmat.reshape(-1, 3, 3), xipos, ang, lin)

    d = mujoco.MjData(m)
    if qpos0 is not None:
        d.qpos[:] = qpos0
    mujoco.mj_forward(m, d)
    rows = []
    for k in range(round(seconds / m.opt.timestep)):
        d.ctrl[:] = ctrl_fn(k * m.opt.timestep)
        d.xfrc_applied[b] = np.asarray(forces(d.xpos[b], d.xmat[b], d.xipos[b], d.cvel[b], d.subtree_com[m.body_rootid[b]]))
        mujoco.mj_step(m, d)
        rows.append(d.qpos[:7].copy())
    return np.array(rows)


def test_mujoco_c_floats_and_swims(plant):
    m = plant.mj_model
    still = _c_swim(m, lambda t: np.zeros(3), 3.0)
    assert np.all(np.isfinite(still))
    # floats up from its start (5 cm, keel at 0) to just under the surface and stays level
    assert 0.05 < still[-1, 2] < 0.06
    assert np.max(np.abs(still[:, :2])) < 1e-3
    p = fish3.params("forward")
    beat = _c_swim(m, lambda t: np.clip(plant.sign * (p.R * np.sin(p.omega * t)), plant.lo, plant.hi), 5.0)
    x, y = beat[:, 4], beat[:, 5]
    assert np.min(1 - 2 * (x * x + y * y)) > 0.98  # upright
    assert beat[-1, 0] > 0.15 and np.ptp(beat[:, 2]) < 0.02


def _mean_heading(heading, plant, cycles=1):
    """Mean yaw over the last ``cycles`` fin beats (the body yaws with each beat)."""
    k = round(cycles * 2 * np.pi / fish3.OMEGA / plant.T)
    return float(np.mean(heading[-k:]))


def test_stable_in_mjx(runs):
    for name, (pos, heading, up, *_) in runs.items():
        assert np.all(np.isfinite(pos)) and np.all(np.isfinite(heading)), name
        assert up.min() > 0.98, name
        assert 0.04 < pos[:, 2].min() and pos[:, 2].max() < 0.07, name  # just under the surface (0.1 m)


def test_forward_swims(runs, plant):
    pos, heading = runs["forward"][:2]
    last = round(2.0 / plant.T)
    speed = (pos[-1, 0] - pos[-1 - last, 0]) / 2.0
    assert speed > 0.06  # m/s over the last 2 s (about 0.1 there, 0.145 when steady)
    assert abs(pos[-1, 1]) < 0.03 and abs(_mean_heading(heading, plant)) < 0.1


def test_offsets_turn(runs, plant):
    straight = _mean_heading(runs["forward"][1], plant)
    left = _mean_heading(runs["turn_left"][1], plant) - straight
    right = _mean_heading(runs["turn_right"][1], plant) - straight
    assert left > 0.3 and right < -0.3  # rad after 6 s
    assert runs["turn_left"][0][-1, 1] > 0.02 and runs["turn_right"][0][-1, 1] < -0.02


def test_phototaxis_turns_towards_the_light(runs, plant):
    """The light lies 90 degrees to the left: with the sensors crossed the fish turns
    left, towards it, and is nearer after 6 s; swapped, it turns right, away."""
    straight = _mean_heading(runs["forward"][1], plant)
    towards = _mean_heading(runs["phototaxis"][1], plant) - straight
    away = _mean_heading(runs["phototaxis_swapped"][1], plant) - straight
    assert towards > 0.1 and away < -0.1, (towards, away)
    m = plant.mj_model
    light = m.site_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "light")]
    near, far = (np.linalg.norm(runs[k][0][-1] - light) for k in fish3.PHOTOTAXIS)
    assert near < far - 0.02


def test_mjx_matches_mujoco_c_in_water(runs, plant):
    """The turning run's controls replayed in MuJoCo C (float64), the water's forces
    applied by hand: the same swim (measured: 3e-7 m apart after 0.32 m and 0.6 rad)."""
    _, _, _, ctrl, qpos0, qpos = runs["turn_left"]
    c = _c_swim(plant.mj_model, lambda t: ctrl[int(t / plant.T + 1e-6)], SECONDS, qpos0)
    c = c[plant.substeps - 1 :: plant.substeps]  # one row per CPG step, as the rollout's
    assert np.abs(c[:, :3] - qpos[:, :3]).max() < 1e-4
    assert np.abs(c[:, 3:7] - qpos[:, 3:7]).max() < 1e-4
