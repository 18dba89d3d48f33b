"""Networks from the literature, as params files (see notes on cpg-literature).

``salamander``: Ijspeert et al. 2007 (Salamandra robotica), 2 x 8 body oscillators
and 4 limb oscillators driven by one drive signal ``d``; the parameters follow
reimplementations of its Table S1. It is the size the fixed-point firmware export
is checked at. ``salamander_drive`` is the same network with the drive maps as
parameters (:mod:`cpgjax.drive`): one params file for every drive.
"""

from __future__ import annotations

import math

import numpy as np

from cpgjax import drive as drive_mod
from cpgjax import gaits
from cpgjax.errors import InputError
from cpgjax.params import CPGConfig, CPGParams, CPGState, validate

BODY = 8  # oscillators per side
SALAMANDER_JOINTS = tuple(
    [f"body_l{k}" for k in range(BODY)]
    + [f"body_r{k}" for k in range(BODY)]
    + ["limb_lf", "limb_rf", "limb_lh", "limb_rh"]
)
# Index of each limb oscillator and the body segments it drives (same side).
_LIMBS = {16: range(0, 4), 17: range(8, 12), 18: range(4, 8), 19: range(12, 16)}
_LIMB_PAIRS = ((16, 17), (18, 19), (16, 18), (17, 19))  # left-right and fore-hind, anti-phase

W_BODY = 10.0  # 1/s, neighbours along the body
W_CONTRA = 10.0  # 1/s, left-right
W_LIMB_BODY = 30.0  # 1/s, limb to body (one way)
W_LIMB = 10.0  # 1/s, limb to limb
GAIN = 20.0  # a_r = a_x, rad/s
BODY_LAG = 2 * math.pi / BODY  # rad between neighbours: one wavelength over the body


# Ijspeert's thresholds: body oscillators active for 1 <= d <= 5, limbs for 1 <= d <= 3.
BODY_RANGE = (1.0, 5.0)
LIMB_RANGE = (1.0, 3.0)


def _body(d: float) -> tuple[float, float]:
    """(frequency Hz, amplitude rad) of the body oscillators; zero outside 1 <= d <= 5."""
    if BODY_RANGE[0] <= d <= BODY_RANGE[1]:
        return 0.2 * d + 0.3, 0.065 * d + 0.196
    return 0.0, 0.0


def _limb(d: float) -> tuple[float, float]:
    if LIMB_RANGE[0] <= d <= LIMB_RANGE[1]:
        return 0.2 * d, 0.131 * d + 0.131
    return 0.0, 0.0


def salamander(drive: float = 2.0, T: float = 0.01) -> CPGConfig:
    """The 20-oscillator salamander network at drive ``d`` (walking below 3, swimming above)."""
    if not math.isfinite(drive) or drive < 0:
        raise InputError(f"drive must be a finite number >= 0, got {drive}")
    n = len(SALAMANDER_JOINTS)
    w = np.zeros((n, n))
    phi = np.zeros((n, n))
    for side in (0, BODY):
        for k in range(BODY - 1):
            head, tail = side + k, side + k + 1
            # w[i, j] couples j into i and locks phi_j - phi_i at phi[i, j].
            w[tail, head] = w[head, tail] = W_BODY
            phi[tail, head], phi[head, tail] = BODY_LAG, -BODY_LAG
    for k in range(BODY):
        w[k, k + BODY] = w[k + BODY, k] = W_CONTRA
        phi[k, k + BODY] = phi[k + BODY, k] = math.pi
    for limb, segments in _LIMBS.items():
        for s in segments:
            w[s, limb] = W_LIMB_BODY
    for a, b in _LIMB_PAIRS:
        w[a, b] = w[b, a] = W_LIMB
        phi[a, b] = phi[b, a] = math.pi
    nu_b, r_b = _body(drive)
    nu_l, r_l = _limb(drive)
    omega = np.array([2 * math.pi * nu_b] * (2 * BODY) + [2 * math.pi * nu_l] * 4)
    R = np.array([r_b] * (2 * BODY) + [r_l] * 4)
    params = CPGParams(omega=omega, w=w, phi=phi, R=R, X=np.zeros(n), a_r=np.float64(GAIN), a_x=np.float64(GAIN))
    # Start on a travelling wave with the limbs in their anti-phase pattern, at rest.
    init_phi = np.concatenate([-BODY_LAG * np.arange(BODY), math.pi - BODY_LAG * np.arange(BODY), [0.0, math.pi, math.pi, 0.0]])
    z = np.zeros(n)
    init = CPGState(phi=init_phi, r=z, dr=z, x=z, dx=z)
    name = f"salamander_d{str(drive).replace('.', '_')}"
    return validate(CPGConfig(SALAMANDER_JOINTS, params, init, T, name=name), f"salamander(drive={drive})")


def salamander_drive(default: float = 2.0, T: float = 0.01) -> CPGConfig:
    """The salamander with Ijspeert's drive maps: linear between the thresholds, off
    outside (sharp); at every drive d its omega and R are those of ``salamander(d)``."""
    lo = salamander(BODY_RANGE[0], T)  # omega and R at d_lo = 1 for every oscillator
    n_body = 2 * BODY
    ranges = np.array([BODY_RANGE] * n_body + [LIMB_RANGE] * 4)
    nu_hi = np.array([_body(BODY_RANGE[1])[0]] * n_body + [_limb(LIMB_RANGE[1])[0]] * 4)
    r_hi = np.array([_body(BODY_RANGE[1])[1]] * n_body + [_limb(LIMB_RANGE[1])[1]] * 4)
    n = len(SALAMANDER_JOINTS)
    maps = drive_mod.DriveMap(d_lo=ranges[:, 0], d_hi=ranges[:, 1], omega_hi=2 * math.pi * nu_hi, R_hi=r_hi,
                              X_hi=np.zeros(n), off_lo=np.ones(n), off_hi=np.ones(n), width=np.float64(0.0))
    config = lo.replace(params=lo.params._replace(drive=maps), default_drive=float(default), name="salamander_drive")
    return validate(config, "salamander_drive")


# --------------------------------------------------------------------------- the hexapod's drive network

HEXAPOD_DRIVE_JOINTS = ("middle", "left", "right", "q")


def hexapod_drive(w_forward: float = 10.0, w_turn: float = 8.0, w_follow: float = 5.0, R_q: float = 1.0,
                  skew: float = 0.15, gain: float = 6.0, d_lo: float = 1.0, d_hi: float = 2.0) -> CPGConfig:
    """The start of ``optimize/hexapod-drive.toml``: the seed's three oscillators plus a
    hidden one, ``q``, whose amplitude the drive turns down; couplings and biases do not
    depend on the drive.

    The right oscillator is pulled by the middle towards the forward gait's pattern
    (right a quarter cycle ahead of the middle, weight ``w_forward``) and by ``q``, which
    follows the middle in phase, towards the cw pattern (a quarter cycle behind,
    ``w_turn``). The pulls are nearly opposite, and each scales with its source's
    amplitude (phase model: ``w_ij r_j``): while q's amplitude ``R_q`` (drive <= d_lo)
    makes ``w_turn R_q`` exceed ``w_forward`` times the middle's 0.21 rad, the right locks
    on the cw pattern; as the drive rises to d_hi q's amplitude falls to 0, and the
    right slides to the forward pattern. ``skew`` (rad) keeps the two targets off exact
    opposition, so the turning lock is not the forward one's unstable point (from which
    the right would leave only by noise). ``gain`` (a_r = a_x) sets how fast q's amplitude
    follows the drive (time constant 2 / gain s). The left follows the middle as the seed."""
    fwd = gaits.hexapod_gait("forward")
    n = len(HEXAPOD_DRIVE_JOINTS)
    w, phi = np.zeros((n, n)), np.zeros((n, n))
    w[1, 0], phi[1, 0] = fwd.params.w[1, 0], fwd.params.phi[1, 0]   # left <- middle, as the seed
    w[2, 0], phi[2, 0] = w_forward, -math.pi / 2                    # right <- middle: forward pattern
    w[2, 3], phi[2, 3] = w_turn, math.pi / 2 + skew                 # right <- q: cw pattern
    w[3, 0] = w_follow                                              # q <- middle, in phase
    omega = np.full(n, gaits.DEFAULT_OMEGA)
    R = np.concatenate([fwd.params.R, [R_q]])
    R_hi = np.concatenate([fwd.params.R, [0.0]])
    maps = drive_mod.DriveMap(d_lo=np.full(n, d_lo), d_hi=np.full(n, d_hi), omega_hi=omega.copy(), R_hi=R_hi,
                              X_hi=np.zeros(n), off_lo=np.zeros(n), off_hi=np.zeros(n), width=np.float64(0.0))
    p = CPGParams(omega=omega, w=w, phi=phi, R=R, X=np.zeros(n), a_r=np.float64(gain), a_x=np.float64(gain), drive=maps)
    z = np.zeros(n)
    # phases on the cw pattern (the right a little behind it, as skew has it lock)
    init = CPGState(phi=np.array([0.0, -math.pi / 2, -math.pi / 2 - skew, 0.0]), r=z, dr=z, x=z, dx=z)
    return validate(CPGConfig(HEXAPOD_DRIVE_JOINTS, p, init, gaits.DEFAULT_T, name="hexapod_drive", default_drive=d_lo),
                    "hexapod_drive")
