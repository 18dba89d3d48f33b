"""Fixed-point encoding of a network for boards without an FPU.

Number formats (the C side is templates/cpg_fixed.c):

* phase: uint32, 2^32 units per turn, so wrapping is the integer overflow and exact;
  omega is stored as the advance per step, ``T * omega`` in those units, and phase
  biases as uint32.
* r, x, R, X: int32 Q26 rad (|value| < 32 rad); dr, dx as the change per step
  ``T * rate`` in Q26, so ``r += dr`` is the Euler update of r.
* the amplitude and offset equations as ``v += c1 * (R - r) - c2 * v`` with
  ``c1 = (T a)^2 / 4`` and ``c2 = T a`` in Q32 (the same Euler step: multiply the
  seed's ``dr += T * a * (a/4 * (R - r) - dr)`` by T).
* coupling: ``k_ij = T w_ij`` turns per step per rad of ``r_j sin(...)``, as int16
  mantissas with one exponent for the whole export (``CPG_K_SHIFT``).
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


def sine_table() -> np.ndarray:
    """257 entries: sin over one turn in Q15 (the last repeats the first for the
    interpolation); +1.0 saturates at 32767."""
    k = np.arange((1 << SIN_TABLE_BITS) + 1)
    return np.clip(np.round(np.sin(2 * np.pi * k / (1 << SIN_TABLE_BITS)) * 32768), -32768, 32767).astype(np.int64)


def _q(value, bits: int) -> np.ndarray:
    return np.round(np.asarray(value, float) * 2.0**bits).astype(np.int64)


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
    # computed term = mul32x16(r sin in Q25, k) * 2^shift = r sin * k * 2^(9 + shift)
    shift = 0 if k_max == 0 else math.ceil(math.log2(k_max / 32767.0)) - 9
    shift = max(shift, -16)
    k_scale = 2.0 ** -(9 + shift)
    gaits = []
    for cfg in configs:
        p = cfg.params
        k = np.round(T * np.asarray(p.w) * PHASE_UNIT * k_scale).astype(np.int64)
        if np.any(np.abs(k) > 32767):  # rounding at the top of the range
            k = np.clip(k, -32767, 32767)
        gaits.append(
            dict(
                omega=np.round(T * np.asarray(p.omega) * PHASE_UNIT).astype(np.int64),
                k=k,
                phi=np.round(np.asarray(p.phi) * PHASE_UNIT).astype(np.int64) % (1 << 32),
                R=_q(p.R, Q_STATE),
                X=_q(p.X, Q_STATE),
                r_c1=_q((T * float(p.a_r)) ** 2 / 4, 32),
                r_c2=_q(T * float(p.a_r), 32),
                x_c1=_q((T * float(p.a_x)) ** 2 / 4, 32),
                x_c2=_q(T * float(p.a_x), 32),
            )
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
    return dict(shift=shift, gaits=gaits, inits=inits, sin=sine_table())
