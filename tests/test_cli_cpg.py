"""The CPG commands of the CLI: gait and simulate, and their errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from cpgjax import gaits, params
from cpgjax.cli import main


def test_gait_prints_a_params_file(capsys):
    assert main(["gait", "ccw", "--json"]) == 0
    config = params.loads(capsys.readouterr().out)
    np.testing.assert_array_equal(config.params.phi, gaits.hexapod_params("ccw").phi)
    # ccw mirrors cw (the seed's table repeats cw's biases by mistake).
    np.testing.assert_array_equal(config.params.phi, -gaits.hexapod_params("cw").phi)


def test_simulate_writes_csv_in_degrees_and_a_plot(tmp_path):
    csv, png = tmp_path / "run.csv", tmp_path / "run.png"
    assert main(["simulate", "--gait", "forward", "--seconds", "20", "--csv", str(csv), "--plot", str(png)]) == 0
    lines = csv.read_text().splitlines()
    assert lines[0] == "t,middle,left,right"
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert table.shape == (2001, 4)
    np.testing.assert_allclose(table[:, 0], np.arange(2001) * 0.01, atol=1e-9)
    # Amplitudes in degrees: the seed's 12 / 40 / 40 once settled.
    np.testing.assert_allclose(np.max(np.abs(table[-200:, 1:]), axis=0), [12, 40, 40], atol=0.5)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_simulate_from_a_params_file_with_switches_and_kicks(tmp_path, capsys):
    path = tmp_path / "fwd.json"
    params.save(gaits.hexapod_gait("forward"), path)
    argv = ["simulate", "--params", str(path), "--seconds", "30", "--switch", "12=cw", "--perturb", '12={"phi": [0, 0.1, 0.1]}']
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["seconds"] == pytest.approx(30.0) and set(out["final_theta_rad"]) == {"middle", "left", "right"}


def _exit_code(argv) -> int:
    """main's return value, or the code of the SystemExit that argparse raises."""
    try:
        return main(argv)
    except SystemExit as exit_:
        return exit_.code


@pytest.mark.parametrize(
    "argv,message",
    [
        (["simulate", "--gait", "trot", "--seconds", "1"], "unknown gait 'trot'"),
        (["simulate", "--gait", "forward", "--seconds", "nan"], "not a finite number"),
        (["simulate", "--gait", "forward", "--seconds", "0"], "must be > 0"),
        (["simulate", "--gait", "forward"], "--seconds"),
        (["simulate", "--gait", "forward", "--params", "x.json", "--seconds", "1"], "not allowed with"),
        (["simulate", "--gait", "forward", "--seconds", "1", "--csv", "out.txt"], "--csv must end with .csv"),
        (["simulate", "--gait", "forward", "--seconds", "1", "--switch", "abc"], "--switch must look like"),
        (["simulate", "--gait", "forward", "--seconds", "1", "--switch", "5=cw"], "after the end of the run"),
        (["simulate", "--gait", "forward", "--seconds", "1", "--perturb", '0={"q": [0,0,0]}'], "unknown state field 'q'"),
        (["gait", "trot"], "unknown gait 'trot'"),
        (["fly"], "invalid choice"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(argv, message, capsys):
    assert _exit_code(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_bad_params_file_exit_2_and_nothing_written(tmp_path):
    bad = tmp_path / "bad.json"
    data = params.to_dict(gaits.hexapod_gait("forward"))
    data["w"] = [[0, 0], [0, 0]]
    bad.write_text(json.dumps(data))
    csv = tmp_path / "out.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "cpgjax", "simulate", "--params", str(bad), "--seconds", "1", "--csv", str(csv)], check=False,
        capture_output=True, text=True,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"cpgjax simulate: error: {bad}: field 'w' must be 3x3, got 2x2"
    assert "Traceback" not in proc.stderr and not csv.exists()


def test_compilation_cache_location_is_configurable(monkeypatch, tmp_path):
    from cpgjax import cache

    monkeypatch.setenv("CPGJAX_CACHE_DIR", str(tmp_path / "c"))
    assert cache.cache_dir() == tmp_path / "c"
    monkeypatch.setenv("CPGJAX_CACHE_DIR", "off")
    assert cache.cache_dir() is None
    monkeypatch.delenv("CPGJAX_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache.cache_dir() == tmp_path / "cpgjax" / "jax"


def test_cpu_flags_are_added_once_and_a_users_setting_wins(monkeypatch):
    from cpgjax import cache

    monkeypatch.delenv("XLA_FLAGS", raising=False)
    assert cache.set_cpu_flags() == "--xla_cpu_use_fusion_emitters=false"
    monkeypatch.setenv("XLA_FLAGS", "--xla_force_host_platform_device_count=2")
    cache.set_cpu_flags()
    assert cache.set_cpu_flags() == "--xla_force_host_platform_device_count=2 --xla_cpu_use_fusion_emitters=false"
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_use_fusion_emitters=true")
    assert cache.set_cpu_flags() == "--xla_cpu_use_fusion_emitters=true"
