"""The salamander model (mjcf/salamander.xml) in MuJoCo C and MJX, on the ground and in
the pool (cpgjax/media.py through ``sim.rollout(medium=)``).

The registry robot (cpgjax/robots/salamander.py) with Ijspeert's drive-map network. One
compiled MJX program (module fixture): five cases vmapped over the drive, the water and
the initial phases, 6 s each after a 3 s CPG warm-up: at rest on dry ground, walking on
dry ground (d = 2; replayed in MuJoCo C for parity), at rest in water (floating),
swimming (d = 5), and a drive ramp 2 -> 4 from the pool's edge into the pool."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from cpgjax import media, network, robots, sim
from cpgjax.robots import salamander as sal
from cpgjax.params import CPGParams, CPGState

ROBOT = sal.SALAMANDER
N = len(ROBOT.oscillators)
SECONDS = 6.0
WARMUP = 3.0  # CPG alone before the physics, at each case's first drive (phases lock)
DRY = media.Water(density=0.0)
FLOAT = media.Water(surface_z=media.DEEP)  # the "water" world: deeper than the robot floats
SHORE_X = 0.0  # the ramp's pool: the head and front half start in the water, the tail on land
POOL = media.Water(surface_z=0.12, shore_x=SHORE_X)
RAMP = ((0.0, 2.0), (1.0, 2.0), (2.0, 4.0))  # (t s, drive): walk, then swim
SWIM_DRIVE = sal.SWIM_DRIVE  # high drive: the top of the swimming range, 5
# case: (drive command as breakpoints, water, start from rest (all phases 0: legs down))
CASES = {
    "rest": (((0.0, 0.0),), DRY, True),
    "moving": (((0.0, sal.WALK_DRIVE),), DRY, False),
    "floating": (((0.0, 0.0),), FLOAT, True),
    "swimming": (((0.0, SWIM_DRIVE),), FLOAT, False),
    "ramp": (RAMP, POOL, False),
}


@pytest.fixture(scope="module")
def plant():
    return sim.load_plant(ROBOT)


@pytest.fixture(scope="module")
def runs(plant):
    """One compiled program for every case: the drive per step, the water and the
    initial phases are its (vmapped) arguments."""
    links = media.links_from_model(plant.mj_model)
    n, n_warm = plant.steps(SECONDS), plant.steps(WARMUP)
    t = np.arange(n) * plant.T
    levels = jnp.asarray([np.interp(t, *zip(*cmd)) for cmd, _, _ in CASES.values()], jnp.float32)
    water = jax.tree.map(lambda *a: jnp.stack([jnp.asarray(x, jnp.float32) for x in a]), *[w for _, w, _ in CASES.values()])
    gait = ROBOT.gait("walk")
    phi0 = jnp.asarray([np.zeros(N) if rest else gait.init.phi for _, _, rest in CASES.values()], jnp.float32)
    params = jax.tree.map(lambda a: jnp.asarray(a, jnp.float32), gait.params)
    kick = CPGState(*(jnp.zeros((n, N)) for _ in range(5)))

    @jax.jit
    def run(levels, water, phi0):
        def one(level, w, phi):
            s = CPGState(phi, jnp.zeros(N), jnp.zeros(N), jnp.zeros(N), jnp.zeros(N))
            s = sim.warm_up(params, s, plant.T, n_warm, level[0])
            d0 = sim.initial_data(plant, network.output(s), phi0=s.phi)
            events = sim.Events(kick, jnp.zeros((n, 6)), level)
            _, d, out = sim.rollout(plant, params, s, d0, n, events, remat=False, medium=media.Medium(w, links))
            return d0.qpos, out, d.qvel

        return jax.vmap(one)(levels, water, phi0)

    q0, out, qvel = jax.tree.map(np.asarray, run(levels, water, phi0))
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


# Until the first new contact: the walk starts on two diagonal feet and drops onto its
# belly at step 4. With iterations="1" neither solver converges on the step a contact
# appears (on the earlier gentler gait, one step from the same state: qvel 0.55 off the
# converged solution in C, 0.57 in MJX, 0.03 apart; with 50 iterations they agree to
# 1e-14), so from there on C and MJX part ways (docs/water.md, docs/salamander.md).
PARITY_STEPS = 4
PARITY_TOL = 1e-4  # qpos (m and rad): float32 MJX vs float64 C


def test_mjx_agrees_with_mujoco_c(plant, runs):
    q0, out, _ = runs["moving"]
    qpos, d = _replay_c(plant.mj_model, q0, out.ctrl[:PARITY_STEPS], plant.substeps)
    err = np.abs(qpos - out.qpos[:PARITY_STEPS])
    assert _warnings(d) == {}
    assert err.max() < PARITY_TOL, (err.max(), err.max(0).argmax())
    moved = np.abs(qpos[-1] - q0).max()
    assert moved > 20 * err.max(), (moved, err.max())


def test_moving_on_ground_is_stable(runs):
    _, out, qvel = runs["moving"]
    assert np.all(np.isfinite(out.qpos)) and out.up_z.min() > ROBOT.fall_up_z
    assert np.abs(qvel).max() < 50.0
    assert out.pos[:, 2].min() > 0.01  # on its feet or belly, not through the floor


def test_floats_at_the_surface(plant, runs):
    _, out, qvel = runs["floating"]
    assert np.all(np.isfinite(out.qpos)) and out.up_z.min() > 0.9
    z = out.pos[:, 2]  # the head's tip
    # mean density about 0.92 of water's: it rises off the floor (standing height
    # 0.07 m) to the surface and heaves about it (weakly damped: no wave radiation)
    assert z[100:].min() > 0.12 and z.max() < FLOAT.surface_z + 0.03, (z[100:].min(), z.max())
    assert np.abs(qvel).max() < 0.5


def _second_half(plant, out, drive):
    """The body wave over the run's second half, the speed over its last two thirds,
    positions averaged over one cycle at ``drive``."""
    half, third = len(out.theta) // 2, len(out.theta) // 3
    wave = sal.body_wave(out.qpos[half:][:, plant.qadr[:6]], plant.T)
    return wave, sal.speed(out.pos[third + 1:], out.heading[third + 1:], plant.T, sal.period(drive))


def test_walks_forward_on_a_standing_wave(plant, runs):
    """Low drive on the ground: the body joints of each girdle bend together (lags near
    0) and the two girdles against each other (a node between joint_4 and joint_5,
    lag near pi), and the robot moves forward (measured 0.077 BL/s at d = 2)."""
    _, out, _ = runs["moving"]
    wave, speed = _second_half(plant, out, sal.WALK_DRIVE)
    lags = np.abs(wave["lags"])
    assert lags[[0, 1, 2, 4]].max() < 0.7 and lags[3] > np.pi / 2, wave["lags"]
    assert wave["travelling"] < 0.5, wave  # measured 0.40 (swimming: 0.75)
    assert speed > 0.02, speed
    # the limbs turn round with their phases (0.4 Hz at d = 2): more than one turn
    limbs = out.qpos[:, plant.qadr[6:]]
    assert np.all(limbs[-1] - limbs[0] > 2 * np.pi), limbs[-1] - limbs[0]


def test_swims_on_a_travelling_wave(plant, runs):
    """High drive in water: a wave travelling head to tail, every joint lagging the one
    ahead by about 2 pi / 8 (about one wavelength over the body) and >= 0.3 body
    lengths per second forward (measured 0.32 here, 0.33 over 3 s of a 6 s run)."""
    _, out, _ = runs["swimming"]
    assert np.all(np.isfinite(out.qpos)) and out.up_z.min() > 0.7
    wave, speed = _second_half(plant, out, SWIM_DRIVE)
    assert np.all((wave["lags"] > 0.5) & (wave["lags"] < 1.2)), wave["lags"]
    assert 0.8 < wave["wavelengths"] < 1.6 and wave["travelling"] > 0.6, wave
    assert speed >= 0.3, speed


def test_drive_ramp_ends_swimming_in_the_pool(plant, runs):
    _, out, _ = runs["ramp"]
    assert np.all(np.isfinite(out.qpos)) and out.up_z.min() > ROBOT.fall_up_z  # no fall
    assert out.pos[-1, 0] > SHORE_X + 0.3, out.pos[-1]  # the head well inside the pool
    wave, speed = _second_half(plant, out, RAMP[-1][1])
    assert wave["travelling"] > 0.6 and speed > 0.1, (wave, speed)  # swimming forward
    limbs = out.qpos[:, plant.qadr[6:]]
    k = round(RAMP[-1][0] / plant.T)  # limbs stop above d = 3: still after the ramp
    assert np.abs(limbs[k + 50:] - limbs[k + 50]).max() < 0.5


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
