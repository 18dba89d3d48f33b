"""Sensory feedback without physics: the ODE terms, params files, jobs' gains, the
registry's sources. (The closed loop in MJX: tests/test_feedback_sim.py.)"""

from __future__ import annotations

import json
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from cpgjax import feedback, gaits, jobs, network, params, robots
from cpgjax.errors import InputError, JobError, ParamsError
from cpgjax.optim.space import decode, encode

FEET = ["foot_lf", "foot_lb", "foot_rf", "foot_rb", "foot_ml", "foot_mr"]


def _with(config, items):
    fb = feedback.from_list(items, config.joints)
    return params.validate(config.replace(params=config.params._replace(feedback=fb)))


@pytest.fixture(scope="module")
def fwd():
    return gaits.hexapod_gait("forward")


def _items(**gain):
    return [
        {"name": "teg", "sensor": "contact", "source": ["foot_lf", "foot_lb"], "target": "left", "term": "tegotae",
         "gain": gain.get("teg", 0.5)},
        {"name": "eye", "sensor": "light", "source": "eye_l", "target": "right", "term": "amplitude", "gain": gain.get("eye", 0.1)},
        {"name": "tilt", "sensor": "imu", "source": ["-roll"], "target": "middle", "term": "offset", "gain": gain.get("tilt", 0.2)},
        {"name": "go", "sensor": "joint", "source": "left", "target": "middle", "term": "frequency", "gain": gain.get("go", 0.3)},
    ]


def _state(config):
    return jax.tree.map(jnp.asarray, config.init._replace(phi=np.array([0.3, 1.1, -2.0]), r=np.array([0.1, 0.2, 0.3])))


def test_terms_add_the_documented_rates(fwd):
    """Each term adds its rate to its target oscillator only: Tegotae g N cos(phi_i) on
    the phase, frequency g s, amplitude a_r^2/4 g s on dr, offset a_x^2/4 g s on dx."""
    cfg = _with(fwd, _items())
    s = jnp.array([0.4, 0.7, -0.05, 0.2])
    st = _state(cfg)
    inc = feedback.increment(cfg.params.feedback, s, cfg.params, st)
    g = np.array([0.5, 0.1, 0.2, 0.3])
    a = float(cfg.params.a_r)
    np.testing.assert_allclose(inc.phi, [g[3] * 0.2, g[0] * 0.4 * np.cos(1.1), 0.0], rtol=1e-6)
    np.testing.assert_allclose(inc.dr, [0.0, 0.0, a * a / 4 * g[1] * 0.7], rtol=1e-6)
    np.testing.assert_allclose(inc.dx, [a * a / 4 * g[2] * -0.05, 0.0, 0.0], rtol=1e-6)
    assert not np.any(inc.r) and not np.any(inc.x)


def test_amplitude_term_is_a_shift_of_R(fwd):
    """amplitude moves the target r converges to: one step with reading s equals the
    open-loop step with R_i + g s."""
    cfg = _with(fwd, [_items()[1]])
    st = _state(cfg)
    p = jax.tree.map(jnp.asarray, cfg.params)
    closed = network.step(p, st, cfg.T, readings=jnp.array([0.7]))
    shifted = network.step(p._replace(feedback=None, R=p.R.at[2].add(0.1 * 0.7)), st, cfg.T)
    for a, b in zip(closed, shifted):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-7)


def test_zero_gains_and_no_readings_are_open_loop_bit_for_bit(fwd):
    cfg = _with(fwd, _items(teg=0.0, eye=0.0, tilt=0.0, go=0.0))
    st = _state(cfg)
    p = jax.tree.map(jnp.asarray, cfg.params)
    open_ = network.step(p._replace(feedback=None), st, cfg.T)
    for out in (network.step(p, st, cfg.T, readings=jnp.array([3.0, 0.5, -0.2, 0.1])), network.step(p, st, cfg.T)):
        for a, b in zip(out, open_):
            assert np.array_equal(a, b)
    # and a non-zero gain does change the step (the comparison above can fail)
    live = network.step(p._replace(feedback=feedback.with_gain(p.feedback, jnp.ones(4))), st, cfg.T, readings=jnp.ones(4))
    assert not np.array_equal(live.phi, open_.phi)


def test_gain_gradient_through_the_step(fwd):
    """d phi_left / d gain_teg = T N cos(phi_left): the gains are differentiable."""
    cfg = _with(fwd, _items())
    st = _state(cfg)
    p = jax.tree.map(jnp.asarray, cfg.params)
    s = jnp.array([0.4, 0.7, -0.05, 0.2])
    g = jax.grad(lambda gain: network.step(p._replace(feedback=feedback.with_gain(p.feedback, gain)), st, cfg.T,
                                           readings=s).phi[1])(p.feedback.gain)
    np.testing.assert_allclose(g, [cfg.T * 0.4 * np.cos(1.1), 0, 0, 0], rtol=1e-5, atol=1e-9)


def test_params_file_round_trip_and_open_loop_files_unchanged(fwd, tmp_path):
    cfg = _with(fwd, _items())
    params.save(cfg, tmp_path / "fb.json")
    data = json.loads((tmp_path / "fb.json").read_text())
    assert data["format"] == params.FORMAT_DRIVE
    assert data["feedback"][0] == {"name": "teg", "sensor": "contact", "source": ["foot_lf", "foot_lb"],
                                   "target": "left", "term": "tegotae", "gain": 0.5}
    back = params.load(tmp_path / "fb.json")
    assert back.params.feedback.specs == cfg.params.feedback.specs
    np.testing.assert_array_equal(back.params.feedback.gain, [0.5, 0.1, 0.2, 0.3])
    assert params.dumps(fwd) == params.dumps(params.loads(params.dumps(fwd)))
    assert json.loads(params.dumps(fwd))["format"] == params.FORMAT and "feedback" not in params.dumps(fwd)


@pytest.mark.parametrize("change,message", [
    ({"sensor": "sonar"}, "field 'feedback[0].sensor' = 'sonar' is not one of contact, joint, imu, light"),
    ({"term": "gating"}, "field 'feedback[0].term' = 'gating' is not one of"),
    ({"target": "tail"}, "field 'feedback[0].target' = 'tail' is not an oscillator (middle, left, right)"),
    ({"gain": "0.5"}, "field 'feedback[0].gain' must be a number"),
    ({"gain": 1e9}, "feedback 'teg' gain = 1e+09 must be finite and within +-10000"),
    ({"source": []}, "field 'feedback[0].source' must be a name or a non-empty list of names"),
    ({"colour": "red"}, "unknown field 'feedback[0].colour'"),
    ({"sensor": "imu", "source": "yaw"}, "imu source 'yaw' is not one of roll, pitch"),
])
def test_bad_feedback_is_one_line_naming_the_field(fwd, change, message):
    data = params.to_dict(_with(fwd, _items()))
    data["feedback"][0].update(change)
    with pytest.raises(ParamsError) as err:
        params.from_dict(data, "f.json")
    assert message in str(err.value) and "\n" not in str(err.value)


def test_duplicate_names_and_format_1_refused(fwd):
    data = params.to_dict(_with(fwd, _items()))
    data["feedback"][1]["name"] = "teg"
    with pytest.raises(ParamsError, match="feedback name 'teg' is used twice"):
        params.from_dict(data)
    data = params.to_dict(_with(fwd, _items()))
    data["format"] = params.FORMAT
    with pytest.raises(ParamsError, match="unknown field 'feedback'.*has no feedback terms: use"):
        params.from_dict(data)


def test_registry_names_the_sensors_a_spec_may_read(fwd):
    robot = robots.HEXAPOD3
    robot.check_config(_with(fwd, [_items()[0], _items()[2], _items()[3]]))
    with pytest.raises(InputError, match="robot 'hexapod3' has no light source 'eye_l' .the robot has no light sensors"):
        robot.check_config(_with(fwd, _items()))
    bad = _items()[0] | {"source": ["foot_lf", "foot_xx"]}
    with pytest.raises(InputError, match="no contact source 'foot_xx' .choose from foot_lf, foot_lb"):
        robot.check_config(_with(fwd, [bad]))


JOB = """
robot = "cpg"
objective = "track"
horizon = 1.0
method = "cmaes"
[budget]
iterations = 1
[[feedback]]
name = "teg_l"
sensor = "contact"
source = ["foot_lf", "foot_lb"]
target = "left"
term = "tegotae"
gain = 0.25
[[feedback]]
name = "teg_r"
sensor = "contact"
source = ["foot_rf", "foot_rb"]
target = "right"
term = "tegotae"
gain = 0.5
"""


def test_jobs_vary_gains_by_name_and_tie_them():
    job = jobs.loads(JOB + '[[vary]]\nparam = "gain"\nbounds = [0.0, 2.0]\ntied = true\n')
    start = jobs.start_config(job)
    assert start.params.feedback.names == ("teg_l", "teg_r")
    space = jobs.make_space(job, start)
    assert space.labels == ["gain[teg_l,teg_r]"]
    p = decode(space, jnp.array([0.0]))  # reparam: sigmoid(0) = the middle of the box
    np.testing.assert_allclose(p.feedback.gain, [1.0, 1.0])
    assert p.feedback.specs == start.params.feedback.specs
    one = jobs.loads(JOB + '[[vary]]\nparam = "gain"\nentries = ["teg_r"]\nbounds = [-1.0, 1.0]\n')
    space = jobs.make_space(one, jobs.start_config(one))
    assert space.labels == ["gain[teg_r]"]
    np.testing.assert_allclose(decode(space, encode(space, space.base)).feedback.gain, [0.25, 0.5], rtol=1e-4)


@pytest.mark.parametrize("text,message", [
    (JOB + '[[vary]]\nparam = "gain"\nentries = ["teg_x"]\nbounds = [0.0, 1.0]\n', "names feedback term 'teg_x', not one of teg_l, teg_r"),
    (JOB.split("[[feedback]]")[0] + '[[vary]]\nparam = "gain"\nbounds = [0.0, 1.0]\n', "has no feedback terms"),
    (JOB + '[[vary]]\nparam = "gain"\nbounds = [0.0, 1e6]\n', "leaves the valid range"),
    (JOB.replace('term = "tegotae"\ngain = 0.25', 'term = "tegotae"\ngain = "x"') + '[[vary]]\nparam = "R"\nbounds = [0.0, 1.0]\n',
     "key 'feedback[0].gain' must be a number"),
])
def test_job_feedback_errors_name_the_key(text, message):
    with pytest.raises(JobError) as err:
        job = jobs.loads(text, "j.toml")
        jobs.make_space(job, jobs.start_config(job))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_exporter_writes_the_terms_in_float_and_fixed_point(fwd, tmp_path):
    """The firmware runs the terms (tests/test_export_feedback.py checks it against JAX):
    float keeps the gain, fixed point folds in the phase units per step (T 2^32 / 2 pi)."""
    from cpgjax.export import export

    cfg = _with(fwd, _items()[:1])
    export([cfg], tmp_path / "f", names=["fwd"])
    export([cfg], tmp_path / "x", names=["fwd"], fixed_point=True)
    flt, fix = ((tmp_path / d / "cpg_gaits.h").read_text() for d in ("f", "x"))
    assert "#define CPG_N_FEEDBACK 1" in flt and "#define CPG_N_FEEDBACK 1" in fix
    assert "{ 1, CPG_FB_TEGOTAE, { 1, 1 }, 0.5f }" in flt
    k = float(re.search(r"CPG_FB_TEGOTAE, \{ 1, 1 \}, ([-+0-9.e]+)f", fix).group(1))
    assert k == pytest.approx(0.5 * 0.01 * 2**32 / (2 * np.pi), rel=1e-6)


LAMP_XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <site name="lamp" pos="2 0 0.1"/>
    <body name="torso" pos="0 0 0.1">
      <freejoint/>
      <geom name="hull" type="box" size="0.1 0.05 0.02" mass="1"/>
      <site name="imu"/>
      <site name="eye_front" pos="0.1 0 0"/>
      <site name="eye_back" pos="-0.1 0 0" euler="0 0 180"/>
      <body name="fin" pos="0.1 0 0">
        <joint name="fin" type="hinge" axis="0 0 1" range="-1 1"/>
        <geom name="foot" type="sphere" size="0.01" mass="0.1"/>
      </body>
    </body>
  </worldbody>
  <contact><pair geom1="foot" geom2="floor"/></contact>
  <actuator><position name="fin" joint="fin" kp="1"/></actuator>
</mujoco>
"""


def test_sensor_readers_on_a_small_model():
    """light: 1/2 facing the lamp at light_distance, 0 facing away; imu: the roll a
    rotation gives; joint: the angle in set-point units (sign and offset undone)."""
    import mujoco
    from mujoco import mjx

    from cpgjax import sensors, sim

    robot = robots.Robot("lamp_box", "none.xml", (robots.JointMap("fin", "fin", sign=-1.0, offset=0.2),), "torso", (),
                         lambda name: None, feet=("foot",), imu="imu", light_sensors=("eye_front", "eye_back"),
                         light="lamp", light_distance=1.9)
    plant = sim.plant_from_model(robot, mujoco.MjModel.from_xml_string(LAMP_XML), T=0.01)
    specs = tuple(feedback.Spec(f"s{k}", sensor, src, 0, "frequency") for k, (sensor, src) in enumerate([
        ("light", ("eye_front",)), ("light", ("eye_back",)), ("light", ("eye_front", "-eye_back")),
        ("imu", ("roll",)), ("imu", ("pitch",)), ("joint", ("fin",)), ("contact", ("foot",))]))
    read = sensors.reader(plant, specs)
    roll = 0.3
    q = np.array(plant.mj_model.qpos0)
    q[3:7] = [np.cos(roll / 2), np.sin(roll / 2), 0, 0]  # about x
    q[7] = 0.5
    m = plant.mjx_model
    s = np.asarray(jax.jit(lambda q: read(m, mjx.kinematics(m, mjx.make_data(m).replace(qpos=q))))(jnp.asarray(q, jnp.float32)))
    # Rolled about x, the eyes still look along +-x at a lamp 1.9 m ahead (the 0.1 m offsets
    # of the eyes move them along x only): front cos 1 at 1.9 m, back cos -1 at 2.1 m.
    np.testing.assert_allclose(s[:3], [0.5, 0.0, 0.5], atol=1e-5)
    np.testing.assert_allclose(s[3:6], [roll, 0.0, (0.5 - 0.2) * -1.0], atol=1e-5)
    assert s[6] == 0.0  # no solve yet: no contact force
    with pytest.raises(InputError, match="has no light source 'eye_side'"):
        sensors.reader(plant, (feedback.Spec("x", "light", ("eye_side",), 0, "frequency"),))
