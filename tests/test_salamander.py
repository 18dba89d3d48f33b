"""The salamander model (mjcf/salamander.xml) in MuJoCo C and MJX, on the ground and in
the pool (cpgjax/media.py through ``sim.rollout(medium=)``).

One compiled MJX program (module fixture): four cases vmapped over CPG amplitudes and
water, 2 s each: at rest on dry ground, moving on dry ground (replayed in MuJoCo C for
parity), at rest in water (floating), moving across the pool's edge."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from cpgjax import media, network, robots, sim
from cpgjax.params import CPGParams, CPGState

# The registry entry comes with the drive maps (issue 13 item 3); until then one
# oscillator per actuator, identity map, is enough to move every servo.
ACTUATORS = tuple(f"joint_{i}" for i in range(1, 7)) + ("limb_lf", "limb_rf", "limb_lh", "limb_rh")
ROBOT = robots.Robot(name="salamander", mjcf="salamander.xml", joints=tuple(robots.JointMap(a, a) for a in ACTUATORS),
                     torso="head", gaits=(), gait_fn=lambda name: None)
N = len(ACTUATORS)
SECONDS = 2.0
# A travelling body wave (1 Hz, 0.4 rad, 1/8 cycle per joint) and limbs swinging
# 0.6 rad in diagonal pairs: enough to move every joint and the robot.
R_MOVE = np.r_[np.full(6, 0.4), np.full(4, 0.6)]
PHASE = np.r_[-np.arange(6) * 2 * np.pi / 8, [0.0, np.pi, np.pi, 0.0]]
DRY = media.Water(density=0.0)
FLOAT = media.Water(surface_z=0.2)  # water over the whole floor, deeper than the robot floats
SHORE_X = 0.45
POOL = media.Water(surface_z=0.12, shore_x=SHORE_X)  # the head starts 5 cm from the edge
CASES = {"rest": (0.0, DRY), "moving": (1.0, DRY), "floating": (0.0, FLOAT), "wading": (1.0, POOL)}


def _params(R):
    return CPGParams(jnp.full(N, 2 * jnp.pi), jnp.zeros((N, N)), jnp.zeros((N, N)), R, jnp.zeros(N),
                     jnp.float32(20.0), jnp.float32(20.0))


@pytest.fixture(scope="module")
def plant():
    return sim.load_plant(ROBOT)


@pytest.fixture(scope="module")
def runs(plant):
    links = media.links_from_model(plant.mj_model)
    n = plant.steps(SECONDS)
    amp = jnp.asarray([s * R_MOVE for s, _ in CASES.values()], jnp.float32)
    water = jax.tree.map(lambda *a: jnp.stack([jnp.asarray(x, jnp.float32) for x in a]), *[w for _, w in CASES.values()])

    @jax.jit
    def run(amp, water):
        def one(R, w):
            s = CPGState(jnp.asarray(PHASE, jnp.float32), R, jnp.zeros(N), jnp.zeros(N), jnp.zeros(N))
            d0 = sim.initial_data(plant, network.output(s))
            _, d, out = sim.rollout(plant, _params(R), s, d0, n, remat=False, medium=media.Medium(w, links))
            return d0.qpos, out, d.qvel

        return jax.vmap(one)(amp, water)

    q0, out, qvel = jax.tree.map(np.asarray, run(amp, water))
    return {k: jax.tree.map(lambda a, i=i: a[i], (q0, out, qvel)) for i, k in enumerate(CASES)}


def _replay_c(m, qpos0, ctrl, substeps):
    d = mujoco.MjData(m)
    d.qpos[:] = qpos0
    mujoco.mj_forward(m, d)
    qpos = []
    for c in ctrl:
        d.ctrl[:] = c
        for _ in range(substeps):
            mujoco.mj_step(m, d)
        qpos.append(d.qpos.copy())
    return np.array(qpos), d


def _warnings(d):
    return {mujoco.mjtWarning(i).name: d.warning[i].number for i in range(len(d.warning)) if d.warning[i].number}


def test_model_layout(plant):
    m = plant.mj_model
    assert plant.foot_geoms.size == 4 and plant.substeps == 2 and m.opt.iterations == 1
    sim.check_differentiable(plant)
    body = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"joint_{i}") for i in range(1, 7)]
    assert all(j >= 0 and m.jnt_axis[j].tolist() == [0, 0, 1] for j in body)  # yaw joints
    tail = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "tail_joint")
    assert m.jnt_stiffness[tail] > 0 and not any(m.actuator_trnid[:, 0] == tail)  # passive
    # length from the head capsule's tip to the tail capsule's tip: 0.85 m published
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    head, tail = (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in ("head", "tail"))
    front = d.geom_xpos[head, 0] + m.geom_size[head, 1] + m.geom_size[head, 0]
    back = d.geom_xpos[tail, 0] - m.geom_size[tail, 1] - m.geom_size[tail, 0]
    assert abs(front - back - 0.85) < 1e-6, front - back
    assert 1.4 < plant.mass < 1.7
    np.testing.assert_allclose(m.actuator_forcerange[:6], [[-2.0, 2.0]] * 6)
    assert not m.actuator_ctrllimited[6:].any()  # limbs may rotate continuously


def test_at_rest_stays_put_in_mjx(runs):
    q0, out, qvel = runs["rest"]
    assert np.all(np.isfinite(out.qpos))
    drift = out.qpos - q0
    assert np.abs(drift[:, :2]).max() < 1e-3, np.abs(drift[:, :2]).max()  # no creeping over the floor
    assert np.abs(drift[:, 2]).max() < 5e-3, np.abs(drift[:, 2]).max()  # settles into the soft contact
    assert np.abs(drift[:, 7:]).max() < 0.01, np.abs(drift[:, 7:]).max()  # joints hold
    assert np.abs(qvel).max() < 0.01, np.abs(qvel).max()


def test_at_rest_stays_put_in_mujoco_c(plant, runs):
    q0, out, _ = runs["rest"]
    qpos, d = _replay_c(plant.mj_model, q0, out.ctrl, plant.substeps)
    assert _warnings(d) == {} and np.all(np.isfinite(qpos))
    assert np.abs(qpos - q0)[:, :2].max() < 1e-3 and np.abs(qpos - q0)[:, 2].max() < 5e-3
    assert np.abs(d.qvel).max() < 0.01


# Until the tail first touches the floor (0.26 s into this gait). With iterations="1"
# neither solver converges on the step a contact appears (one step from the same state:
# qvel 0.55 off the converged solution in C, 0.57 in MJX, 0.03 apart; with 50 iterations
# they agree to 1e-14), so from there on C and MJX part ways (docs/water.md).
PARITY_STEPS = 25
PARITY_TOL = 1e-4  # qpos (m and rad): float32 MJX vs float64 C


def test_mjx_agrees_with_mujoco_c(plant, runs):
    q0, out, _ = runs["moving"]
    qpos, d = _replay_c(plant.mj_model, q0, out.ctrl[:PARITY_STEPS], plant.substeps)
    err = np.abs(qpos - out.qpos[:PARITY_STEPS])
    assert _warnings(d) == {}
    assert err.max() < PARITY_TOL, (err.max(), err.max(0).argmax())
    moved = np.abs(qpos[-1] - q0).max()
    assert moved > 100 * err.max(), (moved, err.max())


def test_moving_on_ground_is_stable(runs):
    _, out, qvel = runs["moving"]
    assert np.all(np.isfinite(out.qpos)) and out.up_z.min() > 0.9
    assert np.abs(qvel).max() < 50.0
    assert out.pos[-1, 2] > 0.03  # still standing on its feet, not through the floor


def test_floats_at_the_surface(plant, runs):
    _, out, qvel = runs["floating"]
    assert np.all(np.isfinite(out.qpos)) and out.up_z.min() > 0.9
    z = out.pos[:, 2]  # the head's tip
    # mean density about 0.92 of water's: it rises off the floor (standing height
    # 0.07 m) to the surface and heaves about it (weakly damped: no wave radiation)
    assert z[100:].min() > 0.12 and z.max() < FLOAT.surface_z + 0.03, (z[100:].min(), z.max())
    assert np.abs(qvel).max() < 0.5


def test_walks_across_the_pools_edge(runs):
    _, out, _ = runs["wading"]
    assert np.all(np.isfinite(out.qpos)) and out.up_z.min() > 0.9
    head = out.pos[-1]
    assert head[0] > SHORE_X + 0.1, head  # in the pool
    # the water lifts it: over the last second the head rides 2 cm higher than on land
    _, dry, _ = runs["moving"]
    lift = out.pos[-100:, 2].mean() - dry.pos[-100:, 2].mean()
    assert lift > 0.02, lift


# One servo arm on a free block with one foot: enough to trace the rollout cheaply.
TINY_XML = """
<mujoco>
  <option timestep="0.005" iterations="1"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="torso" pos="0 0 0.05">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.02" mass="0.1"/>
      <body pos="0 0 -0.02">
        <joint name="arm" axis="0 1 0" range="-1 1"/>
        <geom name="foot" type="sphere" size="0.01" mass="0.01"/>
      </body>
    </body>
  </worldbody>
  <contact><pair geom1="floor" geom2="foot"/></contact>
  <actuator><position name="arm" joint="arm" kp="1"/></actuator>
</mujoco>
"""


def test_rollout_without_medium_is_unchanged():
    """medium=None traces the program without media: no sigmoid anywhere (the wet
    fraction's), and the same jaxpr as a call that does not name the argument."""
    robot = robots.Robot(name="tiny", mjcf="-", joints=(robots.JointMap("arm", "arm"),), torso="torso",
                         gaits=(), gait_fn=lambda name: None)
    m = mujoco.MjModel.from_xml_string(TINY_XML)
    plant = sim.plant_from_model(robot, m, source="tiny")
    s = CPGState(*(jnp.zeros(1) for _ in range(5)))
    params = CPGParams(jnp.ones(1), jnp.zeros((1, 1)), jnp.zeros((1, 1)), jnp.ones(1), jnp.zeros(1), 20.0, 20.0)
    from mujoco import mjx

    d0 = mjx.make_data(plant.mjx_model)  # (initial_data would run kinematics op by op: 20 s)
    links = media.links_from_model(m)

    def trace(**kw):
        return str(jax.make_jaxpr(lambda p: sim.rollout(plant, p, s, d0, 1, remat=False, **kw)[1].qpos)(params))

    plain, none, wet = trace(), trace(medium=None), trace(medium=media.Medium(POOL, links))
    assert plain == none
    assert "logistic" not in plain and "logistic" in wet
