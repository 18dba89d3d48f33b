"""The CPG core against theory: locking, critically damped amplitudes, Adler's
locking range, recovery, integrator orders, transformations, and the seed's C."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

from cpgjax import gaits, network
from cpgjax.params import CPGParams, CPGState


def _wrap(a):
    return np.angle(np.exp(1j * np.asarray(a)))


def _two(omega1, omega2, w=0.5, r=1.0):
    """Two oscillators coupled both ways with weight w, amplitudes held at r."""
    params = CPGParams(
        omega=np.array([omega1, omega2]),
        w=np.array([[0.0, w], [w, 0.0]]),
        phi=np.zeros((2, 2)),
        R=np.full(2, r),
        X=np.zeros(2),
        a_r=np.float64(2.0),
        a_x=np.float64(2.0),
    )
    init = CPGState(phi=np.array([0.0, 2.0]), r=np.full(2, r), dr=np.zeros(2), x=np.zeros(2), dx=np.zeros(2))
    return params, init


@pytest.mark.parametrize("name", gaits.GAITS)
def test_steady_state_phase_differences_equal_the_biases(name, x64):
    config = gaits.hexapod_gait(name)
    rng = np.random.default_rng(7)
    # Start far from the pattern, with amplitudes at their targets so coupling acts at once.
    init = config.init._replace(phi=rng.uniform(-math.pi, math.pi, 3), r=config.params.R)
    traj = network.rollout(config.params, init, config.T, 20000)
    phi = np.asarray(traj.state.phi[-1])
    w, bias = np.asarray(config.params.w), np.asarray(config.params.phi)
    coupled = np.argwhere(w > 0)
    assert len(coupled) >= 2
    for i, j in coupled:
        # Locked when phi_j - phi_i - bias_ij = 0 (mod 2 pi): i sits at phi_j - bias_ij.
        assert abs(_wrap(phi[j] - phi[i] - bias[i, j])) < 1e-3, (name, i, j)
    # The built-in initial pattern is that same fixed point.
    assert np.allclose(_wrap(phi - phi[0]), _wrap(gaits.locked_phases(name)), atol=1e-3)


def test_locked_pattern_is_a_fixed_point_of_the_phase_equation(x64):
    from cpgjax.oscillators.phase import phase_rate

    for name in gaits.GAITS:
        config = gaits.hexapod_gait(name)
        state = config.init._replace(r=config.params.R)
        rate = np.asarray(phase_rate(config.params, state))
        assert np.allclose(rate, config.params.omega, atol=1e-12), name


def test_amplitude_and_offset_follow_the_critically_damped_solution(x64):
    a, R, X = 2.0, 0.7, -0.3
    r0, dr0, x0, dx0 = 0.1, 0.5, 0.2, -0.4
    params = CPGParams(np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1)), np.array([R]), np.array([X]), np.float64(a), np.float64(a))
    init = CPGState(np.zeros(1), np.array([r0]), np.array([dr0]), np.array([x0]), np.array([dx0]))
    traj = network.rollout(params, init, 0.01, 1000, method="rk4")
    t = np.asarray(traj.t)

    def analytic(target, e0, de0):
        # e'' + a e' + a^2/4 e = 0: a double root at -a/2.
        e = (e0 + (de0 + a / 2 * e0) * t) * np.exp(-a * t / 2)
        return target + e

    np.testing.assert_allclose(traj.state.r[:, 0], analytic(R, r0 - R, dr0), atol=1e-9)
    np.testing.assert_allclose(traj.state.x[:, 0], analytic(X, x0 - X, dx0), atol=1e-9)
    # Critically damped: r approaches R from one side after the initial push, no ringing.
    err = np.asarray(traj.state.r[:, 0]) - R
    assert np.sum(np.diff(np.sign(err[err != 0])) != 0) <= 1
    # The seed's Euler at T = 0.01 s tracks it to first order.
    euler = network.rollout(params, init, 0.01, 1000)
    assert np.max(np.abs(np.asarray(euler.state.r[:, 0]) - analytic(R, r0 - R, dr0))) < 5e-3


@pytest.mark.parametrize("d_omega", [0.6, 0.95])
def test_frequencies_lock_inside_the_locking_range(d_omega, x64):
    # psi = phi2 - phi1 obeys psi' = d_omega - 2 w r sin(psi): locks iff |d_omega| <= 2 w r = 1.
    params, init = _two(5.0, 5.0 + d_omega)
    traj = network.rollout(params, init, 0.01, 30000, method="rk4")
    phi = np.asarray(traj.state.phi)
    tail = slice(-5000, None)
    freq = np.polyfit(np.asarray(traj.t)[tail], phi[tail], 1)[0]
    np.testing.assert_allclose(freq, [5.0 + d_omega / 2] * 2, atol=1e-6)
    psi = phi[-1, 1] - phi[-1, 0]
    np.testing.assert_allclose(_wrap(psi), math.asin(d_omega / 1.0), atol=1e-6)


@pytest.mark.parametrize("d_omega", [1.2, 2.0])
def test_frequencies_drift_outside_the_locking_range(d_omega, x64):
    params, init = _two(5.0, 5.0 + d_omega)
    traj = network.rollout(params, init, 0.01, 30000, method="rk4")
    phi = np.asarray(traj.state.phi)
    t = np.asarray(traj.t)
    psi = phi[:, 1] - phi[:, 0]
    # Adler: the mean slip rate is sqrt(d_omega^2 - (2 w r)^2).
    slip = (psi[-1] - psi[10000]) / (t[-1] - t[10000])
    assert slip == pytest.approx(math.sqrt(d_omega**2 - 1.0), rel=0.02)


def test_network_recovers_from_a_perturbation(x64):
    config = gaits.hexapod_gait("forward")
    settled = config.replace(init=config.init._replace(r=config.params.R))
    kick = network.Perturbation(5.0, {"phi": [0.0, 1.2, -0.8], "r": [0.1, -0.3, 0.2], "x": [0.0, 0.2, 0.0]})
    traj = network.simulate(settled, 120.0, perturbations=[kick])
    k = int(5.0 / config.T)
    # The kick really moved the state off the pattern ...
    phi = traj.state.phi
    assert abs(_wrap(phi[k + 1, 1] - phi[k + 1, 0] + math.pi / 2)) > 1.0
    # ... and the network returns to it: biases, amplitudes and offsets.
    assert abs(_wrap(phi[-1, 1] - phi[-1, 0] + math.pi / 2)) < 1e-3
    assert abs(_wrap(phi[-1, 2] - phi[-1, 0] - math.pi / 2)) < 1e-3
    np.testing.assert_allclose(traj.state.r[-1], config.params.R, atol=1e-6)
    np.testing.assert_allclose(traj.state.x[-1], 0.0, atol=1e-6)


def _switch_run(nudge: float):
    forward = gaits.hexapod_gait("forward")
    settled = forward.replace(init=forward.init._replace(r=forward.params.R))
    switches = [network.Switch(12.0, gaits.hexapod_params("cw")), network.Switch(20.0, gaits.hexapod_params("backward"))]
    kicks = [network.Perturbation(t, {"phi": [0.0, nudge, nudge]}) for t in (12.0, 20.0)]
    return forward, network.simulate(settled, 150.0, switches=switches, perturbations=kicks)


def test_gait_switch_converges_to_the_new_pattern(x64):
    forward, traj = _switch_run(nudge=0.05)
    at = lambda t: int(round(t / forward.T))  # noqa: E731
    phi = traj.state.phi
    # Still forward just before the first switch; backward at the end.
    assert abs(_wrap(phi[at(12.0), 1] - phi[at(12.0), 0] + math.pi / 2)) < 0.05
    assert abs(_wrap(phi[-1, 1] - phi[-1, 0] - math.pi / 2)) < 1e-3
    assert abs(_wrap(phi[-1, 2] - phi[-1, 0] + math.pi / 2)) < 1e-3
    # Smooth: the set-points never jump by more than a steady gait's largest per-step change.
    steady = np.max(np.abs(np.diff(traj.theta[: at(12.0)], axis=0)))
    assert np.max(np.abs(np.diff(traj.theta, axis=0))) <= steady * 1.5


def test_switch_between_antipodal_patterns_stalls_without_noise(x64):
    # forward -> cw moves the right leg's target by exactly pi: from a perfectly locked
    # state it sits on the repelling fixed point (sin(pi) = 0). A robot's noise pushes it
    # off; a simulation needs a nudge, as the test above gives.
    forward, traj = _switch_run(nudge=0.0)
    phi = traj.state.phi
    k = int(round(19.9 / forward.T))
    assert abs(_wrap(phi[k, 2] - phi[k, 0] - math.pi / 2)) < 1e-6  # still forward's pattern


@pytest.mark.parametrize("method,order", [("euler", 1), ("rk4", 4)])
def test_integrators_converge_at_their_order(method, order, x64):
    config = gaits.hexapod_gait("cw")
    init = config.init._replace(phi=np.array([0.0, 1.0, -2.0]), r=np.array([0.1, 0.5, 0.3]))
    horizon = 2.0
    ref = network.rollout(config.params, init, horizon / 40000, 40000, method="rk4").theta[-1]
    dts = np.array([0.04, 0.02, 0.01, 0.005])
    errs = [np.max(np.abs(network.rollout(config.params, init, dt, int(round(horizon / dt)), method=method).theta[-1] - ref)) for dt in dts]
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert slope == pytest.approx(order, abs=0.2)


def test_jit_and_vmap_agree_with_plain_calls(x64):
    config = gaits.hexapod_gait("forward")

    def final_theta(omega):
        return network.rollout(config.params._replace(omega=omega), config.init, config.T, 300).theta[-1]

    omegas = jnp.stack([jnp.full(3, w) for w in (3.0, 6.0, 9.0)])
    batched = jax.vmap(jax.jit(final_theta))(omegas)
    for k in range(3):
        np.testing.assert_allclose(batched[k], final_theta(omegas[k]), rtol=1e-12, atol=1e-12)


def test_gradients_match_finite_differences(x64):
    config = gaits.hexapod_gait("forward")
    init = config.init._replace(r=np.array([0.1, 0.3, 0.2]))

    def loss(p):
        traj = network.rollout(p, init, config.T, 200)
        return jnp.sum(traj.theta[-50:] ** 2)

    p = jax.tree.map(jnp.asarray, config.params)
    check_grads(loss, (p,), order=1, modes=("rev", "fwd"), atol=1e-5, rtol=1e-5)
    # And with RK4 through the whole pytree.
    check_grads(lambda q: jnp.sum(network.rollout(q, init, 0.02, 100, method="rk4").theta[-1]), (p,), order=1, modes=("rev",))


def _seed_listing(cW, w, a, cR, cX, ar, ax, T, sA, sr, sr_d, sx, sx_d, steps):
    """The seed's Arduino update, transcribed loop for loop in float64 Python."""
    N = len(cW)
    outputs = []
    for _ in range(steps):
        new_sA, new_sr, new_sr_d, new_sx, new_sx_d = [0.0] * N, [0.0] * N, [0.0] * N, [0.0] * N, [0.0] * N
        for i in range(N):
            sA_d = cW[i]
            for j in range(N):
                sA_d += w[i][j] * sr[j] * math.sin(sA[j] - sA[i] - a[i][j])
            new_sA[i] = sA[i] + T * sA_d
            sr_dd = ar * ((ar / 4) * (cR[i] - sr[i]) - sr_d[i])
            new_sr_d[i] = sr_d[i] + T * sr_dd
            new_sr[i] = sr[i] + T * sr_d[i]
            sx_dd = ax * ((ax / 4) * (cX[i] - sx[i]) - sx_d[i])
            new_sx_d[i] = sx_d[i] + T * sx_dd
            new_sx[i] = sx[i] + T * sx_d[i]
        output = [0.0] * N
        for i in range(N):
            sA[i], sr[i], sx[i], sr_d[i], sx_d[i] = new_sA[i], new_sr[i], new_sx[i], new_sr_d[i], new_sx_d[i]
            output[i] = sx[i] + sr[i] * math.sin(sA[i])
        outputs.append(output)
    return np.array(outputs)


@pytest.mark.parametrize("name", ["forward", "counterphase"])
def test_euler_step_equals_the_seed_listing(name, x64):
    config = gaits.hexapod_gait(name)
    p = config.params._replace(omega=np.array([6.0, 6.3, 5.8]), X=np.array([0.05, -0.1, 0.1]))
    init = config.init._replace(phi=np.array([0.3, -1.0, 2.0]), dr=np.array([0.1, 0.0, -0.1]))
    ref = _seed_listing(
        list(p.omega), p.w.tolist(), p.phi.tolist(), list(p.R), list(p.X), float(p.a_r), float(p.a_x), config.T,
        list(init.phi), list(init.r), list(init.dr), list(init.x), list(init.dx), 1000,
    )
    traj = network.rollout(p, init, config.T, 1000)
    np.testing.assert_allclose(np.asarray(traj.theta[1:]), ref, rtol=0, atol=1e-12)


def test_float32_is_the_default_and_stays_close_to_float64():
    config = gaits.hexapod_gait("forward")
    traj32 = network.simulate(config, 10.0)
    assert traj32.theta.dtype == np.float32
    with jax.enable_x64(True):
        traj64 = network.simulate(config, 10.0)
    assert np.max(np.abs(traj32.theta - traj64.theta)) < 1e-4
