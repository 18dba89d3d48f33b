"""Fixed-point encoding of a network for boards without an FPU.

Number formats (the C side is templates/cpg_fixed.c):

* phase: uint32, 2^32 units per turn, so wrapping is the integer overflow and exact;
  omega is stored as the advance per step, ``T * omega`` in those units, and phase
  biases as uint32.
* r, x, R, X: int32 Q26 rad (|value| < 32 rad); dr, dx as the change per step
  ``T * rate`` in Q26, so ``r += dr`` is the Euler update of r.
* the amplitude and offset equations as ``v += c1 * (R - r) - c2 * v`` with
  ``c1 = (T a)^2 / 4`` and ``c2 = T a`` (the same Euler step: the seed's
  ``dr += T * a * (a/4 * (R - r) - dr)`` multiplied by T), each constant as an
  int16 mantissa m per gait and a shift s shared by all gaits, ``c = m * 2^-(16 + s)``.
* coupling: only the non-zero weights, as a list of edges (j, k, bias) per
  oscillator: ``k_ij = T w_ij`` phase units per step per rad of ``r_j sin(...)``,
  int16 mantissas with one exponent for the whole export (``CPG_K_SHIFT``). A zero
  weight adds exactly nothing, so the list costs only the couplings there are.
* sine: a 257-entry Q15 table over one turn in flash, linearly interpolated.
"""

from __future__ import annotations

import math

import numpy as np

from cpgjax.errors import ExportError
from cpgjax.params import CPGConfig

TURN = 2.0**32
PHASE_UNIT = TURN / (2 * math.pi)  # phase units per rad
Q_STATE = 26  # r, x, dr, dx
Q_THETA = 24
MAX_STATE = 8.0  # rad: init r and x beyond this would leave no room for R - r in Q26
SIN_TABLE_BITS = 8
# A gain constant needs this many mantissa steps: with one shift for all gaits, a gait
# whose gain is 40x below another's got 13 steps, its convergence rate 3 % off, and theta
# 3e-3 rad off the float64 rollout (tests/test_export_random.py); 512 keeps it under 1e-3.
MIN_MANTISSA = 512


def sine_table() -> np.ndarray:
    """257 entries: sin over one turn in Q15 (the last repeats the first for the
    interpolation); +1.0 saturates at 32767."""
    k = np.arange((1 << SIN_TABLE_BITS) + 1)
    return np.clip(np.round(np.sin(2 * np.pi * k / (1 << SIN_TABLE_BITS)) * 32768), -32768, 32767).astype(np.int64)


def _q(value, bits: int) -> np.ndarray:
    return np.round(np.asarray(value, float) * 2.0**bits).astype(np.int64)


def constant(c: float) -> tuple[int, int]:
    """(m, s) with c ~= m * 2^-(16 + s), m <= 32767 as large as it gets (s <= 31)."""
    if c <= 0:
        return 0, 0
    s = 0
    while s < 31 and round(c * 2.0 ** (16 + s + 1)) <= 32767:
        s += 1
    m = int(round(c * 2.0 ** (16 + s)))
    if m > 32767:
        raise ExportError(f"internal: constant {c:g} does not fit the fixed-point format")
    return m, s


def encode(configs: list[CPGConfig], names: list[str]) -> dict:
    """Quantise every gait. Raises ExportError for values the formats cannot hold."""
    T = configs[0].T
    k_max = 0.0
    for cfg, name in zip(configs, names):
        p, s = cfg.params, cfg.init
        for gain, label in ((p.a_r, "a_r"), (p.a_x, "a_x")):
            if T * float(gain) >= 0.5:
                raise ExportError(
                    f"gait '{name}': T * {label} = {T * float(gain):g} must be below 0.5 for --fixed-point"
                )
        for field in ("r", "x"):
            v = np.abs(np.asarray(getattr(s, field)))
            if np.any(v > MAX_STATE):
                raise ExportError(f"gait '{name}': init.{field} = {v.max():g} rad exceeds {MAX_STATE:g} rad for --fixed-point")
        for field in ("dr", "dx"):
            v = np.abs(np.asarray(getattr(s, field))) * T
            if np.any(v > MAX_STATE):
                raise ExportError(f"gait '{name}': init.{field} is too large for --fixed-point")
        # The phase may advance at most half a turn in one step: more is aliasing, and
        # the int32 sum of the coupling terms must not overflow.
        r_max = max(float(np.max(p.R)), float(np.max(np.abs(s.r)))) * 1.5 + 1e-9
        advance = T * (np.abs(p.omega) + np.sum(np.abs(p.w), axis=1) * r_max)
        if np.any(advance >= math.pi):
            i = int(np.argmax(advance))
            raise ExportError(
                f"gait '{name}': oscillator {i} can advance {advance[i]:.3g} rad in one step (limit pi); T is too large for omega and w"
            )
        k_max = max(k_max, float(np.max(np.abs(T * np.asarray(p.w) * PHASE_UNIT))))
    # computed term = mul32x16(r in Q26, round(k * sin_q15 / 2^15)) * 2^shift = r sin * k * 2^(10 + shift)
    shift = 0 if k_max == 0 else math.ceil(math.log2(k_max / 32767.0)) - 10
    shift = max(shift, -16)
    k_scale = 2.0 ** -(10 + shift)
    gaits: list[dict] = []
    edges: list[tuple[int, int, int]] = []
    for cfg in configs:
        p = cfg.params
        k = np.round(T * np.asarray(p.w) * PHASE_UNIT * k_scale).astype(np.int64)
        if np.any(np.abs(k) > 32767):  # rounding at the top of the range
            k = np.clip(k, -32767, 32767)
        bias = np.round(np.asarray(p.phi) * PHASE_UNIT).astype(np.int64) % (1 << 32)
        row = [len(edges)]
        for i in range(cfg.n):
            for j in range(cfg.n):
                if k[i, j] != 0:  # in the seed's summation order: i, then j
                    edges.append((j, int(k[i, j]), int(bias[i, j])))
            row.append(len(edges))
        if len(edges) > 65535:
            raise ExportError(f"{len(edges)} couplings over all gaits: more than 65535")
        gaits.append(
            dict(
                omega=np.round(T * np.asarray(p.omega) * PHASE_UNIT).astype(np.int64),
                row=np.array(row),
                R=_q(p.R, Q_STATE),
                X=_q(p.X, Q_STATE),
                c=[(T * float(p.a_r)) ** 2 / 4, T * float(p.a_r), (T * float(p.a_x)) ** 2 / 4, T * float(p.a_x)],
            )
        )
    # One shift per constant for all gaits, so the C shifts by a constant; a gait
    # with a smaller constant than the others gets a shorter mantissa.
    shifts = [min(constant(g["c"][q])[1] for g in gaits) for q in range(4)]
    for g, cfg, name in zip(gaits, configs, names):
        g["m"] = [int(round(g["c"][q] * 2.0 ** (16 + shifts[q]))) for q in range(4)]
        for q, label in enumerate(("a_r", "a_r", "a_x", "a_x")):
            if g["c"][q] > 0 and g["m"][q] < MIN_MANTISSA:
                raise ExportError(
                    f"gait '{name}': {label} = {float(getattr(cfg.params, label)):g} rad/s is too small for the fixed-point "
                    f"scale the exported gaits share ({g['m'][q]} steps, at least {MIN_MANTISSA}): export it on its own or in float"
                )
    inits = []
    for cfg in configs:
        s = cfg.init
        inits.append(
            dict(
                phi=np.round(np.asarray(s.phi) * PHASE_UNIT).astype(np.int64) % (1 << 32),
                r=_q(s.r, Q_STATE),
                dr=_q(T * np.asarray(s.dr), Q_STATE),
                x=_q(s.x, Q_STATE),
                dx=_q(T * np.asarray(s.dx), Q_STATE),
            )
        )
    return dict(shift=shift, c_shifts=shifts, gaits=gaits, edges=edges, inits=inits, sin=sine_table())
