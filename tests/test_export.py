"""Firmware export: the generated C against the JAX core on the host, with avr-gcc
and in simavr (scripts/test installs the toolchain; nothing here skips)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from cpgjax import gaits, networks, params
from cpgjax.errors import ExportError, InputError
from cpgjax.export import Servo, export, load_manifest
from cpgjax.export.check import firmware_check

from conftest import ROOT

HOST_CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off"]


def _cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "cpgjax", *args], check=False, cwd=cwd, capture_output=True, text=True)


@pytest.fixture(scope="module")
def hexapod_check(tmp_path_factory):
    """All five seed gaits in one float export, checked once for the module."""
    out = tmp_path_factory.mktemp("fw") / "hexapod"
    export([gaits.hexapod_gait(g) for g in gaits.GAITS], out)
    return out, firmware_check(out, traces=True)


@pytest.fixture(scope="module")
def salamander_check(tmp_path_factory):
    out = tmp_path_factory.mktemp("fw") / "salamander"
    export([networks.salamander(2.0), networks.salamander(4.0)], out, fixed_point=True)
    return out, firmware_check(out)


def test_float_hexapod_meets_targets(hexapod_check):
    _, r = hexapod_check
    assert r["n"] == 3 and r["n_gaits"] == 5 and r["steps"] == 1000
    assert r["host_max_err_rad"] < 1e-4
    assert r["avr_max_err_rad"] < 1e-4
    # Float rounding differs only in the last bits between gcc and avr-gcc's libm.
    assert r["host_avr_max_diff_rad"] < 1e-6
    assert r["avr_cycles_per_step"] < 25_000
    assert r["flash_bytes"] < 8 * 1024
    assert r["ram_bytes"] + r["stack_bytes_cpg_step"] < 512


def test_traces_are_what_the_figures_summarise(hexapod_check):
    _, r = hexapod_check
    tr = r["traces"]  # numpy arrays, for figures (notebooks/04_export)
    assert len(tr["reference"]) == len(tr["host"]) == len(tr["avr"]) == len(r["runs"]) == 6  # 5 gaits + the switch run
    assert tr["host"][0].shape == tr["reference"][0].shape == (1001, 3)
    assert tr["avr_cycles"][0].shape == (1000,)
    assert max(np.abs(h - ref).max() for h, ref in zip(tr["host"], tr["reference"])) == r["host_max_err_rad"]
    assert max(np.abs(a - ref).max() for a, ref in zip(tr["avr"], tr["reference"])) == r["avr_max_err_rad"]
    assert max(c.max() for c in tr["avr_cycles"]) == r["avr_cycles_per_step"]


def test_sketch_builds_against_debian_arduino_core(hexapod_check):
    _, r = hexapod_check
    assert "sketch" not in r, r.get("sketch")  # built, not "not built: ..."
    assert 0 < r["sketch_flash_bytes"] < 28_672  # the BT board's flash for sketches
    assert 0 < r["sketch_ram_bytes"] < 1024


def test_sketch_drives_the_servos_in_simavr(hexapod_check):
    """The built sketch, run in simavr for 3 s: three servo pulses every 20 ms whose
    widths follow the JAX rollout through the header's mapping, each at the CPG step
    it shows. The driver waits for each edge's Timer1 tick, so another interrupt
    (Timer0's millis) no longer moves an edge: within half a microsecond."""
    _, r = hexapod_check
    assert r["sketch_pulses"] >= 3 * 145
    assert 19.9 < r["sketch_frame_ms_min"] <= r["sketch_frame_ms_max"] < 20.1
    assert r["sketch_servo_max_err_us"] < 0.5
    lo, hi = r["sketch_pulse_us_range"]
    assert lo < 1300 and hi > 1700  # the legs swing: r ramps up to 40 degrees


def test_float_phases_stay_wrapped_and_accurate_for_an_hour(hexapod_check, tmp_path, x64):
    """One hour of 10 ms steps on the host. Phases stay in [-pi, pi) and keep the
    gait's locked differences to 1e-5 rad; unwrapped float phases (~2.3e4 rad) would
    only resolve 2e-3 rad and give -1.5625 for -pi/2. The common phase drifts (float32
    rounding of each step, ~3e-7 relative), which moves theta by under 5e-3 rad."""
    from cpgjax import network

    out, _ = hexapod_check
    steps = 360_000
    src = tmp_path / "hour.c"
    src.write_text(
        '#include "cpg.h"\n#include <math.h>\n#include <stdio.h>\n'
        "int main(void) { cpg_t c; long k; int i; float m = 0.0f; cpg_init(&c, 0);\n"
        f"  for (k = 0; k < {steps}L; k++) {{ cpg_step(&c); for (i = 0; i < CPG_N; i++) if (fabsf(c.phi[i]) > m) m = fabsf(c.phi[i]); }}\n"
        '  printf("%.9g %.9g %.9g %.9g %.9g %.9g %.9g\\n", (double)m, (double)c.phi[0], (double)c.phi[1], (double)c.phi[2],'
        " (double)c.theta[0], (double)c.theta[1], (double)c.theta[2]); return 0; }\n"
    )
    exe = tmp_path / "hour"
    subprocess.run(["gcc", *HOST_CFLAGS, "-O2", "-I", str(out), str(src), str(out / "cpg.c"), "-lm", "-o", str(exe)], check=True)
    values = list(map(float, subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()))
    max_phi, phi, theta = values[0], np.array(values[1:4]), np.array(values[4:7])
    assert max_phi <= math.pi + 1e-6
    wrap = lambda a: (a + math.pi) % (2 * math.pi) - math.pi  # noqa: E731
    # forward: left lags the middle by pi/2, right leads it by pi/2
    assert abs(wrap(phi[1] - phi[0]) + math.pi / 2) < 1e-5
    assert abs(wrap(phi[2] - phi[0]) - math.pi / 2) < 1e-5
    fwd = gaits.hexapod_gait("forward")
    ref = np.asarray(network.rollout(fwd.params, fwd.init, fwd.T, steps).theta[-1])
    assert np.max(np.abs(theta - ref)) < 5e-3


def test_float_gait_switch_matches_python_schedule(hexapod_check):
    _, r = hexapod_check
    switch = [k for k, run in enumerate(r["runs"]) if run["kind"] == "switch"]
    assert len(switch) == 1 and r["runs"][switch[0]]["gaits"] == list(gaits.GAITS)
    assert r["avr_max_err_rad_per_run"][switch[0]] < 1e-4
    assert r["host_max_err_rad_per_run"][switch[0]] < 1e-4


def test_fixed_point_salamander(salamander_check):
    _, r = salamander_check
    assert r["n"] == 20 and r["mode"] == "fixed"
    assert r["host_max_err_rad"] < 3e-3
    assert r["avr_max_err_rad"] < 3e-3
    # Integer arithmetic: the host and the AVR give the same bits.
    assert r["host_avr_max_diff_rad"] == 0.0
    assert r["fits_budget"]
    assert r["avr_cycles_per_step"] < 40_000


def test_switch_converges_smoothly(x64):
    """After an abrupt gait switch theta stays continuous: r, x are critically damped
    and phases move at a bounded rate (the seed's smooth transitions)."""
    from cpgjax import network

    fwd = gaits.hexapod_gait("forward")
    traj = network.simulate(fwd, 6.0, [network.Switch(3.0, gaits.hexapod_params("backward"))])
    step = np.abs(np.diff(traj.theta, axis=0))
    bound = fwd.T * (np.max(np.abs(fwd.params.omega)) + 2.0) * np.max(fwd.params.R) + 1e-6
    assert step.max() < bound


def test_header_compiles_alone_and_declares_everything(hexapod_check, tmp_path):
    out, _ = hexapod_check
    header = (out / "cpg_gaits.h").read_text()
    assert header.startswith("/* GENERATED by cpgjax")
    assert "#ifndef CPGJAX_CPG_GAITS_H" in header and "#define CPG_FORMAT_VERSION 2" in header
    manifest = load_manifest(out)
    assert f'#define CPG_PARAMS_SHA256 "{manifest["sha256"]}"' in header
    assert "#define CPG_N 3" in header and "#define CPG_N_GAITS 5" in header
    assert "CPG_GAIT_COUNTERPHASE = 4" in header and "CPG_JOINT_RIGHT = 2" in header
    src = tmp_path / "use.c"
    src.write_text('#define CPG_GAITS_DATA\n#include "cpg_gaits.h"\nint main(void) { return (int)cpg_gaits[0].a_r - 2; }\n')
    subprocess.run(["gcc", *HOST_CFLAGS, "-I", str(out), str(src), "-o", str(tmp_path / "use")], check=True)
    assert subprocess.run([str(tmp_path / "use")], check=False).returncode == 0


def test_avr_tables_are_in_flash(hexapod_check, tmp_path):
    """The gait tables must not be copied to SRAM (.data) on AVR."""
    out, _ = hexapod_check
    obj = tmp_path / "cpg.o"
    subprocess.run(["avr-gcc", "-mmcu=atmega328p", "-Os", "-std=gnu99", "-c", "-I", str(out), str(out / "cpg.c"), "-o", str(obj)], check=True)
    sections = subprocess.run(["avr-objdump", "-t", str(obj)], capture_output=True, text=True, check=True).stdout
    for sym in ("cpg_gaits", "cpg_inits"):
        line = next(ln for ln in sections.splitlines() if ln.endswith(" " + sym))
        assert ".progmem" in line, line


def test_fixed_tables_are_in_flash(salamander_check, tmp_path):
    out, _ = salamander_check
    obj = tmp_path / "cpg.o"
    subprocess.run(["avr-gcc", "-mmcu=atmega328p", "-Os", "-std=gnu99", "-c", "-I", str(out), str(out / "cpg.c"), "-o", str(obj)], check=True)
    table = subprocess.run(["avr-objdump", "-t", str(obj)], capture_output=True, text=True, check=True).stdout
    for sym in ("cpg_gaits", "cpg_inits", "cpg_edges", "cpg_sin_q15"):
        line = next(ln for ln in table.splitlines() if ln.endswith(" " + sym))
        assert ".progmem" in line, line


def test_exporter_does_not_import_mujoco(tmp_path):
    code = (
        "import sys\n"
        "from cpgjax import gaits\n"
        "from cpgjax.export import export\n"
        f"export([gaits.hexapod_gait('forward')], {str(tmp_path / 'fw')!r})\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('mujoco', 'mujoco_mjx')))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"


def test_awkward_values_give_a_header_that_compiles(tmp_path):
    cfg = gaits.hexapod_gait("forward")
    odd = cfg.with_params(
        omega=np.array([30.0, 1e-30, -2.5e-7]),
        w=np.array([[0.0, -0.0, 1e3], [3.0, 0.0, 1e-38], [0.5, 2.0, 0.0]]),
        phi=np.array([[0.0, 1e-45, -math.pi], [math.pi, 0.0, 7.0], [100.0, -100.0, 0.0]]),
    ).replace(name="odd")
    for fixed_point in (False, True):
        out = tmp_path / f"odd{int(fixed_point)}"
        try:
            export([odd], out, fixed_point=fixed_point)
        except ExportError:
            assert not out.exists()
            continue
        subprocess.run(["gcc", *HOST_CFLAGS, "-c", "-I", str(out), str(out / "cpg.c"), "-o", str(tmp_path / "x.o")], check=True)
        subprocess.run(["avr-gcc", "-mmcu=atmega328p", "-Os", "-Wall", "-Wextra", "-Werror", "-c", "-I", str(out),
                        str(out / "cpg.c"), "-o", str(tmp_path / "y.o")], check=True)


def test_fixed_point_refuses_huge_weights(tmp_path):
    # w = 1e3 (the most a params file may hold) at T = 0.01 advances a phase by far more than half a turn per step.
    cfg = gaits.hexapod_gait("forward")
    big = cfg.with_params(w=np.array([[0.0, 0.0, 1e3], [0.5, 0.0, 0.0], [0.5, 0.0, 0.0]]))
    with pytest.raises(ExportError, match="advance"):
        export([big], tmp_path / "big", fixed_point=True)
    assert not (tmp_path / "big").exists()


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(name="2fast"), "not a valid C identifier"),
        (dict(name="walk-fast"), "not a valid C identifier"),
        (dict(joints=("middle", "left", "right side")), "joint name"),
    ],
)
def test_bad_names_write_nothing(tmp_path, change, match):
    cfg = gaits.hexapod_gait("forward").replace(**change)
    out = tmp_path / "fw"
    with pytest.raises(ExportError, match=match):
        export([cfg], out)
    assert list(tmp_path.iterdir()) == []


def test_non_finite_and_mismatched_inputs(tmp_path):
    fwd = gaits.hexapod_gait("forward")
    bad = fwd.replace(params=fwd.params._replace(omega=np.array([np.nan, 1.0, 1.0])))
    with pytest.raises(InputError, match="non-finite"):
        export([bad], tmp_path / "a")
    with pytest.raises(ExportError, match="same C name"):
        export([fwd, fwd.replace(name="FORWARD")], tmp_path / "b")
    other_T = gaits.hexapod_gait("cw", T=0.02)
    with pytest.raises(ExportError, match="T = 0.02"):
        export([fwd, other_T], tmp_path / "c")
    assert list(tmp_path.iterdir()) == []


def test_network_too_big_for_float(tmp_path):
    with pytest.raises(ExportError, match="try --fixed-point"):
        export([networks.salamander(2.0)], tmp_path / "sal")
    assert list(tmp_path.iterdir()) == []


def test_network_too_slow_even_in_fixed_point(tmp_path):
    sal = networks.salamander(2.0)
    full = sal.with_params(w=np.full((20, 20), 1.0) - np.eye(20)).replace(name="full")
    with pytest.raises(ExportError, match="380 couplings needs about .* cycles per update in fixed mode"):
        export([full], tmp_path / "full", fixed_point=True)
    assert list(tmp_path.iterdir()) == []


def test_too_many_gaits_for_flash(tmp_path):
    fwd = gaits.hexapod_gait("forward")
    many = [fwd.replace(name=f"g{k}") for k in range(200)]
    with pytest.raises(ExportError, match="B of tables in flash"):
        export(many, tmp_path / "many")
    assert list(tmp_path.iterdir()) == []


def test_network_too_big_for_ram(tmp_path):
    n = 40
    z = np.zeros(n)
    cfg = params.validate(params.CPGConfig(
        tuple(f"j{k}" for k in range(n)),
        params.CPGParams(omega=np.ones(n), w=np.zeros((n, n)), phi=np.zeros((n, n)), R=z, X=z, a_r=2.0, a_x=2.0),
        params.zero_state(n), 0.01, name="big"))
    with pytest.raises(ExportError, match="SRAM"):
        export([cfg], tmp_path / "big", fixed_point=True)
    assert list(tmp_path.iterdir()) == []


def test_refuses_to_overwrite_a_foreign_folder_and_replaces_an_export(tmp_path):
    out = tmp_path / "fw"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(ExportError, match="refusing"):
        export([gaits.hexapod_gait("forward")], out)
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    fresh = tmp_path / "fw2"
    export([gaits.hexapod_gait("forward")], fresh)
    first = (fresh / "cpg_gaits.h").read_text()
    export([gaits.hexapod_gait("cw")], fresh)
    assert (fresh / "cpg_gaits.h").read_text() != first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fw", "fw2"]  # no temp folders left


def test_servo_mapping_in_header_and_code(tmp_path):
    out = tmp_path / "fw"
    table = [Servo("a", 0, 3), Servo("b", 1, 5, sign=-1.0, offset=0.1, lo=-0.4, hi=0.3, direction=-1, center_us=1400),
             Servo("c", 2, 6, lo=-1.2, hi=1.2, center_us=1600)]
    export([gaits.hexapod_gait("forward")], out, servos=table)
    header = (out / "cpg_gaits.h").read_text()
    assert "#define CPG_SERVO_PINS { 3, 5, 6 }" in header and "CPG_SERVO_B = 1" in header
    assert "{ 1, -1, -1, 1400, 544, 2400, 0.1f, -0.4f, 0.3f, 636.61975f }" in header
    with pytest.raises(ExportError, match="serial"):
        export([gaits.hexapod_gait("forward")], tmp_path / "fw3", servos=[Servo("a", 0, 0)])
    # servo b at theta_1 = 0.5 and -0.1 rad: q = clip(-theta + 0.1, -0.4, 0.3) = -0.4 (at the
    # clamp) and 0.2; direction -1: pulse = 1400 - q * 2000 / pi
    src = tmp_path / "servo.c"
    src.write_text('#include "cpg.h"\n#include <stdio.h>\nint main(void) { cpg_t c; cpg_init(&c, 0); c.theta[1] = 0.5f;'
                   ' printf("%u ", cpg_servo_us(&c, 1)); c.theta[1] = -0.1f; printf("%u\\n", cpg_servo_us(&c, 1)); return 0; }\n')
    subprocess.run(["gcc", *HOST_CFLAGS, "-I", str(out), str(src), str(out / "cpg.c"), "-lm", "-o", str(tmp_path / "s")], check=True)
    us = [int(v) for v in subprocess.run([str(tmp_path / "s")], capture_output=True, text=True, check=True).stdout.split()]
    assert us == [round(1400 + 0.4 * 2000 / math.pi), round(1400 - 0.2 * 2000 / math.pi)]


def test_cli_export_and_check(tmp_path):
    fwd = tmp_path / "forward.json"
    params.save(gaits.hexapod_gait("forward"), fwd)
    out = tmp_path / "robot"
    proc = _cli("export", str(fwd), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["mode"] == "float"
    assert (out / "robot.ino").is_file()
    proc = _cli("firmware-check", str(out), "--json", "--steps", "200")
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)
    for key in ("host_max_err_rad", "avr_max_err_rad", "avr_cycles_per_step", "flash_bytes", "ram_bytes"):
        assert key in r
    assert r["avr_max_err_rad"] < 1e-4


def test_cli_names_job_results_as_c_identifiers(tmp_path):
    # A job's best.json is named after the job ('hexapod-forward'): hyphens become '_'.
    best = tmp_path / "best.json"
    params.save(gaits.hexapod_gait("forward").replace(name="hexapod-forward"), best)
    cw = tmp_path / "cw.json"
    params.save(gaits.hexapod_gait("cw"), cw)
    proc = _cli("export", str(best), str(cw), "--out", str(tmp_path / "fw"))
    assert proc.returncode == 0, proc.stderr
    header = (tmp_path / "fw" / "cpg_gaits.h").read_text()
    assert "CPG_GAIT_HEXAPOD_FORWARD" in header and "CPG_GAIT_CW" in header
    proc = _cli("export", str(best), str(cw), "--out", str(tmp_path / "fw2"), "--names", "tuned", "turn")
    assert proc.returncode == 0, proc.stderr
    assert "CPG_GAIT_TUNED" in (tmp_path / "fw2" / "cpg_gaits.h").read_text()


def test_cli_errors_are_one_line_and_write_nothing(tmp_path):
    bad = tmp_path / "2walk.json"
    cfg = gaits.hexapod_gait("forward").replace(name=None)
    params.save(cfg, bad)
    proc = _cli("export", str(bad), "--out", str(tmp_path / "fw"))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "'2walk' is not a valid C identifier" in proc.stderr
    assert not (tmp_path / "fw").exists()
    proc = _cli("export", str(bad), "--out", str(tmp_path / "fw"), "--names", "a", "b")
    assert proc.returncode == 2 and "--names gives 2 names for 1 params files" in proc.stderr
    assert not (tmp_path / "fw").exists()
    proc = _cli("firmware-check", str(tmp_path))
    assert proc.returncode == 2 and "cpgjax export" in proc.stderr
