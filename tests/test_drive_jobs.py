"""Jobs over several drive levels ([[levels]], [transition]) on the CPG alone: each term
runs at its own drive with its own options, the transition scores only what follows its
ramp, and bad level tables get one-line errors naming the key."""

from __future__ import annotations

import json

import jax.numpy as jnp
import numpy as np
import pytest

from cpgjax import drive, gaits, jobs, network, params
from cpgjax.cli import main
from cpgjax.errors import JobError
from cpgjax.optim import objective as objectives

HEAD = """
robot = "cpg"
start = "start.json"
horizon = 0.5
method = "gradient"
population = 2
[budget]
iterations = {iterations}
[gradient]
learning_rate = 0.05
[[vary]]
param = "omega"
tied = true
bounds = [2.0, 15.0]
[[vary]]
param = "omega_hi"
tied = true
bounds = [2.0, 15.0]
"""
# d = 0 is the maps' d_lo (omega holds), d = 1 their d_hi (omega_hi holds).
LEVELS = """
[[levels]]
drive = 0.0
objective = "quadratic"
options = { target_omega = 4.0 }
[[levels]]
drive = 1.0
objective = "quadratic"
weight = 2.0
options = { target_omega = 9.0 }
"""


def _write(tmp_path, text: str, start=None):
    params.save(start or drive.with_constant_maps(gaits.hexapod_gait("forward"), 0.5), tmp_path / "start.json")
    path = tmp_path / "job.toml"
    path.write_text(text)
    return path


def test_each_level_runs_at_its_drive_with_its_options(tmp_path):
    """Two quadratic terms, one per drive level, with their own target frequencies: the
    search sets omega (d = 0) and omega_hi (d = 1) to each level's target."""
    job = jobs.load(_write(tmp_path, HEAD.format(iterations=60) + LEVELS))
    assert [t.label for t in job.terms] == ["d=0 quadratic", "d=1 quadratic"] and job.objective == "d=0 quadratic + d=1 quadratic"
    outcome = jobs.run_job(job, tmp_path / "run", plots=False)
    best = params.load(tmp_path / "run" / "best.json")
    np.testing.assert_allclose(best.params.omega, 4.0, atol=0.1)
    np.testing.assert_allclose(best.params.drive.omega_hi, 9.0, atol=0.1)
    m = outcome.summary["best_metrics"]
    assert m["value"] == pytest.approx(m["d=0 quadratic.value"] + 2.0 * m["d=1 quadratic.value"], rel=1e-6)


def test_transition_scores_what_follows_the_ramp():
    """The transition term is the track objective under the ramp's per-step drive, over
    the steps after the ramp only: recomputed here from network.simulate."""
    cfg = drive.with_constant_maps(gaits.hexapod_gait("forward"), 0.0)
    cfg = cfg.replace(params=cfg.params._replace(drive=cfg.params.drive._replace(omega_hi=np.full(3, 3 * np.pi))))
    ramp = drive.parse("0=0,0.5=1")
    term = objectives.Term("ramp", 1.0, "track", 1.5, ramp, 0.5, {})  # target: forward at 1.5 Hz = omega_hi
    obj = objectives.build_terms("cpg", [term], cfg)
    assert obj.steps_per_eval == 150
    value = float(obj.fn(cfg.params))
    theta = network.simulate(cfg, 1.5, drive=ramp).theta
    ref = network.simulate(gaits.hexapod_gait("forward", omega=3 * np.pi).replace(init=cfg.init), 1.5).theta
    assert value == pytest.approx(-np.mean((theta[50:] - ref[50:]) ** 2), rel=1e-4)
    whole = float(objectives.build_terms("cpg", [term._replace(score_from=0.0)], cfg).fn(cfg.params))
    assert whole == pytest.approx(-np.mean((theta - ref) ** 2), rel=1e-4) and abs(whole - value) > 1e-4


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.replace("[[levels]]\ndrive = 0.0\n", "[[levels]]\n", 1), r"missing key 'levels\[0\].drive'"),
        (lambda t: t.replace("drive = 1.0", "drive = 0.0"), r"key 'levels\[1\].drive' = 0 is listed twice"),
        (lambda t: t.replace("weight = 2.0", "weight = 0.0"), r"key 'levels\[1\].weight' must be > 0"),
        (lambda t: t.replace("weight = 2.0", 'weight = "2"'), r"key 'levels\[1\].weight' must be a number"),
        (lambda t: t.replace('objective = "quadratic"\noptions = { target_omega = 4.0 }', ""), r"missing key 'levels\[0\].objective'"),
        (lambda t: t.replace("weight = 2.0", "speed = 2.0"), r"unknown key 'levels\[1\].speed'"),
        (lambda t: t.replace("drive = 1.0", "drive = 1e9"), r"key 'levels\[1\].drive' = 1e\+09 is beyond"),
        (lambda t: t + "[transition]\nfrom = 0.0\nto = 1.0\n", r"missing key 'transition.ramp'"),
        (lambda t: t + "[transition]\nfrom = 1.0\nto = 1.0\nramp = 1.0\n", r"'from' and 'to' are both 1"),
        (lambda t: t + "[transition]\nramp = -1.0\n", r"key 'transition.ramp' must be > 0"),
        (lambda t: t + "[transition]\nramp = 1.0\nwait = 1.0\n", r"unknown key 'transition.wait'"),
        (lambda t: 'objective = "quadratic"\n' + t.split("[[levels]]")[0] + "[transition]\nramp = 1.0\n", r"key 'transition' needs \[\[levels\]\]"),
        (lambda t: t.replace("[[levels]]", "[[levelz]]"), r"unknown key 'levelz'"),
    ],
)
def test_bad_level_tables_name_the_key(tmp_path, capsys, edit, message):
    path = _write(tmp_path, edit(HEAD.format(iterations=1) + LEVELS))
    with pytest.raises(JobError, match=message):
        jobs.build(jobs.load(path))
    assert main(["optimize", str(path), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and str(path) in err
    assert not (tmp_path / "run").exists()


def test_levels_need_a_start_with_drive_maps(tmp_path):
    text = (HEAD.format(iterations=1) + LEVELS).replace('start = "start.json"', 'start = "forward"')
    text = text.split("[[vary]]")[0] + '[[vary]]\nparam = "omega"\ntied = true\nbounds = [2.0, 15.0]\n' + LEVELS
    with pytest.raises(JobError, match=r"key 'levels' needs a start with drive maps, but 'forward' has none"):
        jobs.build(jobs.load(_write(tmp_path, text)))


def test_the_drive_gait_is_built_in(capsys):
    assert main(["gait", "drive", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["format"] == "cpgjax.params/2" and data["joints"] == ["middle", "left", "right", "q"]
    cfg = gaits.hexapod_gait("drive")
    assert cfg.params.drive is not None and not drive.is_constant(cfg.params)
    assert "drive" in gaits.BUILTIN and "drive" not in gaits.GAITS  # GAITS stays the seed's table
    # the robot's couplings do not change with the drive; q's amplitude does
    lo, hi = drive.at(cfg.params, 1.0), drive.at(cfg.params, 3.0)
    assert float(lo.R[3]) > 0.5 and float(hi.R[3]) == 0.0
    np.testing.assert_array_equal(np.asarray(lo.R[:3]), np.asarray(hi.R[:3]))
    assert jnp.all(jnp.isfinite(lo.omega))
