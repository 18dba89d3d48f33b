"""Run files and `cpgjax plot`."""

from __future__ import annotations

import numpy as np
import pytest

from cpgjax import gaits, network, runs
from cpgjax.cli import main
from cpgjax.errors import InputError


def _run(with_physics: bool) -> runs.Run:
    traj = network.simulate(gaits.hexapod_gait("forward"), 4.0)
    run = runs.from_trajectory(gaits.HEXAPOD_JOINTS, traj, "forward")
    if not with_physics:
        return run
    n = len(run.t)
    contact = np.stack([np.sin(2 * np.pi * run.t + k) > 0 for k in range(4)], axis=1)
    return runs.Run(run.joints, run.t, run.theta, run.phase, ("lf", "lb", "rf", "rb"), contact, np.c_[np.linspace(0, 0.1, n), np.zeros(n)], "forward")


@pytest.mark.parametrize("with_physics", [False, True])
def test_round_trip_and_plot(tmp_path, with_physics):
    run = _run(with_physics)
    path = tmp_path / "r.npz"
    runs.save(run, path)
    back = runs.load(path)
    np.testing.assert_array_equal(back.theta, run.theta)
    assert back.joints == run.joints and back.feet == run.feet and back.name == "forward"
    if with_physics:
        np.testing.assert_array_equal(back.contact, run.contact)
    out = tmp_path / "r.png"
    assert main(["plot", str(path), "--out", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_bad_run_file_is_named(tmp_path):
    bad = tmp_path / "x.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="x.npz: not a cpgjax run file"):
        runs.load(bad)
    np.savez(tmp_path / "y.npz", format=np.array("other/1"))
    with pytest.raises(InputError, match="format must be"):
        runs.load(tmp_path / "y.npz")


def test_plot_cli_errors(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "missing.npz"), "--out", str(tmp_path / "a.png")]) == 2
    assert "missing.npz: not a cpgjax run file" in capsys.readouterr().err
    assert main(["plot", str(tmp_path / "missing.npz"), "--out", str(tmp_path / "a.jpg")]) == 2
    assert not (tmp_path / "a.png").exists()
