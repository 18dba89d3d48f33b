"""The oscillator and neuron models against theory: Hopf's limit cycle, Matsuoka's
frequency, half-centres in escape and release, Rulkov's regimes, gating, the
seed's three modulation rules, and Kuramoto as the phase model's special case.

Physics-free. Sweeps run as one ``vmap`` per model, so each model compiles once
or twice."""

from __future__ import annotations

import functools
import json
import math
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from cpgjax import network
from cpgjax.errors import InputError
from cpgjax.oscillators import MODELS, hopf, kuramoto, leaky, matsuoka, rulkov
from cpgjax.params import CPGParams, CPGState


def _stack(items):
    return jax.tree.map(lambda *a: np.stack([np.asarray(x, float) for x in a]), *items)


@functools.partial(jax.jit, static_argnames=("n", "model", "method"))
def _sweep(params, init, dt, n, model, method):
    """Rollouts of a batch of parameter sets (leading axis), one compile per shape."""
    return jax.vmap(lambda p, s: network.rollout(p, s, dt, n, method=method, model=model))(params, init)


def _crossings(x, level=0.0):
    """Indices where x crosses ``level`` upwards."""
    x = np.asarray(x)
    return np.flatnonzero((x[1:] > level) & (x[:-1] <= level)) + 1


# --------------------------------------------------------------------------- the interface


def _small(model):
    """A two-unit network of each model, with its initial state."""
    z2, o2 = np.zeros((2, 2)), np.ones(2)
    if model == "phase":
        return (CPGParams(omega=np.array([6.0, 6.5]), w=np.array([[0, 1.0], [1.0, 0]]), phi=z2, R=o2, X=np.zeros(2),
                          a_r=np.float64(2.0), a_x=np.float64(2.0)),
                CPGState(phi=np.array([0.0, 1.0]), r=o2 * 0.5, dr=np.zeros(2), x=np.zeros(2), dx=np.zeros(2)))
    if model == "kuramoto":
        return kuramoto.Params(omega=np.array([6.0, 6.5]), w=np.array([[0, 1.0], [1.0, 0]]), phi=z2), kuramoto.State(phi=np.array([0.0, 1.0]))
    if model == "hopf":
        return (hopf.Params(mu=o2, omega=np.array([6.0, 6.5]), gamma=np.float64(5.0), w=np.array([[0, 1.0], [1.0, 0]]), phi=z2),
                hopf.State(x=np.array([0.1, 0.0]), y=np.array([0.0, 0.1])))
    if model == "matsuoka":
        return (matsuoka.Params(tau=o2 * 0.1, tau_a=o2 * 0.5, beta=o2 * 2.5, w_inh=o2 * 2.0, s=o2, c=np.array([[0, -0.2], [-0.2, 0]])),
                matsuoka.State(u1=np.array([0.1, 0.0]), u2=np.zeros(2), v1=np.zeros(2), v2=np.zeros(2)))
    if model == "leaky":
        return _half_centre(-2.0), leaky.State(v=np.array([1.0, -1.0]), a=np.zeros(2))
    if model == "rulkov":
        return (rulkov.Params(alpha=o2 * 4.1, mu=o2 * 1e-3, sigma=np.array([-1.5, -1.2]), beta_e=np.float64(0.1), sigma_e=np.float64(0.1),
                              g=np.array([[0, 0.1], [0.1, 0]]), x_rp=np.full((2, 2), -1.8), x_th=np.float64(0.0)),
                rulkov.State(x=np.array([-1.0, 0.5]), y=np.array([-3.0, -3.1])))
    raise AssertionError(model)


@pytest.mark.parametrize("model", sorted(MODELS))
def test_every_model_jits_vmaps_and_differentiates(model, x64):
    params, init = _small(model)
    # Short: Rulkov's map is chaotic, so long-horizon finite differences mean nothing.
    n = 8 if model == "rulkov" else 50

    @jax.jit
    def loss(p):
        return jnp.sum(network.rollout(p, init, 0.002, n, model=model).theta[-10:] ** 2)

    other = jax.tree.map(lambda a: 1.1 * np.asarray(a, float), params)
    batch = _sweep(_stack([other, params]), _stack([init, init]), 0.002, n, model, "euler")
    assert np.all(np.isfinite(np.asarray(batch.theta)))
    assert np.isclose(float(jnp.sum(batch.theta[1, -10:] ** 2)), float(loss(params)), rtol=1e-12)
    assert not np.allclose(np.asarray(batch.theta[0]), np.asarray(batch.theta[1]))

    grads = jax.grad(loss)(jax.tree.map(jnp.asarray, params))
    flat = np.concatenate([np.ravel(g) for g in jax.tree.leaves(grads)])
    assert np.all(np.isfinite(flat)) and np.any(flat != 0)
    # One finite-difference check along the first field, so the gradient is the right one.
    first = params._fields[0]
    e = np.zeros_like(np.asarray(getattr(params, first), float))
    e.flat[0] = 1.0
    h = 1e-6
    fd = (loss(params._replace(**{first: getattr(params, first) + h * e}))
          - loss(params._replace(**{first: getattr(params, first) - h * e}))) / (2 * h)
    assert np.isclose(float(np.ravel(getattr(grads, first))[0]), float(fd), rtol=1e-4, atol=1e-7)


def test_a_map_refuses_an_integration_method():
    params, init = _small("rulkov")
    with pytest.raises(InputError, match="discrete map"):
        network.step(params, init, 0.001, method="rk4", model="rulkov")


# --------------------------------------------------------------------------- Hopf


def test_hopf_limit_cycle_has_radius_sqrt_mu_and_frequency_omega(x64):
    # From inside and outside the cycle, at several (mu, omega): over the last second
    # of 10 s of RK4 at dt = 1 ms the radius is sqrt(mu) to 1e-5 relative (the slowest
    # case converges at 2 gamma mu = 1.6/s) and, over the second half, the period of x
    # is 2 pi / omega to 0.2 % (the crossing times' resolution, dt over a period).
    mus, omegas = np.array([0.04, 0.25, 1.0, 2.25]), np.array([2.0, 6.0, 10.0, 15.0])
    sets = [hopf.Params(mu=np.array([m]), omega=np.array([w]), gamma=np.float64(20.0), w=np.zeros((1, 1)), phi=np.zeros((1, 1)))
            for m, w in zip(mus, omegas)]
    inits = [hopf.State(x=np.array([x0]), y=np.array([0.0])) for x0 in (0.5, 0.01, 3.0, 0.1)]
    dt, n = 1e-3, 10000
    traj = _sweep(_stack(sets), _stack(inits), dt, n, "hopf", "rk4")
    x, y = np.asarray(traj.state.x[:, :, 0]), np.asarray(traj.state.y[:, :, 0])
    for k, (m, w) in enumerate(zip(mus, omegas)):
        r = np.hypot(x[k, -1000:], y[k, -1000:])
        assert np.allclose(r, math.sqrt(m), rtol=1e-5), (m, r.min(), r.max())
        up = _crossings(x[k, n // 2:])
        period = np.mean(np.diff(up)) * dt
        assert abs(period - 2 * math.pi / w) / (2 * math.pi / w) < 2e-3, (w, period)


def test_hopf_coupling_locks_at_the_phase_bias(x64):
    # w[1, 0] pulls arg z_0 - arg z_1 towards phi[1, 0] (the phase model's convention).
    bias = 1.0
    p = hopf.Params(mu=np.ones(2), omega=np.array([6.0, 6.2]), gamma=np.float64(5.0),
                    w=np.array([[0, 1.0], [1.0, 0]]), phi=np.array([[0, -bias], [bias, 0]]))
    s = hopf.State(x=np.array([1.0, 0.0]), y=np.array([0.0, -1.0]))
    traj = network.rollout(p, s, 1e-3, 20000, method="rk4", model="hopf")
    z = np.asarray(traj.state.x[-1]) + 1j * np.asarray(traj.state.y[-1])
    # psi = arg z_0 - arg z_1 obeys dpsi/dt = -0.2 - 2 sin(psi - bias) (equal radii): the
    # faster oscillator 1 drags psi to bias - arcsin(0.2 / 2). Radii differ by ~1 %, hence 1e-2.
    assert abs(np.angle(z[0] / z[1]) - (bias - math.asin(0.2 / 2))) < 1e-2


# --------------------------------------------------------------------------- Matsuoka


def _matsuoka(tau, tau_a, beta, w_inh, s=1.0):
    one = np.ones(1)
    return matsuoka.Params(tau=tau * one, tau_a=tau_a * one, beta=beta * one, w_inh=w_inh * one, s=s * one, c=np.zeros((1, 1)))


def test_matsuoka_frequency_matches_matsuokas_approximation(x64):
    # Matsuoka (2011, Biol. Cybern. 104:297): omega ~ (1/tau') sqrt(((tau + tau') beta - tau w) / (tau w)).
    # It is exact at the oscillation onset and, in this range (tau/tau' 0.1-0.5,
    # w_inh 1.5-2.5, beta 2.5-3), measured within 5 %; we assert 8 %. The drive s
    # scales the amplitude and leaves the frequency alone (Matsuoka 1985).
    cases = [(0.1, 0.5, 2.5, 2.0, 1.0), (0.1, 0.2, 2.5, 2.0, 1.0), (0.25, 0.5, 2.5, 2.5, 1.0), (0.05, 0.5, 3.0, 1.5, 1.0),
             (0.1, 1.0, 2.5, 1.5, 1.0), (0.1, 0.5, 2.5, 1.5, 1.0), (0.1, 0.5, 2.5, 2.0, 2.0)]
    sets = [_matsuoka(*c) for c in cases]
    init = matsuoka.State(u1=np.array([0.1]), u2=np.zeros(1), v1=np.zeros(1), v2=np.zeros(1))
    dt, n = 1e-3, 20000
    traj = _sweep(_stack(sets), _stack([init] * len(cases)), dt, n, "matsuoka", "rk4")
    y = np.asarray(traj.theta[:, n // 2:, 0])
    measured, ranges = [], []
    for k, (tau, tau_a, beta, w, s) in enumerate(cases):
        up = _crossings(y[k])
        measured.append(2 * math.pi / (np.mean(np.diff(up)) * dt))
        ranges.append(np.ptp(y[k]))
        approx = float(matsuoka.frequency(tau, tau_a, beta, w))
        assert abs(measured[-1] - approx) / approx < 0.08, (cases[k], measured[-1], approx)
    assert abs(measured[6] - measured[0]) / measured[0] < 2e-3  # s = 2 vs s = 1: same frequency
    assert abs(ranges[6] / ranges[0] - 2.0) < 1e-2  # and twice the amplitude


def test_matsuoka_coupling_sign_sets_in_phase_or_antiphase(x64):
    # c[i, j] feeds oscillator j's neuron k into oscillator i's neuron k: excitation
    # (c > 0) locks two oscillators in phase, inhibition (c < 0) in anti-phase.
    def pair(c):
        two = np.ones(2)
        return matsuoka.Params(tau=0.1 * two, tau_a=0.5 * two, beta=2.5 * two, w_inh=2.0 * two, s=two, c=np.array([[0, c], [c, 0]]))

    init = matsuoka.State(u1=np.array([0.1, 0.0]), u2=np.array([0.0, 0.05]), v1=np.zeros(2), v2=np.array([0.0, 0.1]))
    traj = _sweep(_stack([pair(0.3), pair(-0.3)]), _stack([init] * 2), 1e-3, 20000, "matsuoka", "rk4")
    y = np.asarray(traj.theta[:, 10000:])
    for k, want in ((0, 0.0), (1, math.pi)):
        a, b = _crossings(y[k, :, 0]), _crossings(y[k, :, 1])
        period = np.mean(np.diff(a))
        lags = np.array([(b[b >= t][0] - t) / period * 2 * math.pi for t in a[-6:-1]])
        assert np.all(np.abs(np.angle(np.exp(1j * (lags - want)))) < 0.02), (want, lags)


# --------------------------------------------------------------------------- leaky-integrator half-centres

ESCAPE, RELEASE = -2.0, -0.5  # synaptic thresholds (I = 1, b = 2.5, w = 2)


def _half_centre(theta, I=1.0, w_ab=2.0, w_ba=2.0, b=2.5):
    """Two neurons, A and B, inhibiting each other (w[0, 1] is B -> A)."""
    two = np.ones(2)
    return leaky.Params(tau=0.05 * two, tau_a=0.5 * two, b=b * two, I=I * two, theta=theta * two, k=0.05 * two,
                        w=np.array([[0.0, -w_ab], [-w_ba, 0.0]]), gate=np.ones((2, 2)))


def _hc_sweep(sets, n=16000, dt=1e-3):
    init = leaky.State(v=np.array([1.0, -1.0]), a=np.zeros(2))
    traj = _sweep(_stack(sets), _stack([init] * len(sets)), dt, n, "leaky", "rk4")
    v = np.asarray(traj.state.v[:, n // 2:])
    act = np.stack([np.asarray(leaky.activity(p, vk)) for p, vk in zip(sets, v)])
    return v, act, dt


def _hc_measures(act, dt):
    """Frequency (Hz), B's onset lag after A's (rad), A's activity when B turns on, A's duty."""
    on_a, on_b = _crossings(act[:, 0], 0.5), _crossings(act[:, 1], 0.5)
    assert len(on_a) >= 4 and len(on_b) >= 4, "the half-centre does not oscillate"
    period = np.mean(np.diff(on_a)) * dt
    lags = [(on_b[on_b > t][0] - t) * dt for t in on_a[:-1] if np.any(on_b > t)]
    lag = 2 * math.pi * np.mean(lags) / period
    whole = slice(on_a[0], on_a[-1])  # whole cycles only
    duty = np.mean(act[whole, 0] > act[whole, 1])  # fraction of the cycle A dominates
    return 1 / period, lag, float(np.mean(act[on_b, 0])), duty


def test_half_centre_locks_in_antiphase_in_escape_and_in_release(x64):
    # Skinner et al. 1994: with a low synaptic threshold the inhibited cell escapes
    # while the active one still inhibits it fully; with a high one the active cell
    # falls below threshold and releases it. Both lock at pi.
    _, act, dt = _hc_sweep([_half_centre(ESCAPE), _half_centre(RELEASE)])
    _, lag_e, other_e, _ = _hc_measures(act[0], dt)
    _, lag_r, other_r, _ = _hc_measures(act[1], dt)
    assert abs(lag_e - math.pi) < 0.05 and abs(lag_r - math.pi) < 0.05, (lag_e, lag_r)
    assert other_e > 0.9, "escape: B should turn on while A is still fully active"
    assert other_r < 0.2, "release: A should have fallen silent before B turns on"


def test_input_current_changes_frequency_oppositely_in_escape_and_release(x64):
    # The seed's first modulation rule. Skinner et al. 1994: more drive shortens the
    # inhibited phase in escape (faster) and lengthens the active phase in release (slower).
    currents = [0.9, 0.95, 1.0, 1.05, 1.1]
    _, act, dt = _hc_sweep([_half_centre(ESCAPE, I=i) for i in currents] + [_half_centre(RELEASE, I=i) for i in currents])
    f = np.array([_hc_measures(a, dt)[0] for a in act])
    esc, rel = f[:5], f[5:]
    assert np.all(np.diff(esc) > 0.01) and np.all(np.diff(rel) < -0.01), (esc, rel)
    assert esc[-1] / esc[0] > 1.1 and rel[0] / rel[-1] > 1.1


def test_asymmetric_inhibition_changes_duty_cycle(x64):
    # The seed's third rule: A inhibiting B harder than B inhibits A keeps B silent
    # longer, so A dominates more of the cycle.
    w_ba = [1.8, 1.9, 2.0, 2.1, 2.2]
    _, act, dt = _hc_sweep([_half_centre(ESCAPE, w_ba=w) for w in w_ba])
    duty = np.array([_hc_measures(a, dt)[3] for a in act])
    # Measured 0.449, 0.475, 0.500, 0.526, 0.555.
    assert np.all(np.diff(duty) > 0.01), duty
    assert abs(duty[2] - 0.5) < 0.01  # symmetric coupling: half each


def _pad(a, *extra):
    """The half-centre's per-neuron values followed by those of the added neurons."""
    return np.concatenate([np.asarray(a, float), np.asarray(extra, float)])


def _gated_chain(gate_in, gate_out):
    """Half-centre A, B; A -> G gated by ``gate_in``; G -> M (a motor neuron) gated by ``gate_out``."""
    hc = _half_centre(ESCAPE)
    n = 4
    w = np.zeros((n, n))
    w[:2, :2] = hc.w
    w[2, 0] = 3.0  # A excites G
    w[3, 2] = 1.0  # G excites M
    g = np.ones((n, n))
    g[2, 0], g[3, 2] = gate_in, gate_out
    # G rests below its threshold (I = -1.5 < theta = 0) and fires only when A drives it;
    # M has no adaptation and no synapses out: its v is a linear filter of its input.
    return leaky.Params(tau=_pad(hc.tau, 0.05, 0.05), tau_a=_pad(hc.tau_a, 0.5, 0.5), b=_pad(hc.b, 0.0, 0.0),
                        I=_pad(hc.I, -1.5, 0.0), theta=_pad(hc.theta, 0.0, 0.0), k=_pad(hc.k, 0.05, 1.0), w=w, gate=g)


def test_gating_switches_propagation_and_scales_amplitude(x64):
    # The seed's gating figure (Klein et al.): a context gate on A -> G decides whether
    # the half-centre's rhythm reaches M: on, it propagates; off, it does not. A gate on
    # the output G -> M scales M's amplitude (the seed's second modulation rule),
    # proportionally since M is linear.
    cases = [(0.0, 1.0), (1.0, 1.0), (1.0, 0.25), (1.0, 0.5), (1.0, 0.75)]
    sets = [_gated_chain(*c) for c in cases]
    init = leaky.State(v=np.array([1.0, -1.0, -1.5, 0.0]), a=np.zeros(4))
    n, dt = 16000, 1e-3
    traj = _sweep(_stack(sets), _stack([init] * len(sets)), dt, n, "leaky", "rk4")
    v = np.asarray(traj.state.v[:, n // 2:])
    amp_hc = np.ptp(v[:, :, 0], axis=1)
    amp_g, amp_m = np.ptp(v[:, :, 2], axis=1), np.ptp(v[:, :, 3], axis=1)
    assert np.allclose(amp_hc, amp_hc[0], rtol=1e-6)  # the gates do not touch the rhythm
    assert amp_g[0] < 1e-6 and amp_m[0] < 1e-6, (amp_g, amp_m)  # off: G and M flat
    assert amp_g[1] > 2.0 and amp_m[1] > 0.5, (amp_g, amp_m)  # on: the rhythm reaches M
    # With the gate on, M follows A's rhythm: as many cycles.
    assert len(_crossings(v[1, :, 3], np.mean(v[1, :, 3]))) == len(_crossings(v[1, :, 0], np.mean(v[1, :, 0])))
    out = np.array([amp_m[2], amp_m[3], amp_m[4], amp_m[1]])  # output gate 0.25, 0.5, 0.75, 1
    assert np.all(np.diff(out) > 0.05), out
    assert np.allclose(out / out[-1], [0.25, 0.5, 0.75, 1.0], rtol=1e-3), out


def _context_network(context_on: bool):
    """The seed's gating figure (Klein et al.): oscillating C (half-centre neuron A) drives
    G1 and G2; the context neuron Co excites G1 and inhibits G2. Neurons: A, B, Co, G1, G2."""
    hc = _half_centre(ESCAPE)
    n = 5
    w = np.zeros((n, n))
    w[:2, :2] = hc.w
    w[3, 0] = w[4, 0] = 2.0  # C -> G1, C -> G2
    w[3, 2], w[4, 2] = 2.0, -3.0  # Co excites G1, inhibits G2
    # G1 rests too low to follow C alone (v in [-2.5, -0.5] < theta = 0); G2 follows it
    # (v in [-1, 1]) unless Co pushes it down. Co is tonic: on (I = 1) or silent (I = -1).
    return leaky.Params(tau=_pad(hc.tau, 0.05, 0.05, 0.05), tau_a=_pad(hc.tau_a, 0.5, 0.5, 0.5), b=_pad(hc.b, 0, 0, 0),
                        I=_pad(hc.I, 1.0 if context_on else -1.0, -2.5, -1.0), theta=_pad(hc.theta, 0, 0, 0),
                        k=_pad(hc.k, 0.05, 0.05, 0.05), w=w, gate=np.ones((n, n)))


def test_context_neuron_routes_the_rhythm_as_in_the_seeds_gating_figure(x64):
    # "Only G2 can conduct when Co is silent. When Co becomes active, it excites G1
    # (allowing it to conduct) and inhibits G2."
    sets = [_context_network(False), _context_network(True)]
    init = leaky.State(v=np.array([1.0, -1.0, 0.0, -2.0, -1.0]), a=np.zeros(5))
    n = 12000
    traj = _sweep(_stack(sets), _stack([init] * 2), 1e-3, n, "leaky", "rk4")
    swing = [np.ptp(np.asarray(leaky.activity(p, v[n // 2:])), axis=0) for p, v in zip(sets, np.asarray(traj.state.v))]
    off, on = swing
    assert off[4] > 0.9 and off[3] < 0.01, off  # Co silent: G2 conducts, G1 does not
    assert on[3] > 0.9 and on[4] < 0.01, on  # Co active: G1 conducts, G2 does not


# --------------------------------------------------------------------------- Rulkov

# (alpha, sigma) in the regions of Rulkov 2002's first map, mu = 0.001: a stable
# fixed point (silent), alpha < 4 above the fixed point's stability boundary (tonic
# spiking), alpha > 4 (chaotic bursting). The exact points are ours.
RULKOV = {"silent": (4.1, -2.5), "tonic": (3.9, 0.3), "bursting": (4.1, -1.5)}


def _rulkov(alpha, sigma):
    one = np.ones(1)
    return rulkov.Params(alpha=alpha * one, mu=1e-3 * one, sigma=sigma * one, beta_e=np.float64(0.0), sigma_e=np.float64(0.0),
                         g=np.zeros((1, 1)), x_rp=np.zeros((1, 1)), x_th=np.float64(0.0))


def _classify(x):
    """silent (no spikes), tonic (no gap longer than 5x the median interval) or bursting
    (recurring gaps over 20x the median: silent phases between bursts)."""
    up = _crossings(x, 0.0)
    if len(up) < 2:
        return "silent"
    isi = np.diff(up)
    gaps = np.sum(isi > 20 * np.median(isi))
    if np.max(isi) <= 5 * np.median(isi):
        return "tonic"
    return "bursting" if gaps >= 3 else "irregular"


def test_rulkov_regimes_silent_tonic_bursting(x64):
    names = list(RULKOV)
    sets = [_rulkov(*RULKOV[k]) for k in names]
    init = rulkov.State(x=np.array([-1.0]), y=np.array([-3.0]))
    n = 30000
    traj = _sweep(_stack(sets), _stack([init] * len(sets)), 5e-4, n, "rulkov", "euler")
    x = np.asarray(traj.state.x[:, 10000:, 0])  # after the slow variable's transient
    assert [_classify(xk) for xk in x] == names
    # Silent is the fixed point (sigma, sigma - alpha / (1 + sigma^2)), and it is stable:
    alpha, sigma = RULKOV["silent"]
    fixed = rulkov.State(x=np.array([sigma]), y=np.array([sigma - alpha / (1 + sigma**2)]))
    assert np.allclose(x[0, -1], sigma, atol=1e-6)
    jacobian = jax.jit(jax.jacobian(lambda v, p: jnp.concatenate(rulkov.step(p, rulkov.State(v[:1], v[1:])))))
    jac = jacobian(jnp.concatenate(fixed), sets[0])
    assert np.max(np.abs(np.linalg.eigvals(np.asarray(jac)))) < 1.0
    # while the bursting set's fixed point is unstable (nothing to rest on).
    alpha, sigma = RULKOV["bursting"]
    fixed = jnp.array([sigma, sigma - alpha / (1 + sigma**2)])
    jac = jacobian(fixed, sets[2])
    assert np.max(np.abs(np.linalg.eigvals(np.asarray(jac)))) > 1.0


# --------------------------------------------------------------------------- Kuramoto


def test_kuramoto_is_the_phase_model_at_unit_amplitude(x64):
    rng = np.random.default_rng(3)
    n = 4
    omega, w, bias = rng.uniform(4, 8, n), rng.uniform(0, 1, (n, n)), rng.uniform(-3, 3, (n, n))
    phi0 = rng.uniform(-3, 3, n)
    k = network.rollout(kuramoto.Params(omega=omega, w=w, phi=bias), kuramoto.State(phi=phi0), 1e-3, 3000, method="rk4", model="kuramoto")
    one, z = np.ones(n), np.zeros(n)
    p = network.rollout(CPGParams(omega=omega, w=w, phi=bias, R=one, X=z, a_r=np.float64(2.0), a_x=np.float64(2.0)),
                        CPGState(phi=phi0, r=one, dr=z, x=z, dx=z), 1e-3, 3000, method="rk4", model="phase")
    assert np.allclose(np.asarray(k.state.phi), np.asarray(p.state.phi), atol=1e-12)
    assert np.allclose(np.asarray(k.theta), np.asarray(p.theta), atol=1e-12)  # sin(phi), as r = 1, x = 0


def test_kuramoto_pair_locks_iff_detuning_within_2k(x64):
    # dphi1 = w1 + K sin(phi2 - phi1), dphi2 = w2 + K sin(phi1 - phi2): psi = phi2 - phi1
    # obeys dpsi = dw - 2K sin(psi). Locked at arcsin(dw / 2K) iff |dw| <= 2K; outside,
    # psi slips at the mean rate sqrt(dw^2 - 4 K^2).
    K = 0.5
    ratios = [-0.9, 0.3, 0.7, 0.95, 1.1, 1.5]
    sets = [kuramoto.Params(omega=np.array([5.0, 5.0 + 2 * K * q]), w=np.array([[0, K], [K, 0]]), phi=np.zeros((2, 2))) for q in ratios]
    init = kuramoto.State(phi=np.array([0.0, 2.0]))
    dt, n = 2e-2, 10000
    traj = _sweep(_stack(sets), _stack([init] * len(sets)), dt, n, "kuramoto", "rk4")
    psi = np.asarray(traj.state.phi[:, :, 1] - traj.state.phi[:, :, 0])
    for q, ps in zip(ratios, psi):
        dw = 2 * K * q
        if abs(q) <= 1:
            assert abs(np.angle(np.exp(1j * (ps[-1] - math.asin(q))))) < 1e-6 and np.ptp(ps[-2000:]) < 1e-6, (q, ps[-1])
        else:
            # Slips by 2 pi per beat period 2 pi / sqrt(dw^2 - 4 K^2).
            rate = (ps[-1] - ps[n // 2]) / ((n - n // 2) * dt)
            assert abs(rate - math.sqrt(dw**2 - 4 * K**2)) / math.sqrt(dw**2 - 4 * K**2) < 0.02, (q, rate)


# --------------------------------------------------------------------------- params files


@pytest.mark.parametrize("model", sorted(set(MODELS) - {"phase"}))
def test_a_params_file_names_its_model_and_round_trips(model, tmp_path, x64):
    from cpgjax import params as pfile

    p, s = _small(model)
    config = pfile.validate(pfile.CPGConfig(("a", "b"), p, s, 0.002, name="two", model=model))
    path = tmp_path / "p.json"
    pfile.save(config, path)
    assert json.loads(path.read_text())["model"] == model
    back = pfile.load(path)
    assert back.model == model and type(back.params) is type(p) and type(back.init) is type(s)
    for a, b in zip(jax.tree.leaves((config.params, config.init)), jax.tree.leaves((back.params, back.init))):
        assert np.array_equal(a, b)
    if model not in ("hopf", "rulkov"):  # one ODE and the map, to keep compiles few
        return
    # simulate runs the model the file names, with perturbations on its own state fields.
    traj = network.simulate(back, 0.1, perturbations=[network.Perturbation(0.05, {s._fields[0]: [0.01, 0.0]})])
    ref = network.rollout(p, s, 0.002, 25, model=model)
    assert np.allclose(traj.theta[:26], np.asarray(ref.theta), atol=1e-12)
    assert not np.allclose(traj.theta[26:], np.asarray(network.rollout(p, jax.tree.map(lambda a: a[-1], ref.state), 0.002, 25, model=model).theta[1:]))


def test_a_file_without_model_is_a_phase_file_and_stays_one():
    from cpgjax import gaits
    from cpgjax import params as pfile

    text = pfile.dumps(gaits.hexapod_gait("forward"))
    assert '"model"' not in text  # phase files are written as before
    assert pfile.loads(text).model == "phase"
    data = json.loads(text)
    data["model"] = "phase"
    assert pfile.dumps(pfile.from_dict(data)) == text


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d.update(model="hopff"), "field 'model' must be one of phase, kuramoto"),
        (lambda d: d.pop("gamma"), "missing field 'gamma' (model 'hopf')"),
        (lambda d: d.update(R=[1, 1]), "unknown field 'R' for model 'hopf'"),
        (lambda d: d.update(w=[1, 2]), "field 'w' must be 2x2, got 2"),
        (lambda d: d.update(gamma=-1.0), "field 'gamma' must be > 0, got -1"),
        (lambda d: d["init"].pop("y"), "missing field 'init.y'"),
        (lambda d: d["init"].update(x=[1e4, 0]), "field 'init.x' = 10000 is outside [-1000, 1000]"),
        (lambda d: d.update(mu=["1", 1]), "field 'mu' must be numbers"),
        (lambda d: d.update(joints=["a", "a"]), "field 'joints' names 'a' twice"),
    ],
)
def test_bad_model_files_are_refused_by_name(change, message):
    from cpgjax import params as pfile
    from cpgjax.errors import ParamsError

    p, s = _small("hopf")
    data = pfile.to_dict(pfile.validate(pfile.CPGConfig(("a", "b"), p, s, 0.002, model="hopf")))
    change(data)
    with pytest.raises(ParamsError, match=re.escape(message)):
        pfile.from_dict(data, "f.json")


def test_cli_simulates_a_model_file_and_refuses_what_it_cannot_hold(tmp_path, capsys):
    from cpgjax import params as pfile
    from cpgjax.cli import main

    p, s = _small("hopf")
    path = tmp_path / "hopf.json"
    pfile.save(pfile.CPGConfig(("a", "b"), p, s, 0.002, model="hopf"), path)
    csv, png, run = tmp_path / "h.csv", tmp_path / "h.png", tmp_path / "h.npz"
    assert main(["simulate", "--params", str(path), "--seconds", "0.2", "--csv", str(csv), "--plot", str(png), "--save", str(run)]) == 0
    assert csv.read_text().splitlines()[0] == "t,a,b" and png.stat().st_size > 0 and run.stat().st_size > 0
    p, s = _small("leaky")
    leaky_path = tmp_path / "leaky.json"
    pfile.save(pfile.CPGConfig(("a", "b"), p, s, 0.002, model="leaky"), leaky_path)
    capsys.readouterr()
    assert main(["simulate", "--params", str(leaky_path), "--seconds", "0.2", "--save", str(tmp_path / "l.npz")]) == 2
    assert "model 'leaky' has no phase variable" in capsys.readouterr().err
    assert not (tmp_path / "l.npz").exists()
    assert main(["simulate", "--params", str(path), "--seconds", "0.2", "--switch", f"0.1={leaky_path}"]) == 2
    assert "model 'leaky' differs from 'hopf'" in capsys.readouterr().err


def test_the_robot_takes_any_model_and_checks_its_joints():
    """Any model may drive the hexapod (tests/test_models_sim.py runs them); its joints
    are checked as a phase file's are."""
    from cpgjax import params as pfile
    from cpgjax import robots

    p, s = _small("hopf")
    config = pfile.validate(pfile.CPGConfig(("middle", "left"), p, s, 0.01, model="hopf"))
    with pytest.raises(InputError, match="do not match robot 'hexapod3' oscillators .*: it lacks 'right'"):
        robots.get_robot("hexapod3").check_config(config)
