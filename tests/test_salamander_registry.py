"""The salamander as a registry robot, physics-free: joint maps that combine oscillators
or read phases (cpgjax/robots/), the plant's mix matrices and controls, feet taken
from the robot's own bodies (a pool floor that is a box), worlds, the exporter's
refusal, jobs and CLI arguments. No MJX rollout is compiled here (tests/test_salamander.py
has the one)."""

from __future__ import annotations

import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from cpgjax import jobs, media, networks, robots, sim
from cpgjax.robots import salamander
from cpgjax.errors import ExportError, InputError, JobError, ModelError

SAL = robots.get_robot("salamander")


def test_registry_has_the_salamander():
    assert robots.ROBOTS["salamander"] is salamander.SALAMANDER
    assert SAL.oscillators == networks.SALAMANDER_JOINTS and SAL.world == "pool"
    assert SAL.gaits == ("walk", "swim")
    for name in SAL.gaits:
        cfg = SAL.gait(name)
        SAL.check_config(cfg)
        assert SAL.hidden(cfg) == () and cfg.params.drive is not None
    assert SAL.gait("walk").default_drive == salamander.WALK_DRIVE
    with pytest.raises(InputError, match="no gait 'forward'"):
        SAL.gait("forward")


def test_joint_map_terms_and_checks():
    body = SAL.joints[0]
    assert body.terms == (("body_l0", 1.0), ("body_r0", -1.0)) and not body.single
    assert body.describe() == "outputs (body_l0 - body_r0)"
    limb = SAL.joints[6]
    assert limb.source == "phase" and limb.terms == (("limb_lf", 1.0),) and not limb.single
    assert robots.HEXAPOD3.joints[0].single and robots.HEXAPOD3.joints[0].terms == (("middle", 1.0),)
    with pytest.raises(ModelError, match="source 'speed' is not one of output, phase"):
        robots.JointMap("a", "a", source="speed")
    with pytest.raises(ModelError, match="weight of 'b' is not finite"):
        robots.JointMap((("a", 1.0), ("b", float("nan"))), "x")
    combo = robots.JointMap((("a", 1.0), ("b", -1.0)), "x")
    with pytest.raises(ModelError, match="need the robot's network"):
        robots.Robot("r", "-", (combo,), "t", (), lambda n: None)
    with pytest.raises(ModelError, match="actuator 'x' reads 'b', not one of its oscillators"):
        robots.Robot("r", "-", (combo,), "t", (), lambda n: None, network=("a", "c"))


@pytest.fixture(scope="module")
def plant():
    return sim.load_plant(SAL)


def test_mix_matrices(plant):
    # body joint k: -(left_k - right_k); limbs: their own phase; the tail segments drive nothing
    assert plant.mix.shape == (10, 20) and plant.phase_mix.shape == (10, 20)
    for k in range(6):
        assert plant.mix[k, k] == 1.0 and plant.mix[k, 8 + k] == -1.0 and np.count_nonzero(plant.mix[k]) == 2
    assert not plant.mix[6:].any() and not plant.phase_mix[:6].any()
    np.testing.assert_array_equal(plant.phase_mix[6:, 16:], np.eye(4))
    np.testing.assert_array_equal(plant.sign, [-1.0] * 6 + [1.0] * 4)
    assert not plant.mix[:, [6, 7, 14, 15]].any()
    # the hexapod's plain maps keep the old program: no matrices at all
    hexa = sim.load_plant(robots.HEXAPOD3)
    assert hexa.mix is None and hexa.phase_mix is None


def test_controls_combine_outputs_and_phases(plant):
    rng = np.random.default_rng(0)
    theta = rng.uniform(-0.4, 0.4, 20)
    phi = rng.uniform(-9.0, 9.0, 20)  # unbounded phases: the limbs turn round
    ctrl = np.asarray(sim.controls(plant, jnp.asarray(theta), jnp.asarray(phi)))
    np.testing.assert_allclose(ctrl[:6], np.clip(-(theta[:6] - theta[8:14]), -1.0472, 1.0472), atol=1e-6)
    np.testing.assert_allclose(ctrl[6:], phi[16:], atol=1e-5)
    with pytest.raises(InputError, match="driven by oscillator phases: pass the phases too"):
        sim.controls(plant, jnp.asarray(theta))


def test_feet_are_the_robots_not_a_box_floor():
    """A world with the ground plane and a pool whose floor is a box, both paired with
    the foot: the foot is the robot's geom, neither floor is."""
    xml = """
    <mujoco>
      <option timestep="0.005" iterations="1"/>
      <worldbody>
        <geom name="ground" type="plane" size="1 1 0.1"/>
        <body name="pool"><geom name="pool_floor" type="box" pos="2 0 -0.1" size="1 1 0.05"/></body>
        <geom name="step" type="box" pos="-2 0 0" size="0.5 1 0.05"/>
        <body name="torso" pos="0 0 0.05">
          <freejoint/>
          <geom type="box" size="0.05 0.05 0.02" mass="0.1"/>
          <body pos="0 0 -0.02">
            <joint name="arm" axis="0 1 0" range="-1 1"/>
            <geom name="foot" type="sphere" size="0.01" mass="0.01"/>
          </body>
        </body>
      </worldbody>
      <contact>
        <pair geom1="ground" geom2="foot"/><pair geom1="pool_floor" geom2="foot"/><pair geom1="foot" geom2="step"/>
      </contact>
      <actuator><position name="arm" joint="arm" kp="1"/></actuator>
    </mujoco>"""
    robot = robots.Robot(name="tiny", mjcf="-", joints=(robots.JointMap("arm", "arm"),), torso="torso",
                         gaits=(), gait_fn=lambda name: None)
    plant = sim.plant_from_model(robot, mujoco.MjModel.from_xml_string(xml), source="tiny")
    assert sim.foot_names(plant) == ("foot",)


def test_worlds(plant):
    assert media.world_medium(plant, "ground") is None
    water = media.world_medium(plant, "water")
    assert water.water.surface_z == media.DEEP and water.water.shore_x == -np.inf
    pool = media.world_medium(plant)  # the robot's own: the pool
    assert pool.water.shore_x == 1.0 and pool.water.surface_z == 0.12
    assert pool.links.body.tolist() == list(range(1, plant.mj_model.nbody))
    with pytest.raises(InputError, match="unknown world 'lava' \\(choose from ground, water, pool\\)"):
        media.world_medium(plant, "lava")


def test_export_refuses_combined_maps():
    from cpgjax.export import servos

    with pytest.raises(ExportError, match="actuator 'joint_1' is driven by outputs \\(body_l0 - body_r0\\); the firmware"):
        servos.robot_servos(SAL, networks.SALAMANDER_JOINTS)


def _job(tmp_path, extra: str):
    path = tmp_path / "job.toml"
    path.write_text(f"""robot = "salamander"\nobjective = "forward"\nstart = "swim"\nhorizon = 1.0\n
[budget]\niterations = 1\n{extra}\n[[vary]]\nparam = "omega"\nbounds = [1.0, 12.0]\n""")
    return jobs.load(path)


def test_job_starts_from_the_robots_gait_and_checks_the_world(tmp_path):
    job = _job(tmp_path, '[options]\nworld = "water"\n')
    start = jobs.start_config(job)
    assert start.name == "salamander_swim" and start.default_drive == salamander.SWIM_DRIVE
    bad = _job(tmp_path, '[options]\nworld = "lava"\n')
    with pytest.raises(JobError, match="key 'options.world': unknown world 'lava'"):
        jobs.build(bad)


def test_cli_world_argument(capsys):
    from cpgjax import cli

    with pytest.raises(SystemExit) as exit_:
        cli.main(["evaluate", "--robot", "salamander", "--gait", "walk", "--seconds", "1", "--world", "lava"])
    assert exit_.value.code == 2
    assert "--world: invalid choice: 'lava'" in capsys.readouterr().err


def test_swim_job_file_spans_the_whole_network():
    from pathlib import Path

    job = jobs.load(Path(__file__).resolve().parents[1] / "optimize" / "salamander-swim.toml")
    start, space, objective = jobs.build(job)
    assert start.name == "salamander_swim" and job.options["world"] == "water"
    n_phi = 20 * 19
    assert space.dim == n_phi + 16 + 1, space.dim
    assert objective.differentiable and objective.steps_per_eval == 4 * 300 * 2
