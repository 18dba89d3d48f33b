"""The hexapod model and the CPG inside MJX: gaits walk as named, the model is stable,
MJX agrees with MuJoCo C, bad models fail clearly. Gradients: tests/test_sim_grad.py.

Compiles are shared: the four gaits run as one vmapped program (module fixture)."""

from __future__ import annotations

import functools
import json
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from cpgjax import gaits, network, objectives, render, robots, sim

# MuJoCo picks its GL backend on first import; choose it before this module imports it,
# or test_render (collected after this module) cannot render offscreen.
render.configure_gl()
import mujoco  # noqa: E402
from cpgjax.errors import InputError, ModelError
from cpgjax.params import CPGState

from conftest import ROOT

ROBOT = robots.get_robot("hexapod3")
WALK_GAITS = ("forward", "backward", "cw", "ccw")
SECONDS = 5.0


@pytest.fixture(scope="module")
def plant():
    return sim.load_plant(ROBOT)


@pytest.fixture(scope="module")
def gait_runs(plant):
    """Each of the four gaits from rest (no warm-up: amplitudes ramp up from 0 as on the
    seed's robot), 2 starts each, 5 s, in one compiled program."""
    n_steps = plant.steps(SECONDS)
    configs = [ROBOT.gait(g) for g in WALK_GAITS]
    params = jax.tree.map(lambda *a: jnp.stack([jnp.asarray(x, jnp.float32) for x in a]), *[c.params for c in configs])
    init = jax.tree.map(lambda *a: jnp.stack([jnp.asarray(x, jnp.float32) for x in a]), *[c.init for c in configs])
    shifts = sim.phase_shifts(0, 2)

    @jax.jit
    def run(params, init):
        def one_gait(p, s0):
            def one_start(shift):
                s = s0._replace(phi=s0.phi + shift)
                d0 = sim.initial_data(plant, network.output(s))
                _, _, out = sim.rollout(plant, p, s, d0, n_steps, remat=False)
                return d0.qpos, out

            return jax.vmap(one_start)(shifts)

        qpos0, outs = jax.vmap(one_gait)(params, init)
        return qpos0, outs, jax.vmap(lambda o: sim.batch_metrics(plant, o))(outs)

    qpos0, outs, metrics = run(params, init)
    return {g: (np.asarray(qpos0[i]), jax.tree.map(lambda a: np.asarray(a[i]), outs),
                {k: np.asarray(v[i]) for k, v in metrics.items()}) for i, g in enumerate(WALK_GAITS)}


# --------------------------------------------------------------------------- gaits


@pytest.mark.parametrize("gait", WALK_GAITS)
def test_gait_moves_as_named(gait_runs, gait):
    _, _, m = gait_runs[gait]
    fwd, yaw = m["forward_m"], m["yaw_rad"]
    assert not np.any(m["fell"])
    if gait == "forward":
        assert np.all(fwd > 0.05), fwd  # > 1 cm/s averaged over the ramp-up
        assert np.all(np.abs(yaw) < 0.5), yaw
    elif gait == "backward":
        assert np.all(fwd < -0.05), fwd
        assert np.all(np.abs(yaw) < 0.5), yaw
    elif gait == "cw":
        assert np.all(yaw < -0.5), yaw
        assert np.all(np.abs(fwd) < 0.03), fwd
    else:
        assert np.all(yaw > 0.5), yaw
        assert np.all(np.abs(fwd) < 0.03), fwd


def test_controls_follow_the_registry_map(gait_runs, plant):
    _, out, _ = gait_runs["forward"]
    expect = np.clip(plant.sign * out.theta + plant.offset, plant.lo, plant.hi)
    np.testing.assert_allclose(out.ctrl, expect, atol=1e-6)
    assert plant.sign.tolist() == [-1.0, -1.0, 1.0]
    np.testing.assert_allclose(plant.hi, np.radians([30, 60, 60]), atol=1e-4)


# --------------------------------------------------------------------------- MJX vs MuJoCo C


def _replay_c(m, qpos0, ctrl, substeps):
    d = mujoco.MjData(m)
    d.qpos[:] = qpos0
    mujoco.mj_forward(m, d)
    pos = []
    for c in ctrl:
        d.ctrl[:] = c
        for _ in range(substeps):
            mujoco.mj_step(m, d)
        pos.append(d.qpos[:3].copy())
    return np.array(pos), d


PARITY_SECONDS = 1.0
PARITY_TOL_M = 2e-4  # torso position, m: float32 MJX vs float64 C (measured 2e-5 over 2 s)


@pytest.mark.parametrize("gait", ["forward", "cw"])
def test_mjx_agrees_with_mujoco_c(gait_runs, plant, gait):
    qpos0, out, _ = gait_runs[gait]
    n = plant.steps(PARITY_SECONDS)
    pos_c, _ = _replay_c(plant.mj_model, qpos0[0], out.ctrl[0, :n], plant.substeps)
    err = np.abs(pos_c - out.pos[0, 1 : n + 1]).max()
    assert err < PARITY_TOL_M, err
    moved = np.abs(pos_c[-1] - pos_c[0]).max()
    assert moved > 5 * err or gait == "cw", (moved, err)


def test_rollout_is_mjx_step_with_its_controls(gait_runs, plant):
    """The rollout is mjx.step, substeps per CPG step, with the controls it reports:
    stepping by hand with those controls gives the same motion (float32, same program
    pieces: 1.5e-8 m measured; forgetting the solver's warm start between steps gives 3e-5)."""
    from mujoco import mjx

    qpos0, out, _ = gait_runs["forward"]
    step = jax.jit(lambda d, ctrl: mjx.step(plant.mjx_model, mjx.step(plant.mjx_model, d.replace(ctrl=ctrl))))
    assert plant.substeps == 2
    d = mjx.kinematics(plant.mjx_model, mjx.make_data(plant.mjx_model).replace(qpos=jnp.asarray(qpos0[0])))
    err = []
    for k in range(100):
        d = step(d, jnp.asarray(out.ctrl[0, k]))
        err.append(np.abs(np.asarray(d.qpos) - out.qpos[0, k]).max())
    moved = np.abs(out.qpos[0, 99] - qpos0[0]).max()
    assert max(err) < 1e-6 and moved > 0.05, (max(err), moved)


# --------------------------------------------------------------------------- stability, MuJoCo C


def _run_c_60s(plant, config, seconds=60.0):
    traj = network.simulate(config, seconds)
    m = plant.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    ctrl = np.clip(plant.sign * traj.theta[1:] + plant.offset, plant.lo, plant.hi)
    for c in ctrl:
        d.ctrl[:] = c
        for _ in range(plant.substeps):
            mujoco.mj_step(m, d)
    return d


# Corners of the optimiser's bounds (optimize/hexapod-*.toml): omega 1-12 rad/s, R middle
# 0.05-0.35 rad, R sides 0.2-0.8 rad, X -0.2..0.2 rad, any phase bias.
EXTREMES = [
    # gait, omega, R middle, R sides, X (all joints), phase bias on left<middle and right<middle
    ("forward", 1.0, 0.35, 0.8, 0.2, None),
    ("forward", 12.0, 0.35, 0.8, -0.2, None),
    ("cw", 12.0, 0.35, 0.8, 0.2, None),
    ("ccw", 12.0, 0.05, 0.2, 0.0, None),
    ("backward", 1.0, 0.05, 0.8, -0.2, None),
    ("forward", 12.0, 0.35, 0.8, 0.0, (3.0, -2.0)),
]


@pytest.mark.parametrize("gait", gaits.GAITS)
def test_every_gait_is_stable_for_60_s(plant, gait):
    d = _run_c_60s(plant, ROBOT.gait(gait))
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    warnings = {mujoco.mjtWarning(i).name: d.warning[i].number for i in range(len(d.warning)) if d.warning[i].number}
    assert warnings == {}
    assert 0.02 < d.qpos[2] < 0.05  # torso still at walking height


@pytest.mark.parametrize("gait,omega,r_mid,r_side,x,bias", EXTREMES)
def test_stable_across_bounds(plant, gait, omega, r_mid, r_side, x, bias):
    config = gaits.hexapod_gait(gait, omega=omega)
    phi = np.array(config.params.phi)
    if bias is not None:
        phi[1, 0], phi[2, 0] = bias
    config = config.with_params(R=np.array([r_mid, r_side, r_side]), X=np.full(3, x), phi=phi)
    d = _run_c_60s(plant, config)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    warnings = {mujoco.mjtWarning(i).name: d.warning[i].number for i in range(len(d.warning)) if d.warning[i].number}
    assert warnings == {}
    assert np.abs(d.qvel).max() < 100.0


# --------------------------------------------------------------------------- errors


def _xml():
    return ROBOT.mjcf_path.read_text()


def test_missing_actuator_lists_those_present():
    m = mujoco.MjModel.from_xml_string(_xml().replace('<position name="left"', '<position name="left_servo"'))
    with pytest.raises(ModelError, match=r"no actuator 'left' for oscillator 'left' \(the model has: middle, left_servo, right\)"):
        sim.plant_from_model(ROBOT, m)


def test_cpg_period_must_be_whole_physics_steps():
    m = mujoco.MjModel.from_xml_string(_xml().replace('timestep="0.005"', 'timestep="0.003"'))
    with pytest.raises(ModelError, match=r"T = 0.01 s is not a whole number of physics steps \(timestep = 0.003 s\)"):
        sim.plant_from_model(ROBOT, m)


def test_feature_mjx_cannot_run():
    xml = _xml().replace('integrator="Euler"', 'integrator="implicitfast" density="1000" viscosity="0.001"')
    m = mujoco.MjModel.from_xml_string(xml)
    with pytest.raises(ModelError, match=r"MJX cannot run this model: implicitfast not implemented for fluid drag"):
        sim.plant_from_model(ROBOT, m)


def test_gradients_need_one_solver_iteration():
    m = mujoco.MjModel.from_xml_string(_xml().replace('iterations="1"', 'iterations="4"'))
    with pytest.raises(ModelError, match=r"gradients need <option iterations=\"1\"/>, the model has iterations=4"):
        sim.check_differentiable(sim.plant_from_model(ROBOT, m))


def test_unknown_robot_objective_and_bad_seconds():
    with pytest.raises(InputError, match=rf"unknown robot 'hexapod9' \(choose from {', '.join(robots.ROBOTS)}\)"):
        robots.get_robot("hexapod9")
    with pytest.raises(InputError, match=r"unknown objective 'sideways'"):
        sim.make_objective(ROBOT, 1.0, "sideways")
    with pytest.raises(InputError, match=r"seconds = 1.005 s is not a whole number of CPG steps"):
        sim.make_objective(ROBOT, 1.005)
    with pytest.raises(InputError, match=r"unroll must be a whole number >= 1, got 0"):
        sim.rollout(sim.load_plant(ROBOT), None, None, None, 10, unroll=0)


def test_params_must_match_the_robot_oscillators():
    config = ROBOT.gait("forward").replace(joints=("a", "b", "c"))
    with pytest.raises(InputError, match=r"params joints \['a', 'b', 'c'\] do not match robot 'hexapod3' oscillators \['middle', 'left', 'right'\]"):
        ROBOT.check_config(config)


def test_mjcf_path_resolves_from_the_package():
    assert ROBOT.mjcf_path == (ROOT / "mjcf" / "hexapod3.xml")


def test_a_wheel_ships_every_package_and_model():
    """pyproject lists packages by hand (so that mjcf/ can ship as cpgjax/mjcf in a
    wheel, where robots.mjcf_path looks second): every package folder and every model
    must be in that list and those globs."""
    import fnmatch
    import tomllib

    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "cpgjax").rglob("__init__.py")}
    assert found | {"cpgjax.mjcf"} == set(tool["packages"]), sorted(found ^ set(tool["packages"]))
    assert tool["package-dir"]["cpgjax.mjcf"] == "mjcf"
    models = [p.name for p in (ROOT / "mjcf").iterdir() if p.is_file()]
    unshipped = [m for m in models if not any(fnmatch.fnmatch(m, g) for g in tool["package-data"]["cpgjax.mjcf"])]
    assert models and not unshipped, unshipped
    for robot in robots.ROBOTS.values():
        assert robot.mjcf in models


# --------------------------------------------------------------------------- CLI


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "cpgjax", *args], check=False, cwd=ROOT, capture_output=True, text=True, timeout=600)


# The forward gait for 0.5 s from 2 starts, as `cpgjax evaluate --json` prints it: run once
# for the file (a process's start-up and trace is most of its 10 s), compared with a second
# process's output (determinism) and with a pushed run (the push's effect).
QUIET = ("evaluate", "--robot", "hexapod3", "--gait", "forward", "--seconds", "0.5", "--starts", "2", "--json")


@functools.cache
def _quiet() -> dict:
    r = _cli(*QUIET)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_cli_evaluate_json_is_deterministic_and_walks(tmp_path):
    r = _cli(*QUIET, "--save", str(tmp_path / "run.npz"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("forward_m", "lateral_m", "yaw_rad", "fell", "objective", "physics_steps"):
        assert key in out
    assert out["objective"] == out["forward_m"]
    assert out["forward_m"] > 0.01  # about 3.6 cm/s once warmed up
    assert out["fell"] is False
    assert out["diverged"] is False and out["diverged_starts"] == 0
    assert out["physics_steps"] == 2 * 50 * 2
    assert _quiet()["objective"] == out["objective"]  # another process, the same bits
    from cpgjax import runs

    run = runs.load(tmp_path / "run.npz")
    assert run.feet == ("foot_lf", "foot_lb", "foot_rf", "foot_rb", "foot_ml", "foot_mr")
    assert run.contact.shape == (50, 6) and run.torso_xy.shape == (50, 2)
    # Tripods: while the left front foot is down with the right middle, the right front is up.
    both = run.contact[:, 0] & run.contact[:, 2]
    assert both.mean() < 0.35, both.mean()


def test_cli_errors_are_one_line_exit_2(tmp_path):
    r = _cli("evaluate", "--robot", "nope", "--gait", "forward", "--seconds", "1")
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1] == f"cpgjax evaluate: error: unknown robot 'nope' (choose from {', '.join(robots.ROBOTS)})"
    r = _cli("grad", "--gait", "forward", "--seconds", "1.004")
    assert r.returncode == 2
    assert "seconds = 1.004 s is not a whole number of CPG steps (T = 0.01 s)" in r.stderr


def test_pushes_and_kicks_are_events(plant):
    ev = sim.build_events(plant, 100, [sim.Push(0.2, 0.1, (0.0, 0.5, 0.0))], [network.Perturbation(0.5, {"phi": [1.0, 0, 0]})])
    assert ev.push.shape == (100, 6)
    assert np.count_nonzero(ev.push[:, 1]) == 10 and ev.push[20, 1] == 0.5 and ev.push[30, 1] == 0.0
    assert ev.kick.phi[50, 0] == 1.0 and np.count_nonzero(ev.kick.phi) == 1
    assert sim.build_events(plant, 100) is None
    with pytest.raises(InputError, match=r"push at t = 2 s is after the end of the run \(1 s\)"):
        sim.build_events(plant, 100, [sim.Push(2.0, 0.1, (0, 0, 0))])


# --------------------------------------------------------------------------- events and model fields


@pytest.fixture(scope="module")
def varied(plant):
    """Forward gait, warmed up, 1 s: friction (a vmapped model field) and a sideways push
    (an event array) varied in one compiled program."""
    cfg = ROBOT.gait("forward")
    params = sim._as_params(cfg.params, jnp.float32)
    init = sim.warm_up(params, CPGState(*(jnp.asarray(a, jnp.float32) for a in cfg.init)), plant.T, 1000)
    n = plant.steps(1.0)
    quiet = sim.build_events(plant, n, perturbations=[network.Perturbation(0.0, {"phi": [0.0, 0.0, 0.0]})])
    pushed = sim.build_events(plant, n, [sim.Push(0.3, 0.1, (0.0, 0.5, 0.0))])
    events = jax.tree.map(lambda a, b: jnp.stack([jnp.asarray(a, jnp.float32), jnp.asarray(b, jnp.float32)]), quiet, pushed)

    @jax.jit
    def run(mu, mass_scale, ev):
        mx = plant.mjx_model
        model = mx.tree_replace({"pair_friction": mx.pair_friction.at[:, :2].set(mu[:, None]),
                                 "body_mass": mx.body_mass * mass_scale})
        d0 = sim.initial_data(plant, network.output(init), model)
        _, _, out = sim.rollout(plant, params, init, d0, n, ev, model, remat=False)
        return objectives.forward_progress(out), objectives.lateral_drift(out)

    # Friction per foot pair (lf, lb, rf, rb, ml, mr). Scaling all of it changes little: the
    # stance feet's grip and the drag of the middle foot (it slides with the body) scale together.
    side_slips = (0.02, 0.02, 0.02, 0.02, 0.6, 0.6)
    cases = {"base": ((0.6,) * 6, 1.0, 0), "push": ((0.6,) * 6, 1.0, 1), "slippery": (side_slips, 1.0, 0),
             "all_slippery": ((0.1,) * 6, 1.0, 0), "middle_slips": ((0.6,) * 4 + (0.02, 0.02), 1.0, 0), "heavy": ((0.6,) * 6, 1.5, 0)}
    mu = jnp.asarray([c[0] for c in cases.values()], jnp.float32)
    ms = jnp.asarray([c[1] for c in cases.values()], jnp.float32)
    ev = jax.tree.map(lambda a: a[jnp.asarray([c[2] for c in cases.values()])], events)
    fwd, lat = jax.vmap(run)(mu, ms, ev)
    return {k: (float(fwd[i]), float(lat[i])) for i, k in enumerate(cases)}


def test_push_moves_the_robot_sideways(varied):
    (_, l0), (f1, l1) = varied["base"], varied["push"]
    assert l1 - l0 > 0.005, (l0, l1)  # 0.5 N for 0.1 s to the left on a 47 g robot
    assert f1 > 0.02  # and it keeps walking


def test_friction_and_mass_are_vmappable_model_fields(varied):
    f0, _ = varied["base"]
    fs, _ = varied["slippery"]
    fh, _ = varied["heavy"]
    fa, _ = varied["all_slippery"]
    fm, _ = varied["middle_slips"]
    assert f0 > 0.03
    assert fs < 0.7 * f0, (fs, f0)  # stance feet slip against the dragged middle foot
    assert fm > 1.3 * f0, (fm, f0)  # the dragged middle foot no longer brakes
    assert abs(fa - f0) < 0.2 * f0, (fa, f0)
    assert fh != f0


def test_cli_evaluate_push_and_perturb():
    r = _cli(*QUIET, "--push", "0.1,0.1,0,0.5,0", "--perturb", '0.2={"phi": [0, 0.5, 0]}')
    assert r.returncode == 0, r.stderr
    pushed = json.loads(r.stdout)
    quiet = _quiet()
    assert pushed["lateral_m"] - quiet["lateral_m"] > 0.005, (pushed["lateral_m"], quiet["lateral_m"])
    r = _cli(*QUIET, "--push", "0.1,0.1,0.5")
    assert r.returncode == 2
    assert "--push must look like T,DURATION,FX,FY,FZ (s, s, N), got '0.1,0.1,0.5'" in r.stderr
