"""Gradients through MJX agree with central finite differences of the same objective.

One gradient compile (the objective of ``cpgjax grad`` with the settings below) and one
forward compile (the same objective vmapped over perturbed parameters) serve every
point. The check per parameter group G in (omega, w, phi): with g_G the autodiff
gradient and u = g_G / |g_G|, the central difference of f along u must equal |g_G|
within 25 %, and along a fixed random direction v, FD_v must match g . v within 25 %
of |g_G| (v's share of the gradient can be small, so the floor is |g_G|).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from cpgjax import network, objectives, robots, sim
from cpgjax.params import CPGState

ROBOT = robots.get_robot("hexapod3")
SECONDS = 1.0
STARTS = 32
H = 0.03  # FD step along a unit direction; 0.1 and 0.2 show curvature (docs/sim.md)
TOL = 0.25
GROUPS = ("omega", "w", "phi")
POINTS = ("forward", "q1", "q3")


def _points():
    """The seed's forward gait and phase-locked variants of it (equal frequencies,
    couplings that lock): where oscillators drift apart the objective oscillates in
    omega on a scale of 2 pi / (warm-up + horizon), which no FD step resolves."""
    base = sim._as_params(ROBOT.gait("forward").params, jnp.float32)
    rng = np.random.default_rng(1)
    pts = {"forward": base}
    for i, scale in enumerate((0.75, 1.0, 1.25), start=1):
        pts[f"q{i}"] = base._replace(
            omega=base.omega * scale,
            w=base.w.at[1:, 0].set(jnp.asarray(rng.uniform(0.5, 1.5, 2), jnp.float32)),
            phi=base.phi.at[1:, 0].add(jnp.asarray(rng.normal(0, 0.3, 2), jnp.float32)),
        )
    return {k: pts[k] for k in POINTS}


@pytest.fixture(scope="module")
def checked():
    f = sim.make_objective(ROBOT, SECONDS, "forward", STARTS, seed=0, init=ROBOT.gait("forward").init)
    vg = sim._value_and_grad(f)
    fwd = jax.jit(jax.vmap(f))
    rng = np.random.default_rng(7)
    results, batch, meta = {}, [], []
    for name, p in _points().items():
        value, g = vg(p)
        results[name] = (float(value), g)
        for grp in GROUPS:
            gg = np.asarray(getattr(g, grp), float)
            v = rng.normal(size=gg.shape)
            for kind, d in (("grad", gg / np.linalg.norm(gg)), ("rand", v / np.linalg.norm(v))):
                for s in (1, -1):
                    batch.append(p._replace(**{grp: getattr(p, grp) + jnp.asarray(s * H * d, jnp.float32)}))
                meta.append((name, grp, kind, float(np.sum(gg * d)), float(np.linalg.norm(gg))))
    vals = np.asarray(fwd(jax.tree.map(lambda *a: jnp.stack(a), *batch)), float)
    fd = {(n, grp, kind): ((vals[2 * i] - vals[2 * i + 1]) / (2 * H), gd, norm) for i, (n, grp, kind, gd, norm) in enumerate(meta)}
    return results, fd


@pytest.mark.slow
@pytest.mark.parametrize("point", POINTS)
def test_gradient_is_finite_and_matches_finite_differences(checked, point):
    results, fd = checked
    value, g = results[point]
    assert np.isfinite(value) and value > 0.01  # the point walks: > 1 cm in 1 s
    for leaf in jax.tree.leaves(g):
        assert np.all(np.isfinite(np.asarray(leaf)))
    for grp in GROUPS:
        fd_u, g_u, norm = fd[(point, grp, "grad")]
        assert norm > 0
        assert abs(fd_u / g_u - 1) < TOL, (grp, fd_u, g_u)
        fd_v, g_v, norm = fd[(point, grp, "rand")]
        assert abs(fd_v - g_v) < TOL * norm, (grp, fd_v, g_v, norm)


@pytest.mark.slow
def test_evaluate_prints_the_objective_that_grad_differentiates(checked):
    results, _ = checked
    res = sim.evaluate(ROBOT, ROBOT.gait("forward"), SECONDS, seed=0, n_starts=STARTS)
    assert res["objective"] == pytest.approx(results["forward"][0], rel=1e-4, abs=1e-6)
    assert res["physics_steps"] == STARTS * 100 * 2


@pytest.mark.slow
def test_gradient_through_model_fields_and_initial_state():
    """jax.grad reaches model fields (friction of stance vs dragged feet) and the initial
    CPG state through the rollout, with the signs the mechanism implies."""
    plant = sim.load_plant(ROBOT)
    cfg = ROBOT.gait("forward")
    params = sim._as_params(cfg.params, jnp.float32)
    warm = sim.warm_up(params, CPGState(*(jnp.asarray(a, jnp.float32) for a in cfg.init)), plant.T, 1000)
    shifts = sim.phase_shifts(0, 4)
    n = plant.steps(0.5)
    side = jnp.asarray([1.0, 1.0, 1.0, 1.0, 0.0, 0.0], jnp.float32)

    def progress(mu_side, mu_mid, dphi_left):
        mx = plant.mjx_model
        mu = side * mu_side + (1 - side) * mu_mid
        model = mx.tree_replace({"pair_friction": mx.pair_friction.at[:, :2].set(mu[:, None])})

        def one(shift):
            s = warm._replace(phi=warm.phi - warm.phi[0] + shift + jnp.asarray([0.0, 1.0, 0.0]) * dphi_left)
            d0 = sim.initial_data(plant, network.output(s), model)
            return objectives.forward_progress(sim.rollout(plant, params, s, d0, n, None, model)[2])

        return jnp.mean(jax.vmap(one)(shifts))

    g_side, g_mid, g_phase = jax.jit(jax.grad(progress, argnums=(0, 1, 2)))(0.6, 0.6, 0.0)
    assert np.isfinite([g_side, g_mid, g_phase]).all()
    assert g_mid < 0  # the middle foot slides with the body: more friction brakes it
    assert g_side > 0  # the stance feet push: more grip, more progress
    assert g_phase != 0


@pytest.mark.slow
def test_cli_grad_matches_finite_differences_of_cli_evaluate(tmp_path, checked):
    """The issue's contract: FD of `cpgjax evaluate`'s objective checks `cpgjax grad`.
    Same settings as the fixture, so both commands reuse its compiled programs."""
    import json
    import subprocess
    import sys

    from cpgjax import params as params_io

    from conftest import ROOT

    h = 0.03
    cfg = ROBOT.gait("forward")
    files = {}
    for name, d in (("0", 0.0), ("p", h), ("m", -h)):
        files[name] = tmp_path / f"{name}.json"
        params_io.save(cfg.with_params(omega=np.asarray(cfg.params.omega) + d), files[name])
    common = ("--robot", "hexapod3", "--seconds", str(SECONDS), "--starts", str(STARTS), "--seed", "0", "--json")

    def cli(*args):
        r = subprocess.run([sys.executable, "-m", "cpgjax", *args], check=False, cwd=ROOT, capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)  # the whole stdout: one JSON document

    g = cli("grad", "--params", str(files["0"]), *common)
    assert set(g["grad"]) == {"omega", "w", "phi", "R", "X"}
    assert np.shape(g["grad"]["w"]) == (3, 3) and np.shape(g["grad"]["omega"]) == (3,)
    fp = cli("evaluate", "--params", str(files["p"]), *common)["objective"]
    fm = cli("evaluate", "--params", str(files["m"]), *common)["objective"]
    fd = (fp - fm) / (2 * h)  # along (1, 1, 1): all three frequencies together
    ad = float(np.sum(g["grad"]["omega"]))
    assert abs(fd / ad - 1) < TOL, (fd, ad)
    assert g["objective"] == pytest.approx(checked[0]["forward"][0], rel=1e-5)
