"""Feedback terms and Rulkov's map in the exported firmware, without physics: the C fed a
recorded sensor table against the JAX step fed the same rows, on the host and in simavr;
the sketch's sensor reads; the wiring file's one-line errors; Rulkov's map step."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from cpgjax import feedback, gaits, network, params
from cpgjax.errors import ExportError
from cpgjax.export import export, feedback_c
from cpgjax.export.check import firmware_check
from cpgjax.oscillators import rulkov

ITEMS = [
    {"name": "teg_l", "sensor": "contact", "source": ["foot_lf", "foot_lb"], "target": "left", "term": "tegotae", "gain": -1.0},
    {"name": "teg_r", "sensor": "contact", "source": ["foot_rf", "-foot_rb"], "target": "right", "term": "tegotae", "gain": 2.0},
    {"name": "tilt", "sensor": "imu", "source": ["-roll"], "target": "middle", "term": "offset", "gain": 0.5},
    {"name": "go", "sensor": "joint", "source": "left", "target": "middle", "term": "frequency", "gain": 3.0},
    {"name": "amp", "sensor": "contact", "source": "foot_lf", "target": "right", "term": "amplitude", "gain": 0.5},
]
CHANNELS = ["contact/foot_lf", "contact/foot_lb", "contact/foot_rf", "contact/foot_rb", "imu/roll", "joint/left"]


def _with(config, items):
    fb = feedback.from_list(items, config.joints)
    return params.validate(config.replace(params=config.params._replace(feedback=fb)))


def _gaits():
    """Every term and sensor in one gait, two terms in another, open loop in a third."""
    return [_with(gaits.hexapod_gait("forward"), ITEMS), _with(gaits.hexapod_gait("cw"), ITEMS[:2]), gaits.hexapod_gait("ccw")]


@pytest.fixture(scope="module")
def fb_check(tmp_path_factory):
    out = tmp_path_factory.mktemp("fw") / "fb"
    export(_gaits(), out, names=["fwd", "cw", "ccw"])
    return out, firmware_check(out, steps=300, switch_steps=150, traces=True)


def test_feedback_firmware_matches_the_jax_step_fed_the_same_sensors(fb_check, x64):
    """Host and AVR against float64 JAX, each step fed the same recorded row (the
    switch run carries the state through gaits with 5, 2 and no terms); the feedback
    moves the output far more than the tolerance, so a C that ignored it would fail."""
    _, r = fb_check
    assert r["sensor_channels"] == CHANNELS and r["sensor_rows"] == 512
    assert r["host_max_err_rad"] < 1e-4 and r["avr_max_err_rad"] < 1e-4, r
    assert r["host_avr_max_diff_rad"] < 1e-6
    fwd = gaits.hexapod_gait("forward")
    open_loop = np.asarray(network.rollout(fwd.params, fwd.init, fwd.T, 300).theta)
    assert np.abs(r["traces"]["reference"][0] - open_loop).max() > 0.02
    # The open-loop gait of the export runs as it did (its run is the third).
    ccw = gaits.hexapod_gait("ccw")
    assert np.abs(r["traces"]["reference"][2] - np.asarray(network.rollout(ccw.params, ccw.init, ccw.T, 300).theta)).max() < 1e-6
    assert 21_000 < r["avr_cycles_per_step"] <= r["estimated_cycles_per_step"] <= r["budget_cycles"] and r["fits_budget"]
    assert r["ram_bytes"] + r["stack_bytes_cpg_step"] < 512


def test_the_sketch_reads_its_sensors_before_each_step(fb_check):
    """The default wiring: channel k on the k-th free analog pin, scaled to cpgjax's
    units. Run in simavr its pins read 0, so the pulses follow the JAX rollout fed
    those readings (an imu/joint channel is centred: 0 counts is -pi/2 rad, -150 deg)."""
    out, r = fb_check
    ino = (out / "fb.ino").read_text()
    assert "static void cpg_read_sensors(float *s)" in ino and "cpg_read_sensors(cpg.sensor);" in ino
    for k, pin in enumerate(["A0", "A1", "A2", "A3", "A4", "A5"]):
        assert f"analogRead({pin})" in ino
    assert "s[CPG_SENSOR_IMU_ROLL] = ((float)analogRead(A4) - 511.5f) * 0.0030709605f;" in ino
    assert "#define CPG_N_SENSORS 6" in (out / "cpg_gaits.h").read_text()
    wiring = json.loads((out / "cpgjax_export.json").read_text())["sensors"]
    assert [f"{w['sensor']}/{w['name']}" for w in wiring] == CHANNELS
    assert "sketch" not in r and r["sketch_pulses"] >= 3 * 145
    assert r["sketch_servo_max_err_us"] < 1.0


def test_a_recorded_trace_is_fed_to_c_and_jax_alike(fb_check):
    out, _ = fb_check
    rng = np.random.default_rng(0)
    trace = np.abs(rng.normal(0.0, 0.2, (50, 6)))  # 50 rows, repeated
    r = firmware_check(out, steps=200, switch_steps=100, avr=False, sketch=False, traces=True, sensor_trace=trace)
    assert r["sensor_rows"] == 50 and r["host_max_err_rad"] < 1e-4
    np.testing.assert_array_equal(r["traces"]["sensors"], trace.astype(np.float32))
    with pytest.raises(ExportError, match=r"the sensor trace must be \(rows, 6\) readings"):
        firmware_check(out, steps=10, avr=False, sketch=False, sensor_trace=trace[:, :5])


def test_cli_firmware_check_reads_a_recorded_trace_and_checks_its_columns(fb_check, tmp_path, capsys):
    from cpgjax.cli import main

    out, _ = fb_check
    rows = np.abs(np.sin(np.arange(40)[:, None] * 0.1 + np.arange(6)))
    (tmp_path / "t.csv").write_text(",".join(CHANNELS) + "\n" + "\n".join(",".join(f"{v:.6f}" for v in r) for r in rows) + "\n")
    trace, names = feedback_c.load_trace(tmp_path / "t.csv")  # what the CLI reads (its run builds the sketch too: slow)
    assert names == CHANNELS and np.allclose(trace, rows, atol=1e-6)
    capsys.readouterr()
    (tmp_path / "t.csv").write_text("contact/foot_lb," + ",".join(CHANNELS[1:]) + "\n0,0,0,0,0,0\n")
    assert main(["firmware-check", str(out), "--steps", "5", "--host-only", "--sensor-trace", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err
    assert "--sensor-trace columns contact/foot_lb" in err and len(err.strip().splitlines()) == 1


def test_sensor_wiring_file(tmp_path):
    cfg = _with(gaits.hexapod_gait("forward"), ITEMS[:1] + ITEMS[2:3])
    (tmp_path / "s.toml").write_text('[contact.foot_lf]\npin = 4\nhigh = 0.15\npullup = true\n\n'
                                     '[imu.roll]\npin = "A3"\nzero = 500\nscale = 0.002\n')
    export([cfg], tmp_path / "fw", names=["fwd"], sensors=tmp_path / "s.toml")
    ino = (tmp_path / "fw" / "fw.ino").read_text()
    assert "pinMode(4, INPUT_PULLUP);" in ino
    assert "s[CPG_SENSOR_CONTACT_FOOT_LF] = digitalRead(4) == HIGH ? 0.15f : 0.0f;" in ino
    assert "s[CPG_SENSOR_IMU_ROLL] = ((float)analogRead(A3) - 500.0f) * 0.002f;" in ino
    assert "analogRead(A0)" in ino  # foot_lb: the first free analog pin by default


@pytest.mark.parametrize("text, message", [
    ('[contact.foot_xx]\npin = "A0"\n', "'contact.foot_xx' is not a sensor channel of these gaits (they read contact.foot_lf, contact.foot_lb, imu.roll)"),
    ('[imu.roll]\npin = 9\n', "sensor imu/roll: pin 9 drives a servo"),
    ('[imu.roll]\npin = "A7"\n', "'imu.roll.pin' must be \"A0\"..\"A5\" (analog) or 2..19 (digital), got 'A7'"),
    ('[imu.roll]\npin = "A0"\nhigh = 1.0\n', "'imu.roll.high' is for a digital pin; A0 is read with analogRead"),
    ('[imu.roll]\npin = "A1"\n[contact.foot_lf]\npin = "A1"\n', "both read pin A1"),
    ('[imu.roll]\npin = "A0"\nscale = nan\n', "'imu.roll.scale' must be a finite number, got nan"),
    ('[imu.roll]\npins = "A0"\n', "unknown key 'imu.roll.pins'"),
])
def test_wiring_mistakes_are_one_line_and_write_nothing(tmp_path, text, message):
    cfg = _with(gaits.hexapod_gait("forward"), ITEMS[:1] + ITEMS[2:3])
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(ExportError, match=re.escape(message)) as err:
        export([cfg], tmp_path / "fw", names=["fwd"], sensors=tmp_path / "s.toml")
    assert "\n" not in str(err.value) and not (tmp_path / "fw").exists()


def test_fixed_point_feedback_matches_the_jax_step_and_host_equals_avr(tmp_path, x64):
    """The fixed-point update with the same terms and sensor rows: within its 3e-3 target,
    host and AVR bit for bit (each term's float product is rounded to an integer change)."""
    export(_gaits(), tmp_path / "fx", names=["fwd", "cw", "ccw"], fixed_point=True)
    r = firmware_check(tmp_path / "fx", steps=300, switch_steps=150, sketch=False, traces=True)
    assert r["mode"] == "fixed" and r["host_max_err_rad"] < 3e-3 and r["avr_max_err_rad"] < 3e-3, r
    assert r["host_avr_max_diff_rad"] == 0.0
    fwd = gaits.hexapod_gait("forward")
    open_loop = np.asarray(network.rollout(fwd.params, fwd.init, fwd.T, 300).theta)
    assert np.abs(r["traces"]["reference"][0] - open_loop).max() > 0.02  # the terms act
    assert r["avr_cycles_per_step"] <= r["estimated_cycles_per_step"] <= r["budget_cycles"]


def test_what_the_feedback_firmware_refuses(tmp_path):
    with pytest.raises(ExportError, match="sensors were given but no gait has feedback terms"):
        export([gaits.hexapod_gait("forward")], tmp_path / "fw", names=["fwd"], sensors={})
    assert not (tmp_path / "fw").exists()


def test_cli_export_takes_a_sensors_file(tmp_path):
    from cpgjax.cli import main

    params.save(_with(gaits.hexapod_gait("forward"), ITEMS[:1]), tmp_path / "f.json")
    (tmp_path / "s.toml").write_text('[contact.foot_lb]\npin = 7\n')
    assert main(["export", str(tmp_path / "f.json"), "--out", str(tmp_path / "fw"), "--sensors", str(tmp_path / "s.toml")]) == 0
    assert "digitalRead(7)" in (tmp_path / "fw" / "fw.ino").read_text()
    (tmp_path / "s.toml").write_text('[contact.foot_lb]\npin = 1\n')
    assert main(["export", str(tmp_path / "f.json"), "--out", str(tmp_path / "fw2"), "--sensors", str(tmp_path / "s.toml")]) == 2
    assert not (tmp_path / "fw2").exists()


# --------------------------------------------------------------------------- Rulkov's map


def _rulkov(n: int = 3, g: float = 0.1, joints=gaits.HEXAPOD_JOINTS) -> params.CPGConfig:
    """Bursting Rulkov neurons (alpha 4.1) on a ring of excitatory-looking synapses."""
    G = np.zeros((n, n))
    for i in range(n):
        G[i, (i + 1) % n] = G[i, (i - 1) % n] = g
    o = np.ones(n)
    p = rulkov.Params(alpha=o * 4.1, mu=o * 1e-3, sigma=o * -1.5, beta_e=np.float64(0.1), sigma_e=np.float64(0.1), g=G,
                      x_rp=np.full((n, n), -1.8), x_th=np.float64(0.0))
    s = rulkov.State(x=np.linspace(-1.0, 0.5, n), y=o * -3.0)
    return params.validate(params.CPGConfig(tuple(joints), p, s, 0.01, model="rulkov"))


def test_rulkov_map_exports_and_each_firmware_step_is_the_jax_map(tmp_path):
    """Two gaits (coupled, uncoupled with another sigma) and the switch run, host and
    simavr: every reported state against the float64 JAX map applied to the state the
    firmware reported before it. Free running, the float32 map follows float64 only
    for a few iterations: the bursts are chaotic (docs/firmware.md)."""
    one = _rulkov()
    two = one.replace(params=one.params._replace(g=np.zeros((3, 3)), sigma=np.full(3, -1.0)))
    export([one, two], tmp_path / "fw", names=["a", "b"], robot="hexapod3")
    assert "#define CPG_MODEL_RULKOV 1" in (tmp_path / "fw" / "cpg_gaits.h").read_text()
    r = firmware_check(tmp_path / "fw", steps=300, switch_steps=150, sketch=False, traces=True)
    assert r["host_map_step_max_err"] < 1e-5 and r["avr_map_step_max_err"] < 1e-5, r
    assert np.ptp(r["traces"]["reference"][0][:, 0]) > 1.0  # it spikes
    assert np.abs(r["traces"]["host"][0][:9] - r["traces"]["reference"][0][:9]).max() < 1e-4
    assert r["host_max_err_rad"] > 0.1  # and then the float32 bursts part from float64's
    assert 10_000 < r["avr_cycles_per_step"] <= r["estimated_cycles_per_step"] <= r["budget_cycles"]
    assert r["ram_bytes"] + r["stack_bytes_cpg_step"] < 512


def test_rulkov_networks_over_the_budget_are_refused(tmp_path):
    with pytest.raises(ExportError, match=r"network of 12 oscillators with 24 couplings needs about \d+ cycles"):
        export([_rulkov(12, joints=[f"u{i}" for i in range(12)])], tmp_path / "fw", names=["a"])
    assert feedback_c.estimate_cycles(_rulkov(), [_rulkov()]) == 0
