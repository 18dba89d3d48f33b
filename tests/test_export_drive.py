"""Drive maps in the exported firmware: the C evaluates omega, R, X from the drive
(cpg_set_drive) and follows the JAX rollout along a drive ramp, on the host and in
simavr; the sketch reads the drive from a potentiometer or a serial byte (CPG alone,
no physics; every build shared through module fixtures)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

from cpgjax import drive, gaits, params
from cpgjax.errors import ExportError
from cpgjax.export import _c, drive_c, export, load_manifest
from cpgjax.export.check import firmware_check

FLOAT_TOL, FIXED_TOL = 1e-4, 3e-3  # the existing checks' targets (tests/test_export.py)


def _maps(name: str, width: float = 0.0, shift: float = 0.0):
    """The seed's forward gait with maps that use every feature: thresholds apart,
    omega, R and X rising or falling, switched fully or partly off below or above."""
    cfg = gaits.hexapod_gait("forward")
    p = cfg.params
    m = drive.DriveMap(
        d_lo=np.array([1.0, 1.5, 0.8]) + shift, d_hi=np.array([2.0, 3.0, 1.2]) + shift,
        omega_hi=np.asarray(p.omega) * np.array([1.5, 0.7, 1.2]), R_hi=np.array([0.3, 0.1, 0.5]),
        X_hi=np.array([0.1, -0.2, 0.0]), off_lo=np.array([0.0, 0.5, 1.0]), off_hi=np.array([1.0, 0.0, 0.25]),
        width=np.float64(width))
    return params.validate(cfg.replace(params=p._replace(drive=m), default_drive=1.2 + shift, name=name))


@pytest.fixture(scope="module")
def drive_float(tmp_path_factory):
    """The built-in drive gait (hidden oscillator q), float, a potentiometer on A0."""
    out = tmp_path_factory.mktemp("fw") / "drivef"
    export([gaits.hexapod_gait("drive")], out, robot="hexapod3", drive_input="analog:A0")
    return out, firmware_check(out, steps=300, sketch_seconds=2.0)


@pytest.fixture(scope="module")
def drive_fixed(tmp_path_factory):
    out = tmp_path_factory.mktemp("fw") / "drivex"
    export([gaits.hexapod_gait("drive")], out, robot="hexapod3", fixed_point=True, drive_input="serial")
    return out, firmware_check(out, steps=300, sketch_seconds=1.5)


@pytest.fixture(scope="module")
def maps_checks(tmp_path_factory):
    """Two gaits with every map feature: float with a smooth and a sharp one, fixed point
    with two sharp ones (switching gaits evaluates the new gait's maps)."""
    base = tmp_path_factory.mktemp("fw")
    out = {}
    for mode, cfgs in (("float", [_maps("smooth", width=0.15), _maps("sharp", shift=0.3)]),
                       ("fixed", [_maps("sharp"), _maps("later", shift=0.3)])):
        # float: the sketch too, with the serial input ('d' and a byte a third into its run)
        export(cfgs, base / mode, fixed_point=mode == "fixed", drive_input="serial" if mode == "float" else None)
        out[mode] = firmware_check(base / mode, steps=200, switch_steps=100, sketch=mode == "float", sketch_seconds=1.5)
    return out


def test_drive_gait_follows_a_drive_ramp_in_float(drive_float):
    out, r = drive_float
    assert r["drive_ramp"] == "0=0.5,0.5=0.5,3=3"  # the drive range 1..2 (its thresholds), below and past it
    assert [run["kind"] for run in r["runs"]] == ["gait", "ramp"]
    assert r["host_max_err_rad"] < FLOAT_TOL and r["avr_max_err_rad"] < FLOAT_TOL
    assert max(r["host_max_err_rad_per_run"][1], r["avr_max_err_rad_per_run"][1]) < FLOAT_TOL
    assert r["host_avr_max_diff_rad"] < 1e-6
    # set_drive + step on every ramp step, within the existing budget (80,000 cycles: half of T at 16 MHz)
    assert r["fits_budget"] and r["avr_cycles_per_step_ramp"] <= r["budget_cycles"] == 80_000
    assert r["avr_cycles_per_step_ramp"] < 40_000
    assert r["avr_cycles_per_step"] <= r["estimated_cycles_per_step"]  # the gate's model errs on the safe side
    header = (out / "cpg_gaits.h").read_text()
    assert "#define CPG_N 4" in header and "#define CPG_N_SERVOS 3" in header  # q runs, drives no servo
    assert "#define CPG_DRIVE_INPUT 1 /* analog:A0 */" in header and "#define CPG_DRIVE_PIN A0" in header


def test_sketch_reads_the_potentiometer_in_simavr(drive_float):
    """2.5 V on A0 in simavr: the sketch reads 511 and runs at drive 1 + 511/1023, its
    servo pulses within one pulse step (1 us) plus the driver's 0.44 us of the rollout
    at that drive (at drive 1, the gait's default, they would be off by far more)."""
    _, r = drive_float
    assert r["sketch_drive_input"] == 511
    assert abs(r["sketch_drive"] - (1 + 511 / 1023)) < 1e-6
    assert r["sketch_pulses"] >= 3 * 95
    assert r["sketch_servo_max_err_us"] < 1.5
    assert r["sketch_flash_bytes"] < 28_672 and r["sketch_ram_bytes"] < 1024


def test_drive_gait_fixed_point_ramp_bit_identical(drive_fixed):
    out, r = drive_fixed
    assert r["mode"] == "fixed"
    assert r["host_max_err_rad"] < FIXED_TOL and r["avr_max_err_rad_per_run"][1] < FIXED_TOL
    assert r["host_avr_max_diff_rad"] == 0.0  # the maps are integer too
    assert r["fits_budget"] and r["avr_cycles_per_step_ramp"] < 40_000
    # serial input: simavr sends 'd' and byte 200 a third into the sketch's run; its pulses
    # follow the rollout at the default drive, then at the byte's from the step after
    assert "sketch" not in r and r["sketch_servo_max_err_us"] < 1.5
    # Q16: 1 + 200 * (2^24 / 255 = 65793 in Q24: 257 + 1/256 in Q16) = 116936 / 2^16, within 1e-4 of 1 + 200 / 255
    assert r["sketch_drive"] == drive_c.input_drive(load_manifest(out)["drive_input"], 200, "fixed") == 116936 / 65536
    assert abs(r["sketch_drive"] - (1 + 200 / 255)) < 1e-4
    cmd = drive.parse(r["sketch_drive_command"])
    assert cmd.values[:2] == (1.0, 1.0) and abs(cmd.values[2] - r["sketch_drive"]) < 1e-4 and 0.3 < cmd.times[1] < 0.6
    assert "#define CPG_DRIVE_INPUT 2 /* serial */" in (out / "cpg_gaits.h").read_text()
    assert load_manifest(out)["drive"] == {"input": "serial", "range": [1.0, 2.0], "input_max": 255}


@pytest.mark.parametrize("which", ["drive_float", "drive_fixed"])
def test_input_map_on_the_host_is_the_reference_drive(which, request, tmp_path):
    """cpg_drive_from_input for every ADC reading (float) or byte (fixed point) is the drive
    the checks' reference uses, exactly; the ends are the range's to 1e-4."""
    out, _ = request.getfixturevalue(which)
    inp = load_manifest(out)["drive_input"]
    src = tmp_path / "map.c"
    src.write_text('#include "cpg.h"\n#include <stdio.h>\nint main(void) { unsigned v; for (v = 0; v <= CPG_DRIVE_INPUT_MAX; v++)'
                   ' printf("%.9g\\n", (double)cpg_drive_from_input((uint16_t)v)'
                   + (" / 65536.0" if which == "drive_fixed" else "") + '); return 0; }\n')
    exe = tmp_path / "map"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", "-I", str(out), str(src),
                    str(out / "cpg.c"), "-lm", "-o", str(exe)], check=True)
    got = np.array(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split(), float)
    want = drive_c.input_drive(inp, np.arange(inp.input_max + 1), "fixed" if which == "drive_fixed" else "float")
    np.testing.assert_allclose(got, want, rtol=1e-8, atol=0)
    assert got[0] == 1.0 and abs(got[-1] - 2.0) < 1e-4


def test_every_map_feature_float_smooth_and_fixed(maps_checks):
    for mode, tol in (("float", FLOAT_TOL), ("fixed", FIXED_TOL)):
        r = maps_checks[mode]
        assert [run["kind"] for run in r["runs"]] == ["gait", "gait", "switch", "ramp"], mode
        assert r["drive_ramp"] == "0=-0.45,0.5=-0.45,3=5.8", mode  # range 0.8 .. 3.3 over both gaits
        assert r["host_max_err_rad"] < tol and r["avr_max_err_rad"] < tol, (mode, r["avr_max_err_rad_per_run"])
        assert r["fits_budget"], mode
    assert maps_checks["fixed"]["host_avr_max_diff_rad"] == 0.0
    sk = maps_checks["float"]
    assert sk["sketch_drive"] == float(np.float32(0.8) + np.float32(2.5 / 255) * np.float32(200))  # float32, as the C
    assert sk["sketch_servo_max_err_us"] < 1.5 and sk["sketch_pulses"] >= 3 * 70
    assert maps_checks["float"]["host_avr_max_diff_rad"] < 1e-5


def test_firmware_ramp_differs_from_a_constant_drive(drive_float, x64):
    """The ramp is not vacuous: held at the default drive the rollout leaves the ramp's
    by far more than the tolerance (so the firmware did follow the drive)."""
    from cpgjax import network

    cfg = gaits.hexapod_gait("drive")
    cmd = drive.parse(drive_float[1]["drive_ramp"])
    ramp = network.simulate(cfg, 4.0, drive=cmd).theta
    held = network.simulate(cfg, 4.0).theta
    assert np.abs(ramp - held).max() > 100 * FLOAT_TOL


def test_smooth_map_is_refused_in_fixed_point(tmp_path):
    with pytest.raises(ExportError, match=r"smooth drive map \(width = 0.15\) needs exp and log .* without --fixed-point"):
        export([_maps("smooth", width=0.15)], tmp_path / "fw", fixed_point=True)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("configs, kwargs, match", [
    (lambda: [gaits.hexapod_gait("forward")], {"drive_input": "serial"}, "these gaits have no drive maps"),
    (lambda: [_maps("a"), gaits.hexapod_gait("cw")], {}, "gait 'cw' has no drive maps and gait 'a' has"),
    (lambda: [_maps("a")], {"drive_input": "analog:A7"}, r"analogue pins are A0..A5"),
    (lambda: [_maps("a")], {"drive_input": "pot"}, "--drive-input must be const, analog:A0"),
])
def test_drive_export_refusals_write_nothing(tmp_path, configs, kwargs, match):
    with pytest.raises(ExportError, match=match):
        export(configs(), tmp_path / "fw", **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_drive_maps_with_feedback_terms_are_refused_by_name(tmp_path):
    from cpgjax import feedback

    cfg = _maps("fb")
    fb = feedback.from_list([{"name": "go", "sensor": "joint", "source": "left", "target": "middle", "term": "frequency",
                              "gain": 3.0}], cfg.joints)
    cfg = params.validate(cfg.replace(params=cfg.params._replace(feedback=fb)))
    with pytest.raises(ExportError, match="^gait 'fb': drive maps and feedback terms in one firmware are not exported yet$"):
        export([cfg], tmp_path / "fw")
    assert list(tmp_path.iterdir()) == []


def test_pot_pin_must_not_be_a_servo_pin(tmp_path):
    from cpgjax.export import servos

    table = servos.plain_servos(("a", "b", "c"), (9, 10, 14))
    with pytest.raises(ExportError, match="pin A0 is pin 14, which servo 'c' uses"):
        export([_maps("a")], tmp_path / "fw", servos=table, drive_input="analog:A0")
    assert list(tmp_path.iterdir()) == []


def test_cli_bad_drive_input_is_one_line_and_writes_nothing(tmp_path):
    src = tmp_path / "drive.json"
    params.save(gaits.hexapod_gait("drive"), src)
    proc = subprocess.run([sys.executable, "-m", "cpgjax", "export", str(src), "--out", str(tmp_path / "bad"),
                           "--drive-input", "analog:B0"], cwd=ROOT, capture_output=True, text=True, check=False)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "--drive-input must be const, analog:A0 .. analog:A5 or serial, got 'analog:B0'" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["drive.json"]


@pytest.mark.parametrize("text, rng, match", [
    ("serial", "3,1", "--drive-range must be LO,HI"),
    ("serial", "1,nan", "--drive-range must be LO,HI"),
    ("analog:A2", "0,2,4", "--drive-range must be LO,HI"),
    (None, "0,2", "use it with --drive-input analog:A<k> or serial"),
    ("analog:A", None, "--drive-input must be"),
])
def test_bad_drive_input_values(text, rng, match):
    with pytest.raises(ExportError, match=match):
        drive_c.parse_input(text, rng)


def test_drive_range_given_at_export(tmp_path):
    out = tmp_path / "pot"
    export([gaits.hexapod_gait("drive")], out, drive_input=drive_c.parse_input("analog:A3", "0.5,3"))
    header = (out / "cpg_gaits.h").read_text()
    assert "#define CPG_DRIVE_LO 0.5f" in header and f"#define CPG_DRIVE_STEP {_c.float32(2.5 / 1023)}" in header
    assert "#define CPG_DRIVE_PIN A3" in header
    assert load_manifest(out)["drive"] == {"input": "analog:A3", "range": [0.5, 3.0], "input_max": 1023}
