"""The adapter between job files and the MJX simulator, against a stand-in simulator with
the interface of ``cpgjax.sim`` (make_objective with ``physics_steps``, evaluate with
``outputs``), so that the wiring is tested without compiling MJX."""

from __future__ import annotations

import dataclasses
import sys
import types

import jax.numpy as jnp
import numpy as np
import pytest

import cpgjax
from cpgjax import jobs
from cpgjax.errors import InputError, JobError

from _jobs import TINY_JOB


class ModelError(InputError):
    pass


@dataclasses.dataclass(frozen=True)
class FakeRobot:
    name: str
    oscillators: tuple = ("middle", "left", "right")
    mjcf_exists: bool = True
    gaits: tuple = ()  # as cpgjax.robots.Robot: a job's start may name one

    def check_config(self, config):
        if tuple(config.joints) != self.oscillators:
            raise InputError(f"params joints {list(config.joints)} do not match robot '{self.name}'")

    def hidden(self, config):  # as cpgjax.robots.Robot: the oscillators after the robot's
        return tuple(config.joints[len(self.oscillators):])


def _fake_modules(calls):
    robots = types.ModuleType("cpgjax.robots")
    table = {"walker3": FakeRobot("walker3"), "ghost3": FakeRobot("ghost3", mjcf_exists=False)}

    def get_robot(name):
        if name not in table:
            raise InputError(f"unknown robot '{name}' (choose from {', '.join(table)})")
        return table[name]

    robots.get_robot = get_robot
    sim = types.ModuleType("cpgjax.sim")
    sim.DEFAULT_STARTS, sim.DEFAULT_WARMUP = 16, 5.0

    def make_objective(robot, seconds, objective="forward", n_starts=16, seed=0, *, init=None, T=0.01, warmup=5.0, **kw):
        if not robot.mjcf_exists:
            raise ModelError(f"model file '{robot.name}.xml' not found")
        if objective not in ("forward", "backward"):
            raise InputError(f"unknown objective '{objective}' (choose from forward, backward)")
        calls.append(dict(seconds=seconds, objective=objective, n_starts=n_starts, seed=seed, init=init, T=T, warmup=warmup))

        def f(p):  # "distance walked": best at omega = 7 rad/s
            return 0.1 - 0.01 * jnp.mean((p.omega - 7.0) ** 2)

        f.physics_steps = n_starts * int(round(seconds / T)) * 2
        f.plant = robot
        return f

    def check_differentiable(plant):  # the fake robot's model has iterations = 1
        del plant

    def evaluate(robot, config, seconds, seed=0, objective="forward", n_starts=16, warmup=5.0, pushes=(), return_outputs=False):
        value = 0.1 - 0.01 * float(np.mean((np.asarray(config.params.omega) - 7.0) ** 2))
        n = int(round(seconds / config.T)) + 1
        x = np.linspace(0, value, n)
        pos = np.stack([x, 0.01 * np.sin(x * 50), np.zeros(n)], axis=1)[None].repeat(n_starts, 0)
        return {"objective": value, "forward_m": value, "fell": False, "outputs": types.SimpleNamespace(pos=pos)}

    sim.make_objective, sim.evaluate, sim.check_differentiable = make_objective, evaluate, check_differentiable
    return robots, sim


@pytest.fixture
def fake_sim(monkeypatch):
    calls = []
    robots, sim = _fake_modules(calls)
    for name, mod in (("robots", robots), ("sim", sim)):
        monkeypatch.setitem(sys.modules, f"cpgjax.{name}", mod)
        monkeypatch.setattr(cpgjax, name, mod, raising=False)
    return calls


def _job(tmp_path, robot="walker3", objective="forward", options="n_starts = 3\nwarmup = 1.0"):
    text = TINY_JOB.format(objective=objective, method="cmaes", population=4, iterations=3, checkpoint_every=1)
    text = text.replace('robot = "cpg"', f'robot = "{robot}"').replace("target_omega = 9.0", options)
    path = tmp_path / "walk.toml"
    path.write_text(text)
    return path


def test_job_runs_through_the_simulator_adapter(tmp_path, fake_sim):
    path = _job(tmp_path)
    outcome = jobs.run_job(jobs.load(path), tmp_path / "run")
    (call,) = fake_sim
    assert call["seconds"] == 0.5 and call["n_starts"] == 3 and call["warmup"] == 1.0 and call["seed"] == 3
    np.testing.assert_allclose(call["init"].phi, cpgjax.gaits.locked_phases("forward"))  # the start gait's state
    assert outcome.summary["steps_per_eval"] == 3 * 50 * 2
    assert outcome.sim_steps == 3 * 4 * 3 * 50 * 2
    assert outcome.best_value > outcome.start_value  # start omega is 2 pi, 7 is better
    assert outcome.summary["best_metrics"]["forward_m"] == pytest.approx(outcome.summary["best_value"], rel=1e-4)
    assert (tmp_path / "run" / "trajectory.png").stat().st_size > 0


@pytest.mark.parametrize(
    "robot, objective, options, key",
    [
        ("quadruped", "forward", "", "robot"),
        ("ghost3", "forward", "", "robot"),  # the robot's model file is missing
        ("walker3", "swim", "", "objective"),
        ("walker3", "forward", "n_startz = 3", "options.n_startz"),
        ("walker3", "forward", 'n_starts = "3"', "options.n_starts"),
    ],
)
def test_simulator_errors_name_the_job_key(tmp_path, fake_sim, robot, objective, options, key):
    path = _job(tmp_path, robot, objective, options)
    with pytest.raises(JobError) as err:
        jobs.build(jobs.load(path))
    assert str(path) in str(err.value) and f"'{key}'" in str(err.value)
