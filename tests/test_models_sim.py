"""Every oscillator model in the robot simulation and in jobs: the MJX rollout takes any
model (traced for one without a phase, compiled for Hopf), jobs vary a model's own
params, what a model cannot do is refused in one line, the tuned Hopf gait walks the
hexapod forward, and Hopf runs as exported firmware."""

from __future__ import annotations

import json
import re
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from cpgjax import gaits, jobs, network, robots, sim
from cpgjax import params as pfile
from cpgjax.errors import InputError, JobError
from cpgjax.oscillators import MODELS, hopf, leaky, matsuoka, rulkov

ROOT = Path(__file__).resolve().parents[1]
HOPF_GAIT = ROOT / "optimize" / "hexapod-forward-hopf.json"
HEX = robots.get_robot("hexapod3")
JOINTS = gaits.HEXAPOD_JOINTS


def _hexapod_config(model: str) -> pfile.CPGConfig:
    """A 3-unit network of each model on the hexapod's joints (outputs of a few tenths of a rad)."""
    z, o, zz = np.zeros(3), np.ones(3), np.zeros((3, 3))
    if model in ("phase", "hopf"):
        return gaits.hexapod_gait("forward", model=model)
    if model == "kuramoto":
        g = gaits.hexapod_params("forward")
        p, s = MODELS["kuramoto"].Params(omega=g.omega, w=g.w, phi=g.phi), MODELS["kuramoto"].State(phi=gaits.locked_phases("forward"))
    elif model == "matsuoka":
        p = matsuoka.Params(tau=o * 0.1, tau_a=o * 0.5, beta=o * 2.5, w_inh=o * 2.0, s=o * 0.3, c=zz)
        s = matsuoka.State(u1=np.array([0.1, 0.02, 0.05]), u2=z, v1=z, v2=z)  # off the symmetric rest state
    elif model == "leaky":
        p = leaky.Params(tau=o * 0.05, tau_a=o * 0.5, b=o * 2.5, I=o, theta=z, k=o * 0.1, w=-2.0 * (1 - np.eye(3)), gate=np.ones((3, 3)))
        s = leaky.State(v=np.array([0.3, -0.3, 0.0]), a=z)
    else:
        p = rulkov.Params(alpha=o * 4.1, mu=o * 1e-3, sigma=o * -1.5, beta_e=np.float64(0.1), sigma_e=np.float64(0.1),
                          g=zz, x_rp=np.full((3, 3), -1.8), x_th=np.float64(0.0))
        s = rulkov.State(x=np.array([-1.0, 0.5, 0.0]), y=o * -3.0)
    return pfile.validate(pfile.CPGConfig(JOINTS, p, s, 0.01, model=model))


# --------------------------------------------------------------------------- the rollout, traced


# The model-specific parts of the rollout are network.step, output, phase and shift
# (tested per model in test_models.py and below); tracing the physics costs seconds
# per model here, so the MJX objective is traced for a neuron ODE without a phase and
# compiled for Hopf (the walk below). Hopf's gradient is what
# optimize/hexapod-forward-hopf.toml (method gradient) ran on.
def test_a_model_without_a_phase_traces_through_the_mjx_objective():
    config = _hexapod_config("matsuoka")
    f = sim.make_objective(HEX, 0.01, n_starts=1, init=config.init, warmup=0.1)
    params = jax.tree.map(lambda a: jnp.asarray(a, jnp.float32), config.params)
    assert jax.eval_shape(f, params).shape == ()


def test_hopf_shift_rotates_onto_the_start_phase_keeping_radii_and_lags():
    config = gaits.hexapod_gait("forward", model="hopf")
    state = jax.tree.map(jnp.asarray, config.init._replace(x=config.init.x * 3.0))
    moved = network.shift(state, 1.0)
    ph, ph0 = np.asarray(network.phase(moved)), np.asarray(network.phase(state))
    assert abs(ph[0] - 1.0) < 1e-6

    def lag(p):
        return np.mod(p - p[0] + np.pi, 2 * np.pi) - np.pi

    assert np.allclose(lag(ph), lag(ph0), atol=1e-6)
    assert np.allclose(np.hypot(moved.x, moved.y), np.hypot(state.x, state.y), rtol=1e-6)
    # A model without a phase has none to shift: NaN phases, the state unchanged.
    m = _hexapod_config("matsuoka").init
    assert np.all(np.isnan(network.phase(m))) and network.shift(m, 1.0) is m


def test_params_and_state_of_two_models_are_refused_by_name():
    h, p = gaits.hexapod_gait("forward", model="hopf"), gaits.hexapod_gait("forward")
    with pytest.raises(InputError, match="the state is of model 'phase', the params of model 'hopf'"):
        network.step(h.params, p.init, 0.01)


def test_several_starts_need_a_phase_variable():
    config = _hexapod_config("matsuoka")
    with pytest.raises(InputError, match=re.escape("model 'matsuoka' has no phase variable to spread 4 starts over the cycle: use one start")):
        sim.evaluate(HEX, config, 0.05, n_starts=4)
    network.check_starts("hopf", 4)  # phase models take any number


def test_a_built_in_gait_exists_as_hopf_only_where_it_converts():
    h = gaits.hexapod_gait("forward", model="hopf")
    p = gaits.hexapod_params("forward")
    assert h.model == "hopf" and np.allclose(np.sqrt(h.params.mu), p.R) and np.array_equal(h.params.phi, p.phi)
    with pytest.raises(InputError, match="built-in gaits exist for models phase, hopf, not 'leaky'"):
        gaits.hexapod_gait("forward", model="leaky")


# --------------------------------------------------------------------------- jobs


HOPF_JOB = """
robot = "cpg"
model = "hopf"
objective = "track"
start = "forward"
horizon = 0.5
method = "cmaes"
population = 2
seed = 1

[options]
target_omega = 9.0

[budget]
iterations = 2

[[vary]]
param = "omega"
tied = true
bounds = [2.0, 15.0]

[[vary]]
param = "mu"
entries = ["left", "right"]
tied = true
bounds = [0.04, 0.64]
"""


def test_a_job_tunes_a_hopf_network_and_writes_a_hopf_params_file(tmp_path):
    job = jobs.loads(HOPF_JOB, "hopf.toml", str(tmp_path))
    outcome = jobs.run_job(job, tmp_path / "run", plots=False)
    best = pfile.load(tmp_path / "run" / "best.json")
    assert best.model == "hopf" and type(best.params) is hopf.Params
    assert json.loads((tmp_path / "run" / "best.json").read_text())["model"] == "hopf"
    mu = best.params.mu
    assert 0.04 <= mu[1] == mu[2] <= 0.64  # the tie holds
    assert mu[0] == pytest.approx(jobs.start_config(job).params.mu[0], rel=1e-6)  # the middle is not varied (float32 search)
    assert 2.0 <= best.params.omega[0] <= 15.0 and np.all(best.params.omega == best.params.omega[0])
    assert np.isfinite(outcome.best_value) and outcome.iterations == 2
    # The exported init sits on the phases the tuned params lock into: a rotation of the start's.
    assert np.allclose(np.hypot(best.init.x, best.init.y), np.hypot(*jobs.start_config(job).init), atol=1e-9)


def test_a_job_takes_the_model_from_its_start_file(tmp_path):
    pfile.save(_hexapod_config("matsuoka"), tmp_path / "m.json")
    text = HOPF_JOB.replace('model = "hopf"\n', "").replace('start = "forward"', 'start = "m.json"')
    text = text.split("[[vary]]")[0] + '[[vary]]\nparam = "s"\ntied = true\nbounds = [0.1, 0.5]\n'
    start, space, objective = jobs.build(jobs.loads(text, "m.toml", str(tmp_path)))
    assert start.model == "matsuoka" and space.labels == ["s[middle,left,right]"]
    from cpgjax.optim.space import decode

    p = decode(space, jnp.array([0.0]))  # the middle of the box
    assert type(p) is matsuoka.Params and np.allclose(p.s, 0.3) and np.array_equal(p.c, start.params.c)
    assert np.isfinite(objective.fn(jax.tree.map(jnp.asarray, start.params)))


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda t: t.replace('param = "mu"', 'param = "R"'), "key 'vary[1].param' = 'R' is not one of mu, omega, gamma, w, phi (model 'hopf')"),
        (lambda t: t.replace('model = "hopf"', 'model = "hopff"'), "key 'model' = 'hopff' is not one of phase"),
        (lambda t: t.replace('model = "hopf"', 'model = "kuramoto"').rsplit("[[vary]]", 1)[0],
         "key 'model': built-in gaits exist for models phase, hopf, not 'kuramoto'"),
        (lambda t: t.replace('start = "forward"', 'start = "m.json"'), "m.json is for model 'matsuoka', the job's key 'model' says 'hopf'"),
        (lambda t: t.replace('model = "hopf"\n', "").replace('start = "forward"', 'start = "h.json"').replace('param = "mu"', 'param = "R"'),
         "key 'vary[1].param' = 'R' is not a parameter of model 'hopf' (the start's"),
        (lambda t: t.replace('objective = "track"', 'objective = "quadratic"'), "'quadratic' measures distance to a phase-model gait's parameters"),
        (lambda t: t.replace("[budget]", "[hidden]\ncount = 1\nomega = 6.0\nR = 0.2\nphase = 0.0\nw = 0.5\n\n[budget]"), "key 'hidden' adds phase-model oscillators; the start is model 'hopf'"),
    ],
)
def test_model_mistakes_in_jobs_name_the_key(tmp_path, edit, message):
    pfile.save(_hexapod_config("matsuoka"), tmp_path / "m.json")
    pfile.save(_hexapod_config("hopf"), tmp_path / "h.json")
    with pytest.raises(JobError, match=re.escape(message)):
        jobs.build(jobs.loads(edit(HOPF_JOB), "bad.toml", str(tmp_path)))


# --------------------------------------------------------------------------- the tuned Hopf gait, in physics


@pytest.fixture(scope="module")
def hopf_walk():
    config = pfile.load(HOPF_GAIT)
    # The tuning job's 30 s warm-up: gamma = 5 lets the middle's small orbit grow slowly from the start radius.
    return config, sim.evaluate(HEX, config, 1.0, n_starts=2, warmup=30.0, return_outputs=True)


def test_the_tuned_hopf_gait_walks_the_hexapod_forward(hopf_walk):
    """4(c): a model other than the phase oscillator, tuned by optimize/hexapod-forward-hopf.toml.
    The seed's phase gait covers about 0.04 m/s under this protocol (docs/sim.md);
    the threshold asks for more than that, upright, in 1 s from two starts."""
    config, res = hopf_walk
    assert config.model == "hopf" and config.meta["job"] == "hexapod-forward-hopf"
    assert not res["fell"] and not res["diverged"]
    assert res["forward_m"] > FORWARD_1S_M, res["forward_m"]
    assert abs(res["lateral_m"]) < res["forward_m"]


FORWARD_1S_M = 0.05


def test_a_hopf_run_records_phases_and_plots(hopf_walk, tmp_path):
    from cpgjax import plots, runs

    config, res = hopf_walk
    run = sim.to_run(sim.load_plant(HEX, config.T), config, res["outputs"], start=1)
    assert run.theta.shape == (100, 3) and np.all(np.isfinite(run.phase))
    lag = np.mod(run.phase[-1] - run.phase[-1][0] + np.pi, 2 * np.pi) - np.pi
    assert np.all(np.abs(lag[1:]) > 0.5)  # the sides keep their lag behind the middle
    runs.save(run, tmp_path / "r.npz")
    plots.plot_run(tmp_path / "r.png", runs.load(tmp_path / "r.npz"))
    assert (tmp_path / "r.png").stat().st_size > 0


# --------------------------------------------------------------------------- firmware


@pytest.mark.parametrize("model", ["hopf", "matsuoka", "kuramoto", "leaky"])
def test_a_model_exports_as_float_c_and_matches_the_rollout_on_host_and_in_simavr(tmp_path, model):
    """Two gaits (the state carries over the switch), host gcc and simavr against the
    float64 JAX rollout; cycles per update inside the board's budget."""
    from cpgjax.export import export
    from cpgjax.export.check import firmware_check

    if model == "hopf":
        configs = [gaits.hexapod_gait("forward", model="hopf"), gaits.hexapod_gait("cw", model="hopf")]
    else:  # a second gait with other couplings
        one = _hexapod_config(model)
        field = "c" if model == "matsuoka" else "w"
        configs = [one, one.replace(params=one.params._replace(**{field: np.array([[0, -0.3, 0.3], [-0.3, 0, 0], [0.3, 0, 0]])}))]
    export(configs, tmp_path / "fw", names=["forward", "cw"], robot="hexapod3")
    assert f"#define CPG_MODEL_{model.upper()} 1" in (tmp_path / "fw" / "cpg_gaits.h").read_text()
    r = firmware_check(tmp_path / "fw", steps=300, switch_steps=150, sketch=False, traces=True)
    assert np.ptp(r["traces"]["reference"][0][:, 1]) > 0.1  # a signal that moves, not a resting state
    assert r["host_max_err_rad"] < 1e-4 and r["avr_max_err_rad"] < 1e-4, r  # the phase model's target
    assert 1_000 < r["avr_cycles_per_step"] <= r["budget_cycles"] and r["fits_budget"]
    assert r["ram_bytes"] + r["stack_bytes_cpg_step"] < 512


@pytest.mark.parametrize(
    "configs, kwargs, message",
    [
        (lambda: [_hexapod_config("hopf")], {"fixed_point": True}, "--fixed-point exports the phase model only; model 'hopf' exports as float"),
        (lambda: [_hexapod_config("hopf"), _hexapod_config("phase")], {}, "gait 'g1' is for model 'phase', gait 'g0' for 'hopf': one firmware runs one model"),
    ],
)
def test_the_export_refuses_what_the_firmware_cannot_run_and_writes_nothing(tmp_path, configs, kwargs, message):
    from cpgjax.errors import ExportError
    from cpgjax.export import export

    cs = configs()
    with pytest.raises(ExportError, match=re.escape(message)):
        export(cs, tmp_path / "fw", names=[f"g{k}" for k in range(len(cs))], **kwargs)
    assert not (tmp_path / "fw").exists()


def test_cli_refuses_what_a_model_without_a_phase_cannot_do_in_one_line(tmp_path, capsys):
    from cpgjax.cli import main

    pfile.save(_hexapod_config("matsuoka"), tmp_path / "m.json")
    capsys.readouterr()
    assert main(["evaluate", "--params", str(tmp_path / "m.json"), "--seconds", "1", "--starts", "4"]) == 2
    err = capsys.readouterr().err
    assert "model 'matsuoka' has no phase variable to spread 4 starts over the cycle" in err and len(err.strip().splitlines()) == 1
    assert main(["evaluate", "--params", str(tmp_path / "m.json"), "--seconds", "1", "--starts", "1", "--save", str(tmp_path / "r.npz")]) == 2
    assert "model 'matsuoka' has no phase variable, which a run file holds" in capsys.readouterr().err
    assert not (tmp_path / "r.npz").exists()
