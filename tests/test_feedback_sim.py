"""Feedback closed through MJX, in one compiled program shared by every test: gains of
0 give the open loop bit for bit, the gain is differentiable (forward mode against
finite differences), and the tuned contact feedback of
optimize/hexapod-forward-tegotae.toml is compared with the open loop under the job's
pushes (a small size of benchmarks/feedback_push.py)."""

from __future__ import annotations

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import ROOT

from cpgjax import feedback, jobs, network, robots, sim
from cpgjax.optim import objective

JOB = ROOT / "optimize" / "hexapod-forward-tegotae.toml"
STARTS = 4
SECONDS = 6.5  # the job's first two shoves (the benchmark runs its 8 s, three shoves)
SEED = 1  # held-out starts: the benchmark tunes the gain on seed 0
TINY = 30  # CPG steps of the rollout whose tangent is checked
H = 0.5  # finite-difference half step of the gain


@pytest.fixture(scope="module")
def job():
    return jobs.load(JOB)


@pytest.fixture(scope="module")
def runs(job):
    start = jobs.start_config(job)
    opts = objective._sim_options(job.options, job.source)
    pushes = [p for p in opts["pushes"] if p.time + p.duration <= SECONDS]
    robot = robots.get_robot(job.robot)
    f = sim.make_objective(robot, SECONDS, job.objective, STARTS, SEED, init=start.init, warmup=opts["warmup"],
                           pushes=pushes, remat=False)
    p = jax.tree.map(jnp.asarray, start.params)
    fb = p.feedback
    g0 = float(np.asarray(start.params.feedback.gain)[0])

    def gained(g):
        return p._replace(feedback=feedback.with_gain(fb, g * jnp.ones_like(fb.gain)))

    def per_start(params, shifts):
        outs = sim.run_starts(f.plant, params, f.init, shifts, f.n_steps, f.n_warm, f.events, remat=False)
        return sim.batch_metrics(f.plant, outs)

    def tiny(g):  # torso x after TINY steps from a standing start: through contact forces and physics
        state = f.init
        data = sim.initial_data(f.plant, network.output(state))
        return sim.rollout(f.plant, gained(g), state, data, TINY, remat=False)[2].pos[-1, 0]

    # Two programs: the open loop, and the closed loop at a traced gain (run at 0 and
    # at g0) with the short rollout's tangents (vmapped over the gains around g).
    # An exact comparison needs programs of the same shape: neither is vmapped.
    open_loop = jax.jit(lambda shifts: per_start(p._replace(feedback=None), shifts))

    @jax.jit
    def closed_loop(g, shifts):
        jvp = jax.vmap(lambda g: jax.jvp(tiny, (g,), (jnp.ones_like(g),)))(g + jnp.array([-H, H, 0.0], jnp.float32))
        return per_start(gained(g), shifts), jvp

    zero, _ = jax.device_get(closed_loop(jnp.float32(0.0), f.shifts))
    tuned, (value, tangent) = jax.device_get(closed_loop(jnp.float32(g0), f.shifts))
    return {"open": jax.device_get(open_loop(f.shifts)), "zero": zero, "tuned": tuned, "value": np.asarray(value),
            "tangent": np.asarray(tangent), "gain": g0}


def test_zero_gain_closed_loop_is_the_open_loop_bit_for_bit(runs):
    for k, v in runs["open"].items():
        assert np.array_equal(v, runs["zero"][k]), k
    assert float(np.mean(runs["open"]["forward_m"])) > 0.05  # the gait walks: a comparison of something


def test_gain_is_differentiable_through_the_rollout(runs):
    """Forward mode through the sensors, CPG and MJX (a short rollout): the tangent at
    g0 against the central difference over [g0 - H, g0 + H]."""
    slope = (runs["value"][1] - runs["value"][0]) / (2 * H)
    tan = runs["tangent"][2]
    assert np.all(np.isfinite(runs["tangent"])) and abs(slope) > 0
    assert abs(tan - slope) <= 0.1 * abs(slope), (tan, slope)


def test_tuned_contact_feedback_against_open_loop_under_pushes(runs):
    """The tuned Tegotae gain (the job's, from benchmarks/feedback_push.py) against the
    open loop on held-out starts under the job's shoves: what the benchmark measured,
    at a small size (docs/feedback.md)."""
    open_m = float(np.mean(runs["open"]["forward_m"]))
    closed_m = float(np.mean(runs["tuned"]["forward_m"]))
    print(f"forward under pushes: open {open_m:.4f} m, closed {closed_m:.4f} m")
    assert closed_m > open_m, (open_m, closed_m)


REPLAY = 200  # CPG steps (2 s) of the closed-loop rollout whose sensors the firmware replays
# rad: the float32 CPG inside MJX against the C float update fed the same float32 readings
# differ by rounding only (measured 7.0e-6 over the 200 steps, phases below 20 rad); a step
# of latency in the replay moves the outputs by 9e-4, a wrong sign of the gains by 0.2.
REPLAY_TOL = 5e-5


@pytest.fixture(scope="module")
def replay(job, tmp_path_factory):
    """The job's Tegotae gait closed loop in MJX, one start of 2 s begun as the
    evaluation protocol begins one (10 s warm-up, phases shifted), recording its sensor
    channels; that gait exported with the state the start began from as its init, and
    fed the recorded trace (host gcc and simavr). One rollout of one start: a smaller
    program than evaluate's (`cpgjax evaluate --record-sensors` runs that one)."""
    from cpgjax.export import export
    from cpgjax.export.check import firmware_check

    start = jobs.start_config(job)
    plant = sim.load_plant(robots.get_robot(job.robot), float(start.T))
    p = sim._as_params(start.params, jnp.float32)
    init = jax.tree.map(lambda a: jnp.asarray(a, jnp.float32), start.init)
    # The shift also keeps the phases below 2 pi + 5 rad, where float32 rounds them
    # finely: at the warm-up's 60 rad the float32 CPG drifts 1.4e-4 rad from float64 in
    # 2 s, while the C, which wraps its phases, stays within 2e-6 of it.
    state = network.shift(sim.warm_up(p, init, plant.T, round(sim.DEFAULT_WARMUP / plant.T)), sim.phase_shifts(0, 1)[0])

    @jax.jit
    def run(params, state):
        data = sim.initial_data(plant, network.output(state), phi0=network.phase(state))
        return sim.rollout(plant, params, state, data, REPLAY, remat=False, record_sensors=True)[2]

    out = jax.device_get(run(p, state))
    cfg = start.replace(init=type(start.init)(*(np.asarray(a, np.float64) for a in state)))
    folder = tmp_path_factory.mktemp("replay") / "teg"
    export([cfg], folder, names=["teg"])
    check = firmware_check(folder, steps=REPLAY, sketch=False, traces=True, sensor_trace=out.sensors)
    return {"out": out, "check": check, "cfg": cfg, "start": start, "folder": folder}


def test_firmware_fed_a_recorded_trace_follows_the_mjx_rollout(replay):
    """Issue 14 item 5: the sensors the MJX rollout fed its CPG, replayed into the
    exported firmware (host gcc and simavr), give the oscillator outputs the JAX CPG
    had inside the rollout, within REPLAY_TOL. The recorded channels, summed as the
    firmware sums them, are what the CPG was fed (the float32 step fed them repeats the
    rollout's outputs); the feedback moves the outputs over 100 times the tolerance,
    and the gains with the wrong sign or the trace a step late miss by over 10 times
    it, so a firmware with either mistake fails."""
    from cpgjax.export import feedback_c

    out, r = replay["out"], replay["check"]
    contact = out.sensors
    assert r["sensor_channels"] == ["contact/foot_lf", "contact/foot_lb", "contact/foot_rf", "contact/foot_rb"]
    assert contact.shape == (REPLAY, 4) and r["sensor_rows"] == REPLAY
    assert 0.02 < float(contact.mean()) < 0.3 and np.ptp(contact, axis=0).min() > 0.05  # feet load and unload
    np.testing.assert_array_equal(r["traces"]["sensors"], contact)
    mjx_theta = out.theta  # (REPLAY, N): the output after CPG step k, as the firmware reports row k + 1
    host, avr = r["traces"]["host"][0][1:], r["traces"]["avr"][0][1:]
    err_host, err_avr = np.abs(host - mjx_theta).max(), np.abs(avr - mjx_theta).max()
    print(f"firmware vs MJX CPG over {REPLAY} steps: host {err_host:.2e} rad, avr {err_avr:.2e} rad")
    assert err_host < REPLAY_TOL and err_avr < REPLAY_TOL, (err_host, err_avr)

    cfg = replay["cfg"]
    fb = cfg.params.feedback
    w = np.stack([feedback_c._weights(s, feedback_c.channels([cfg])) for s in fb.specs])
    f32 = jax.tree.map(lambda a: jnp.asarray(a, jnp.float32), (cfg.params, cfg.init))
    _, theta32 = feedback_c._scan()(*f32, jnp.float32(cfg.T), jnp.asarray(contact @ w.T, jnp.float32))
    assert np.abs(np.asarray(theta32) - mjx_theta).max() < 1e-6
    runs = [{"kind": "gait", "gaits": [0], "steps": REPLAY}]
    flipped = cfg.replace(params=cfg.params._replace(feedback=feedback.with_gain(fb, -np.asarray(fb.gain))))
    open_loop = cfg.replace(params=cfg.params._replace(feedback=feedback.with_gain(fb, 0 * np.asarray(fb.gain))))
    for wrong, trace, factor in ((open_loop, contact, 100), (flipped, contact, 10), (cfg, np.roll(contact, 1, axis=0), 10)):
        theta = feedback_c.reference([wrong], runs, trace)[0][1:]
        assert np.abs(theta - mjx_theta).max() > factor * REPLAY_TOL


def test_a_recorded_trace_file_replays_exactly_and_open_loop_records_nothing(replay, tmp_path, capsys):
    """The CSV `cpgjax evaluate --record-sensors` writes (feedback_c.write_trace) reads
    back exactly (float32 to 9 digits) under the header firmware-check wants, and
    firmware-check replays it; open loop, --record-sensors is refused in one line before
    anything compiles, and writes nothing. (No evaluate compile here: the test budget.)"""
    from cpgjax import feedback, params
    from cpgjax.cli import main
    from cpgjax.export import feedback_c

    cfg = replay["cfg"]
    feedback_c.write_trace(tmp_path / "trace.csv", feedback.channels(cfg.params.feedback.specs), replay["out"].sensors)
    trace, names = feedback_c.load_trace(tmp_path / "trace.csv")
    assert names == replay["check"]["sensor_channels"]
    np.testing.assert_array_equal(trace.astype(np.float32), replay["out"].sensors)
    capsys.readouterr()
    assert main(["firmware-check", str(replay["folder"]), "--steps", "20", "--host-only",
                 "--sensor-trace", str(tmp_path / "trace.csv")]) == 0
    assert json.loads(capsys.readouterr().out)["host_max_err_rad"] < 1e-5
    open_loop = replay["start"].replace(params=replay["start"].params._replace(feedback=None))
    params.save(open_loop, tmp_path / "open.json")
    assert main(["evaluate", "--params", str(tmp_path / "open.json"), "--seconds", "1",
                 "--record-sensors", str(tmp_path / "open.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "cpgjax evaluate: error: recording sensors needs a params file with feedback terms: open loop reads no sensors"
    assert not (tmp_path / "open.csv").exists()
