"""Drive maps (cpgjax.drive) without physics: the maps against Ijspeert's and against the
ODE's closed forms, their gradients, params files /2, schedules, jobs and the CLI."""

from __future__ import annotations

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from cpgjax import drive, gaits, jobs, network, networks, params
from cpgjax.cli import main
from cpgjax.errors import ExportError, InputError, JobError, ParamsError
from cpgjax.optim import space as space_mod
from cpgjax.params import CPGConfig, CPGParams, CPGState


def one_oscillator(omega=2.0, R=0.5, a=2.0, **maps) -> CPGConfig:
    """A lone oscillator (no coupling) with drive maps: its phase and amplitude follow the
    maps exactly as the ODE says."""
    one = np.ones(1)
    m = drive.DriveMap(d_lo=maps.get("d_lo", 1.0) * one, d_hi=maps.get("d_hi", 3.0) * one,
                       omega_hi=maps.get("omega_hi", omega) * one, R_hi=maps.get("R_hi", R) * one, X_hi=0 * one,
                       off_lo=maps.get("off_lo", 0.0) * one, off_hi=maps.get("off_hi", 0.0) * one,
                       width=np.float64(maps.get("width", 0.0)))
    p = CPGParams(omega=omega * one, w=np.zeros((1, 1)), phi=np.zeros((1, 1)), R=R * one, X=0 * one,
                  a_r=np.float64(a), a_x=np.float64(a), drive=m)
    z = np.zeros(1)
    return params.validate(CPGConfig(("a",), p, CPGState(z, z, z, z, z), 0.01, default_drive=2.0))


# --------------------------------------------------------------------------- the maps


def test_salamander_maps_are_ijspeerts_table(x64):
    """Linear between the thresholds, off outside: the maps reproduce salamander(d) (the
    per-drive builder written from Ijspeert 2007's Table S1) at every drive."""
    maps = networks.salamander_drive()
    at = jax.jit(drive.at)
    for d in (0.0, 0.99, 1.0, 1.7, 3.0, 3.0001, 4.2, 5.0, 5.01, 8.0):
        ref = networks.salamander(d).params
        p = at(jax.tree.map(jnp.asarray, maps.params), d)
        np.testing.assert_allclose(p.omega, ref.omega, atol=1e-12, err_msg=f"d = {d}")
        np.testing.assert_allclose(p.R, ref.R, atol=1e-12, err_msg=f"d = {d}")
    # Limbs (16..19) stop above d = 3 while the body still runs: Ijspeert's swimming.
    p = drive.at(maps.params, 4.0)
    assert np.all(np.asarray(p.omega[16:]) == 0) and np.all(np.asarray(p.R[16:]) == 0)
    assert np.all(np.asarray(p.R[:16]) > 0.4)


def test_smooth_maps_tend_to_the_sharp_ones():
    base = one_oscillator(omega=2.0, omega_hi=6.0, off_hi=1.0).params
    d = jnp.linspace(0.0, 4.0, 401)
    omega = jax.jit(jax.vmap(lambda p, x: drive.evaluate(p, x)[0][0], in_axes=(None, 0)))  # width is a leaf: one compile
    sharp = omega(base, d)
    for width in (0.1, 0.01, 0.001):
        smooth = omega(base._replace(drive=base.drive._replace(width=np.float64(width))), d)
        far = jnp.abs(d - 3.0) > 20 * width  # away from the switch-off edge at d_hi = 3
        # the ramp's corners are rounded by at most width * log 2 / span (times the rise)
        assert float(jnp.max(jnp.abs(smooth - sharp)[far])) < 4.0 * width * np.log(2) / 2 + 1e-5, width
    assert float(sharp[200]) == pytest.approx(4.0)  # d = 2: halfway from 2 to 6 rad/s
    assert float(sharp[-1]) == 0.0  # above d_hi: switched off


def test_frequency_follows_the_map_as_the_drive_ramps(x64):
    """omega(d) linear from 2 rad/s at d = 1 to 6 rad/s at d = 3, drive ramped 1 -> 3 over
    10 s then held: the phase's rate is 2 + 0.4 t, then 6; the phase is its integral."""
    cfg = one_oscillator(omega=2.0, omega_hi=6.0)
    traj = network.simulate(cfg, 12.0, drive=drive.parse("0=1,10=3"))
    t = traj.t[:-1]
    rate = np.diff(traj.state.phi[:, 0]) / cfg.T
    np.testing.assert_allclose(rate, np.where(t < 10, 2 + 0.4 * t, 6.0), atol=1e-9)
    # Euler is the left Riemann sum of the exact integral 20 + 20 + 12 = 52 rad.
    assert traj.state.phi[-1, 0] == pytest.approx(52.0 - 0.4 * cfg.T * 10 / 2, abs=1e-9)
    np.testing.assert_allclose(traj.drive[[0, 500, 1000, 1200]], [1.0, 2.0, 3.0, 3.0])


def test_above_d_hi_the_oscillator_stops_and_its_amplitude_decays_critically_damped(x64):
    """Switched off above d_hi (Ijspeert's limbs): R = 0 and omega = 0, so the phase freezes
    and r decays as the critically damped a-dynamics say, r0 (1 + a t / 2) exp(-a t / 2)."""
    a = 2.0
    cfg = one_oscillator(omega=3.0, R=0.5, a=a, off_hi=1.0)
    cmd = drive.parse("0=2,20=2,20.01=4")  # inside until 20 s, above d_hi = 3 from 20.01 s
    traj = network.simulate(cfg, 30.0, drive=cmd, method="rk4")
    k0 = 2001  # the first step run at d = 4 starts at t = 20.01 s
    r0 = traj.state.r[k0, 0]
    assert r0 == pytest.approx(0.5, abs=1e-7) and abs(traj.state.dr[k0, 0]) < 1e-6
    tau = traj.t[k0:] - traj.t[k0]
    want = r0 * (1 + a * tau / 2) * np.exp(-a * tau / 2)
    np.testing.assert_allclose(traj.state.r[k0:, 0], want, atol=2e-6)
    assert np.all(traj.state.phi[k0:, 0] == traj.state.phi[k0, 0])  # frozen: omega = 0
    assert np.all(np.diff(traj.state.phi[:k0, 0]) > 0)  # ran at omega = 3 before


def _final_r(p: CPGParams, init: CPGState, d_lo, d, n_steps: int = 300):
    """r after n_steps at drive d, as a function of the (single) oscillator's d_lo."""
    sched = network.Schedule(index=jnp.zeros(n_steps, jnp.int32), kick=jax.tree.map(lambda a: jnp.zeros((n_steps, 1)), init),
                             drive=jnp.full(n_steps, d))
    p = jax.tree.map(lambda a: jnp.asarray(a)[None], p)
    p = p._replace(drive=p.drive._replace(d_lo=jnp.reshape(d_lo, (1, 1))))
    return network.rollout(p, init, 0.01, n_steps, schedule=sched).state.r[-1, 0]


final_r = jax.jit(_final_r)  # one compile each for value and gradient, shared by both widths
final_r_grad = jax.jit(jax.grad(_final_r, argnums=2))


def test_smooth_gradient_wrt_d_lo_is_nonzero_near_the_threshold_and_matches_fd(x64):
    """Drive 0.1 below d_lo = 1 with the oscillator off below: the sharp map's gradient with
    respect to d_lo is exactly 0 (the gate is a step); the smooth map's is not, and it is
    the derivative (central finite differences agree)."""
    cfg = one_oscillator(R=0.5, off_lo=1.0, width=0.2)
    p, init = jax.tree.map(jnp.asarray, cfg.params), jax.tree.map(jnp.asarray, cfg.init)
    value, grad = float(final_r(p, init, 1.0, 0.9)), float(final_r_grad(p, init, 1.0, 0.9))
    h = 1e-5
    fd = (float(final_r(p, init, 1.0 + h, 0.9)) - float(final_r(p, init, 1.0 - h, 0.9))) / (2 * h)
    assert 0.05 < value < 0.5  # partly on: the sigmoid edge at d_lo - 0.1
    assert grad < -0.1  # raising d_lo switches more of it off
    assert grad == pytest.approx(fd, rel=1e-6)
    sharp = p._replace(drive=p.drive._replace(width=jnp.asarray(0.0)))
    assert float(final_r(sharp, init, 1.0, 0.9)) == 0.0 and float(final_r_grad(sharp, init, 1.0, 0.9)) == 0.0


def test_maps_vmap_over_drive_levels():
    p = jax.tree.map(jnp.asarray, networks.salamander_drive().params)
    levels = jnp.array([0.5, 2.0, 4.0])
    omega = jax.jit(jax.vmap(lambda d: drive.at(p, d).omega))(levels)
    one = jax.jit(lambda d: drive.at(p, d).omega)
    for k, d in enumerate(levels):
        np.testing.assert_array_equal(omega[k], one(d))


def test_constant_maps_are_bit_identical_to_no_maps():
    """The existing path (no maps) and a constant map under any drive command give the
    same bits, also across a gait switch and a kick, with either integrator."""
    cfg = gaits.hexapod_gait("forward")
    mapped = drive.with_constant_maps(cfg, 1.0)
    assert drive.is_constant(mapped.params)
    kick = [network.Perturbation(7.0, {"phi": [0.0, 0.3, 0.0]})]
    for method in ("euler", "rk4"):
        a = network.simulate(cfg, 15.0, [network.Switch(5.0, gaits.hexapod_params("cw"))], kick, method=method)
        cw = drive.with_constant_maps(gaits.hexapod_gait("cw")).params
        b = network.simulate(mapped, 15.0, [network.Switch(5.0, cw)], kick, method=method, drive=drive.parse("0=0,3=5,9=-2"))
        assert a.drive is None and b.drive is not None
        for x, y in zip(a.state, b.state):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(a.theta, b.theta)


# --------------------------------------------------------------------------- params files


def test_params_files_2_round_trip_and_1_is_unchanged(tmp_path):
    plain = gaits.hexapod_gait("forward")
    text = params.dumps(plain)
    assert json.loads(text)["format"] == "cpgjax.params/1" and "drive" not in text
    assert params.loads(text).params.drive is None
    sal = networks.salamander_drive(default=2.5)
    path = tmp_path / "sal.json"
    params.save(sal, path)
    data = json.loads(path.read_text())
    assert data["format"] == "cpgjax.params/2" and data["drive"]["default"] == 2.5
    back = params.load(path)
    assert back.default_drive == 2.5
    for f in drive.FIELDS:
        np.testing.assert_array_equal(getattr(back.params.drive, f), getattr(sal.params.drive, f))
    assert params.dumps(back) == path.read_text()
    # /2 without a drive object is a network without maps; optional map fields default to "no change".
    data2 = json.loads(text) | {"format": "cpgjax.params/2"}
    assert params.from_dict(data2).params.drive is None
    data2["drive"] = {"default": 1, "d_lo": [0, 0, 0], "d_hi": [2, 2, 2]}
    loaded = params.from_dict(data2)
    np.testing.assert_array_equal(loaded.params.drive.omega_hi, plain.params.omega)
    assert drive.is_constant(loaded.params) and float(loaded.params.drive.width) == 0.0


def _drive_file(**section):
    data = params.to_dict(drive.with_constant_maps(gaits.hexapod_gait("forward"), 1.0))
    data["drive"].update(section)
    return data


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"d_hi": [0.0, 1.0, 1.0]}, "field 'drive.d_hi' = 0 of 'middle' must be above its 'drive.d_lo' = 0"),
        ({"d_lo": [0.0, 2.0, 0.0]}, "field 'drive.d_hi' = 1 of 'left' must be above its 'drive.d_lo' = 2"),
        ({"d_lo": [0.0, 0.0]}, "field 'drive.d_lo' must be 3, got 2"),
        ({"off_lo": [0.0, 2.0, 0.0]}, "field 'drive.off_lo' = 2 is outside [0, 1]"),
        ({"width": -0.1}, "field 'drive.width' = -0.1 is outside [0, 1000]"),
        ({"R_hi": [0.1, -0.2, 0.1]}, "field 'drive.R_hi' = -0.2 is outside [0, 6.28319] rad"),
        ({"omega_hi": [1.0, 1e4, 1.0]}, "field 'drive.omega_hi' = 10000 is outside [-200, 200] rad/s"),
        ({"default": "high"}, "field 'drive.default' must be a number"),
        ({"default": 1e6}, "field 'drive.default' = 1e+06 is outside [-1000, 1000]"),
        ({"gain": 1.0}, "unknown field 'drive.gain'"),
        ({"d_hi": "x"}, "field 'drive.d_hi' must be numbers"),
    ],
)
def test_drive_errors_name_the_field(change, message):
    with pytest.raises(ParamsError, match=message.replace("(", r"\(").replace("[", r"\[").replace("+", r"\+")):
        params.from_dict(_drive_file(**change), "f.json")


def test_drive_object_errors():
    data = _drive_file()
    del data["drive"]["default"]
    with pytest.raises(ParamsError, match=r"f.json: missing field 'drive.default'"):
        params.from_dict(data, "f.json")
    data = _drive_file()
    data["format"] = "cpgjax.params/1"
    with pytest.raises(ParamsError, match=r"unknown field 'drive' \(cpgjax.params/1 has no drive maps: use \"cpgjax.params/2\"\)"):
        params.from_dict(data, "f.json")
    with pytest.raises(ParamsError, match="field 'drive' must be an object"):
        params.from_dict(_drive_file() | {"drive": [1, 2]}, "f.json")
    with pytest.raises(ParamsError, match="'drive.default' is set but there are no drive maps"):
        params.validate(gaits.hexapod_gait("forward").replace(default_drive=1.0))


# --------------------------------------------------------------------------- the command over time


@pytest.mark.parametrize(
    ("text", "times", "values"),
    [("2.5", (0.0,), (2.5,)), (" 0=1, 10=3 ", (0.0, 10.0), (1.0, 3.0)), ("5=-1", (5.0,), (-1.0,))],
)
def test_drive_schedules_parse(text, times, values):
    cmd = drive.parse(text)
    assert (cmd.times, cmd.values) == (times, values)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "--drive must be a number (constant drive) or T=D pairs like 0=1,10=3, got ''"),
        ("fast", "--drive must be a number (constant drive) or T=D pairs like 0=1,10=3, got 'fast'"),
        ("nan", "--drive: drive nan at t = 0 s must be finite, within +-1000"),
        ("0=1,10", "--drive: '10' is not a T=D pair (seconds=drive), in '0=1,10'"),
        ("0=1,,5=2", "--drive: '' is not a T=D pair (seconds=drive), in '0=1,,5=2'"),
        ("0=1,x=2", "--drive: 'x=2' is not a T=D pair (seconds=drive), in '0=1,x=2'"),
        ("5=1,2=3", "--drive: times must increase, got 5 then 2"),
        ("0=1,0=2", "--drive: times must increase, got 0 then 0"),
        ("-1=2", "--drive: time -1 must be a finite number of seconds >= 0"),
        ("inf=2", "--drive: time inf must be a finite number of seconds >= 0"),
        ("0=inf", "--drive: drive inf at t = 0 s must be finite, within +-1000"),
    ],
)
def test_bad_drive_schedules_are_one_line_errors(text, message):
    with pytest.raises(InputError) as err:
        drive.parse(text)
    assert str(err.value) == message


def test_schedules_carry_the_drive_per_step():
    mapped = drive.with_constant_maps(gaits.hexapod_gait("forward"), 1.5)
    _, sched = network.build_schedule(mapped.params, 3, 0.01, 400, drive=drive.parse("1=0,3=4"))
    np.testing.assert_allclose(sched.drive[[0, 100, 200, 300, 399]], [0.0, 0.0, 2.0, 4.0, 4.0])
    _, sched = network.build_schedule(mapped.params, 3, 0.01, 10, default_drive=mapped.default_drive)
    np.testing.assert_array_equal(sched.drive, np.full(10, 1.5))
    plain = gaits.hexapod_params("forward")
    assert network.build_schedule(plain, 3, 0.01, 10)[1].drive is None
    with pytest.raises(ParamsError, match="a drive was given but these params have no drive maps"):
        network.build_schedule(plain, 3, 0.01, 10, drive=drive.parse("2"))
    with pytest.raises(ParamsError, match="all parameter sets have drive maps or none does"):
        network.build_schedule(mapped.params, 3, 0.01, 10, [network.Switch(0.05, plain)], default_drive=1.0)
    with pytest.raises(InputError, match="these params have drive maps: give a drive"):
        network.rollout(mapped.params, mapped.init, 0.01, 5)


# --------------------------------------------------------------------------- jobs


JOB = """
robot = "cpg"
objective = "track"
horizon = 1.0
start = "start.json"
budget = {{ iterations = 1 }}
{vary}
"""


def _job(tmp_path, vary: str, start: CPGConfig | None = None):
    params.save(start or drive.with_constant_maps(gaits.hexapod_gait("forward"), 1.0), tmp_path / "start.json")
    job = jobs.loads(JOB.format(vary=vary), str(tmp_path / "job.toml"), str(tmp_path))
    return jobs.make_space(job, jobs.start_config(job))


def test_jobs_vary_drive_map_coefficients(tmp_path):
    vary = """
[[vary]]
param = "d_lo"
entries = ["left", "right"]
tied = true
bounds = [-1.0, 0.5]
[[vary]]
param = "omega_hi"
entries = ["middle"]
bounds = [3.0, 9.0]
[[vary]]
param = "width"
bounds = [0.0, 0.5]
"""
    sp = _job(tmp_path, vary)
    assert sp.labels == ["d_lo[left,right]", "omega_hi[middle]", "width"]
    p = space_mod.decode(sp, space_mod.coords(sp, np.array([0.25, 7.0, 0.1])))
    np.testing.assert_allclose(p.drive.d_lo, [0.0, 0.25, 0.25], atol=1e-6)
    np.testing.assert_allclose(p.drive.omega_hi, [7.0, 2 * np.pi, 2 * np.pi], atol=1e-5)
    assert float(p.drive.width) == pytest.approx(0.1, abs=1e-6)
    np.testing.assert_allclose(space_mod.values(sp, space_mod.encode(sp, p)), [0.25, 7.0, 0.1], atol=1e-5)
    # decode is traceable: gradients reach the maps' leaves
    g = jax.grad(lambda z: jnp.sum(space_mod.decode(sp, z).drive.d_lo))(jnp.full(3, 0.5))
    assert float(g[0]) > 0 and float(g[1]) == 0.0


def test_jobs_refuse_drive_fields_without_maps_and_unordered_thresholds(tmp_path):
    one = '[[vary]]\nparam = "d_hi"\nentries = ["left"]\nbounds = [{lo}, {hi}]\n'
    with pytest.raises(JobError, match=r"key 'vary\[0\].param' = 'd_hi' is a drive-map coefficient, but the start 'start.json' has no drive maps"):
        _job(tmp_path, one.format(lo=0.5, hi=2.0), gaits.hexapod_gait("forward"))
    with pytest.raises(JobError, match=r"the bounds let d_lo of 'left' reach 0, not below the lowest d_hi -0.5"):
        _job(tmp_path, one.format(lo=-0.5, hi=2.0))
    with pytest.raises(JobError, match=r"key 'vary\[0\].param' = 'd_mid' is not one of omega, w, phi, R, X, a_r, a_x, d_lo"):
        _job(tmp_path, '[[vary]]\nparam = "d_mid"\nbounds = [0, 1]\n')
    with pytest.raises(JobError, match=r"key 'vary\[0\].bounds' \[0, 2\] leaves the valid range \[0, 1\] of 'off_hi'"):
        _job(tmp_path, '[[vary]]\nparam = "off_hi"\nbounds = [0, 2]\n')


def test_exporter_writes_drive_maps_in_fixed_point_for_the_salamander(tmp_path):
    """Ijspeert's network with its maps: too slow in float (20 oscillators), written in
    fixed point with the maps in the header (tests/test_export_drive.py runs the firmware)."""
    from cpgjax.export import export

    with pytest.raises(ExportError, match=r"^network of 20 oscillators .* in float mode, over the budget .*; try --fixed-point$"):
        export([networks.salamander_drive()], tmp_path / "fw", names=["sal"])
    assert not (tmp_path / "fw").exists()
    export([networks.salamander_drive()], tmp_path / "fx", names=["sal"], fixed_point=True)
    header = (tmp_path / "fx" / "cpg_gaits.h").read_text()
    assert "#define CPG_DRIVE 1" in header and "cpg_drive_maps[CPG_N_GAITS]" in header


# --------------------------------------------------------------------------- CLI


def test_cli_simulate_and_plot_take_a_drive(tmp_path, capsys):
    path = tmp_path / "one.json"
    params.save(one_oscillator(omega=2.0, omega_hi=6.0), path)
    assert main(["simulate", "--params", str(path), "--seconds", "2", "--drive", "0=1,1=3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["final_drive"] == 3.0
    assert main(["simulate", "--params", str(path), "--seconds", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["final_drive"] == 2.0  # the file's default
    run, png = tmp_path / "run.npz", tmp_path / "run.png"
    assert main(["simulate", "--params", str(path), "--seconds", "2", "--drive", "0=1,1=3", "--save", str(run)]) == 0
    from cpgjax import runs

    saved = runs.load(run)
    np.testing.assert_allclose(saved.drive[[0, 50, 100, 200]], [1.0, 2.0, 3.0, 3.0])
    assert main(["plot", str(run), "--out", str(png), "--drive", "0=2,1=1"]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["simulate", "--gait", "forward", "--seconds", "1", "--drive", "1=2,0=3"], "--drive: times must increase, got 1 then 0"),
        (["simulate", "--gait", "forward", "--seconds", "1", "--drive", "2"], "a drive was given but these params have no drive maps"),
        (["plot", "missing.npz", "--out", "x.png", "--drive", "0=a"], "--drive: '0=a' is not a T=D pair"),
        (["evaluate", "--gait", "forward", "--seconds", "1", "--drive", "0=1,inf=2"], "--drive: time inf must be"),
        (["render", "--gait", "forward", "--seconds", "1", "--out", "x.gif", "--drive", "x"], "--drive must be a number"),
    ],
)
def test_cli_bad_drive_is_one_line_exit_2(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err, err


def test_a_job_tunes_drive_maps_and_writes_a_params_2_best(tmp_path):
    """End to end on the CPG alone: the quadratic objective at the start's default drive
    (d = 1 = d_hi, so omega = omega_hi there) pulls omega_hi to the target's 9 rad/s; the
    best is a cpgjax.params/2 file whose maps carry it."""
    start = drive.with_constant_maps(gaits.hexapod_gait("forward"), 1.0)
    params.save(start, tmp_path / "start.json")
    text = """
robot = "cpg"
objective = "quadratic"
start = "start.json"
horizon = 0.1
method = "gradient"
population = 2
[options]
target_omega = 9.0
[budget]
iterations = 40
[gradient]
learning_rate = 0.05
[[vary]]
param = "omega_hi"
tied = true
bounds = [2.0, 15.0]
"""
    job = jobs.loads(text, str(tmp_path / "job.toml"), str(tmp_path))
    outcome = jobs.run_job(job, tmp_path / "run", plots=False)
    best = params.load(tmp_path / "run" / "best.json")
    assert json.loads((tmp_path / "run" / "best.json").read_text())["format"] == "cpgjax.params/2"
    np.testing.assert_allclose(best.params.drive.omega_hi, 9.0, atol=0.05)
    np.testing.assert_allclose(best.params.omega, start.params.omega, rtol=1e-6)  # the low end was not varied
    assert best.default_drive == 1.0 and outcome.best_value > outcome.start_value


def test_the_throttle_example_file(x64):
    from conftest import ROOT

    cfg = params.load(ROOT / "optimize" / "forward-throttle.json")
    seed = gaits.hexapod_params("forward").R
    for d, scale in ((-1.0, 0.0), (0.0, 0.0), (0.25, 0.25), (1.0, 1.0), (3.0, 1.0)):
        np.testing.assert_allclose(drive.at(cfg.params, d).R, scale * seed, atol=1e-12)
