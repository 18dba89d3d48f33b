"""Drive maps and hidden oscillators in MJX physics: three small compiled shapes (the
plain forward gait's is the one test_sim's CLI evaluations use, so the persistent
cache shares it)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cpgjax import render

render.configure_gl()  # before MuJoCo is imported (test_render renders offscreen later)
from cpgjax import drive, gaits, params, robots, sim  # noqa: E402
from cpgjax.cli import main  # noqa: E402
from cpgjax.errors import InputError  # noqa: E402
from cpgjax.params import CPGConfig, CPGParams, CPGState  # noqa: E402

ROBOT = robots.get_robot("hexapod3")
SECONDS, STARTS = 0.5, 2  # as test_sim's CLI evaluations
RAMP = "0=1,0.2=1,0.3=3"  # three segments: [0, 0.2] at 1, [0.2, 0.3] rising, [0.3, 0.5] at 3


def hidden_network() -> CPGConfig:
    """The forward gait plus two hidden oscillators: h1 couples both ways with the middle
    (and sits at a 0.3 rad offset, so its output is unlike any joint's), h2 follows the
    left. Both switch off above d = 2; the robot's three are constant in the drive."""
    fwd = gaits.hexapod_gait("forward")
    n = 5
    w, phi = np.zeros((n, n)), np.zeros((n, n))
    w[:3, :3], phi[:3, :3] = fwd.params.w, fwd.params.phi
    w[3, 0], phi[3, 0], w[0, 3] = 1.0, np.pi / 2, 0.2
    w[4, 1], phi[4, 1] = 1.0, -np.pi / 2
    omega = np.full(n, 2 * np.pi)
    R = np.concatenate([fwd.params.R, [0.5, 0.5]])
    X = np.array([0.0, 0.0, 0.0, 0.3, 0.0])
    maps = drive.DriveMap(d_lo=np.zeros(n), d_hi=np.array([1.0, 1.0, 1.0, 2.0, 2.0]), omega_hi=omega, R_hi=R, X_hi=X,
                          off_lo=np.zeros(n), off_hi=np.array([0.0, 0.0, 0.0, 1.0, 1.0]), width=np.float64(0.0))
    p = CPGParams(omega=omega, w=w, phi=phi, R=R, X=X, a_r=fwd.params.a_r, a_x=fwd.params.a_x, drive=maps)
    z = np.zeros(n)
    init = CPGState(phi=np.concatenate([fwd.init.phi, [0.0, 0.0]]), r=z, dr=z, x=z, dx=z)
    joints = ("middle", "left", "right", "h1", "h2")
    return params.validate(CPGConfig(joints, p, init, fwd.T, name="hidden", default_drive=1.0))


@pytest.fixture(scope="module")
def plain():
    return sim.evaluate(ROBOT, ROBOT.gait("forward"), SECONDS, n_starts=STARTS, return_outputs=True)


def test_constant_maps_are_bit_identical_in_physics(plain):
    mapped = drive.with_constant_maps(ROBOT.gait("forward"), 2.0)
    res = sim.evaluate(ROBOT, mapped, SECONDS, n_starts=STARTS, return_outputs=True, drive=drive.parse("0=0,0.2=5"))
    for field, a, b in zip(sim.SimOut._fields, plain["outputs"], res["outputs"]):
        np.testing.assert_array_equal(a, b, err_msg=field)
    for key in ("forward_m", "lateral_m", "yaw_rad", "energy_j", "objective"):
        assert res[key] == plain[key], key
    assert plain["forward_m"] > 0.01  # it walks: the comparison is of a real gait
    assert "segments" not in plain and len(res["segments"]) == 2


@pytest.fixture(scope="module")
def hidden():
    return sim.evaluate(ROBOT, hidden_network(), SECONDS, n_starts=STARTS, return_outputs=True, drive=drive.parse(RAMP))


def test_hidden_oscillators_couple_but_drive_no_actuator(hidden):
    out = hidden["outputs"]
    plant = sim.load_plant(ROBOT)
    assert out.theta.shape == (STARTS, 50, 5) and out.ctrl.shape == (STARTS, 50, 3) and out.phase.shape == (STARTS, 50, 5)
    want = np.clip(plant.sign * out.theta[..., :3] + plant.offset, plant.lo, plant.hi)
    np.testing.assert_array_equal(out.ctrl, want)
    # h1's output (offset 0.3 rad) is unlike every control: a wrong map could not pass the line above
    for j in range(3):
        assert np.max(np.abs(out.theta[..., 3] - out.ctrl[..., j])) > 0.1
    assert not hidden["fell"]


def test_evaluate_reports_metrics_per_drive_segment(hidden, plain):
    segs = hidden["segments"]
    assert [(s["t0"], s["t1"], s["d0"], s["d1"]) for s in segs] == [(0.0, 0.2, 1.0, 1.0), (0.2, 0.3, 1.0, 3.0), (0.3, 0.5, 3.0, 3.0)]
    # yaw and energy add up over the segments (forward is along each segment's own heading)
    assert sum(s["yaw_rad"] for s in segs) == pytest.approx(hidden["yaw_rad"], abs=1e-5)
    assert sum(s["energy_j"] for s in segs) == pytest.approx(hidden["energy_j"], rel=1e-5)
    assert hidden["drive"] == RAMP
    # the hidden oscillators pull on the robot's: the walk differs from the plain gait's
    assert abs(hidden["forward_m"] - plain["forward_m"]) > 1e-4


def test_cli_evaluate_json_has_segments(tmp_path, capsys, hidden):
    path, run = tmp_path / "hidden.json", tmp_path / "run.npz"
    params.save(hidden_network(), path)
    argv = ["evaluate", "--params", str(path), "--seconds", str(SECONDS), "--starts", str(STARTS), "--json", "--drive", RAMP]
    assert main([*argv, "--save", str(run)]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["segments"] == hidden["segments"] and out["drive"] == RAMP
    from cpgjax import runs

    saved = runs.load(run)
    assert saved.joints == ("middle", "left", "right", "h1", "h2")
    np.testing.assert_allclose(saved.drive[[0, 19, 24, 29, 49]], [1.0, 1.0, 2.0, 3.0, 3.0], atol=1e-9)


def test_params_joints_validation_names_hidden_oscillators():
    cfg = hidden_network()
    ROBOT.check_config(cfg)
    assert ROBOT.hidden(cfg) == ("h1", "h2")
    assert ROBOT.hidden(ROBOT.gait("forward")) == ()
    first = cfg.replace(joints=("h1", "middle", "left", "right", "h2"))
    with pytest.raises(InputError, match=r"hidden oscillators \('h1'\) must come after the robot's"):
        ROBOT.check_config(first)
    missing = cfg.replace(joints=("middle", "left", "h0", "h1", "h2"))
    with pytest.raises(InputError, match=r"\['middle', 'left', 'h0', 'h1', 'h2'\] do not match robot 'hexapod3' oscillators "
                                         r"\['middle', 'left', 'right'\]: it lacks 'right'"):
        ROBOT.check_config(missing)
    swapped = cfg.replace(joints=("left", "middle", "right", "h1", "h2"))
    with pytest.raises(InputError, match="they are in another order"):
        ROBOT.check_config(swapped)
