r"""Drive maps: one scalar drive ``d`` sets every oscillator's omega, R and X (Ijspeert 2007).

Salamandra robotica's CPG (Ijspeert et al., Science 2007) takes one drive signal and
maps it to each oscillator's frequency and amplitude with saturating linear functions:
body oscillators run for 1 <= d <= 5, limb oscillators for 1 <= d <= 3 and stop above,
where the body's travelling wave takes over. Here each oscillator ``i`` has the map

.. math::

   q_i(d) = g_i(d)\,\bigl(q_i + (q^{hi}_i - q_i)\, s_i(d)\bigr), \qquad q \in \{\omega, R, X\}

with ``q_i`` the params' ``omega``, ``R``, ``X`` (the values at the low threshold
``d_lo``) and ``q^hi_i`` the values at the high threshold ``d_hi``, a ramp

.. math::  s_i(d) = \mathrm{clip}\bigl((d - d^{lo}_i) / (d^{hi}_i - d^{lo}_i), 0, 1\bigr)

(saturated outside the thresholds) and a gate

.. math::  g_i(d) = \bigl(1 - o^{lo}_i\,[d < d^{lo}_i]\bigr)\bigl(1 - o^{hi}_i\,[d > d^{hi}_i]\bigr)

that switches the oscillator off (``off_lo`` / ``off_hi`` = 1: omega, R and X are 0, as
Ijspeert's limbs above d = 3) or holds the end value (0) outside the thresholds.

With ``width`` = 0 the map is exactly that: its derivative with respect to the
thresholds is zero wherever the gate decides, so an optimiser cannot move a threshold
towards a drive level it does not yet cover. With ``width`` > 0 (drive units) the clip
becomes a difference of softplus functions and the indicators sigmoids of that width;
the map is smooth and tends to the sharp one as the width goes to 0.

Couplings ``w`` and phase biases ``phi`` do not depend on the drive: a gait that changes
with the drive must emerge from the dynamics (detuned frequencies move the locked phase
differences, switched-off oscillators stop and stop pulling on the others).

The drive as a command over time (:class:`Command`) is host-side data, like gait
switches: piecewise linear in time between breakpoints ``t=d``, held before the first
and after the last. The CPG maths here imports no MuJoCo.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax.errors import InputError

MIN_SPAN = 1e-6  # drive units: d_hi - d_lo below this would divide by ~0
MAX_DRIVE = 1e3  # a drive (or threshold) beyond this is a typo, not a command


class DriveMap(NamedTuple):
    """Per-oscillator drive-map coefficients, every one a pytree leaf (jit, vmap, grad).

    Attributes:
      d_lo, d_hi: (N,) thresholds, d_lo < d_hi; params' omega, R, X hold at d_lo.
      omega_hi: (N,) rad/s at d_hi.
      R_hi: (N,) rad at d_hi.
      X_hi: (N,) rad at d_hi.
      off_lo: (N,) in [0, 1]: 1 switches the oscillator off below d_lo, 0 holds its
        d_lo values there (between: that fraction of them is removed).
      off_hi: (N,) the same above d_hi.
      width: () drive units; 0 is the sharp (Ijspeert) map, > 0 the smooth one.
    """

    d_lo: Any
    d_hi: Any
    omega_hi: Any
    R_hi: Any
    X_hi: Any
    off_lo: Any
    off_hi: Any
    width: Any


FIELDS = DriveMap._fields
VECTOR_FIELDS = FIELDS[:-1]  # (N,) each; width is a scalar


def constant(omega, R, X) -> DriveMap:
    """The map under which omega, R and X do not depend on the drive (thresholds 0 and 1,
    the high values equal to the low ones, nothing switched off, sharp)."""
    omega, R, X = (np.asarray(a, float) for a in (omega, R, X))
    z = np.zeros_like(omega)
    return DriveMap(d_lo=z.copy(), d_hi=z + 1.0, omega_hi=omega.copy(), R_hi=R.copy(), X_hi=X.copy(),
                    off_lo=z.copy(), off_hi=z.copy(), width=np.float64(0.0))


def is_constant(params) -> bool:
    """Host-side: whether the params' outputs are the same at every drive."""
    m = params.drive
    if m is None:
        return True
    same = all(np.array_equal(np.asarray(hi), np.asarray(lo)) for hi, lo in
               ((m.omega_hi, params.omega), (m.R_hi, params.R), (m.X_hi, params.X)))
    return same and not np.any(np.asarray(m.off_lo)) and not np.any(np.asarray(m.off_hi))


# --------------------------------------------------------------------------- the maps (JAX)


def _softplus(x, width):
    return width * jax.nn.softplus(x / width)


def ramp(d, d_lo, d_hi, width):
    """s(d) in [0, 1]: 0 up to d_lo, linear to 1 at d_hi, 1 above (smoothed if width > 0)."""
    span = jnp.maximum(d_hi - d_lo, MIN_SPAN)
    sharp = jnp.clip((d - d_lo) / span, 0.0, 1.0)
    # A width of 0 would divide by 0 in the smooth branch, and jnp.where passes that
    # branch's NaN gradient on even where it is not chosen: give it a harmless width.
    w = jnp.where(width > 0, width, 1.0)
    smooth = (_softplus(d - d_lo, w) - _softplus(d - d_hi, w)) / span
    return jnp.where(width > 0, smooth, sharp)


def gate(d, maps: DriveMap):
    """g(d): 1 between the thresholds; outside, 1 - off (sigmoid edges if width > 0)."""
    w = jnp.where(maps.width > 0, maps.width, 1.0)
    below = jnp.where(maps.width > 0, jax.nn.sigmoid((maps.d_lo - d) / w), (d < maps.d_lo).astype(jnp.result_type(d, w)))
    above = jnp.where(maps.width > 0, jax.nn.sigmoid((d - maps.d_hi) / w), (d > maps.d_hi).astype(jnp.result_type(d, w)))
    return (1 - maps.off_lo * below) * (1 - maps.off_hi * above)


def evaluate(params, d):
    """(omega, R, X) of every oscillator at drive ``d`` (a traced scalar)."""
    m = params.drive
    s = ramp(d, m.d_lo, m.d_hi, m.width)
    g = gate(d, m)
    return tuple(g * (lo + (hi - lo) * s) for lo, hi in
                 ((params.omega, m.omega_hi), (params.R, m.R_hi), (params.X, m.X_hi)))


def at(params, d):
    """The params at drive ``d``: omega, R, X from the maps, no maps left. Params
    without maps come back unchanged (``d`` is then ignored)."""
    if params.drive is None:
        return params
    if d is None:
        raise InputError("these params have drive maps: give a drive (a number, or a schedule over time)")
    omega, R, X = evaluate(params, jnp.asarray(d, jnp.result_type(params.omega)))
    return params._replace(omega=omega, R=R, X=X, drive=None)


# --------------------------------------------------------------------------- the command over time


@dataclasses.dataclass(frozen=True)
class Command:
    """The drive over time: breakpoints ``(time s, drive)``, linear between them, held
    before the first and after the last. One breakpoint is a constant drive."""

    times: tuple[float, ...]
    values: tuple[float, ...]

    def at(self, t) -> np.ndarray:
        """The drive at times ``t`` (s), float64."""
        return np.interp(np.asarray(t, float), self.times, self.values)

    def breakpoints(self, seconds: float) -> list[float]:
        """Segment edges inside a run of ``seconds``: 0, each breakpoint inside, the end."""
        inner = [t for t in self.times if 0.0 < t < seconds]
        return [0.0, *inner, float(seconds)]

    def __str__(self) -> str:
        if len(self.times) == 1:
            return f"{self.values[0]:g}"
        return ",".join(f"{t:g}={d:g}" for t, d in zip(self.times, self.values))


def constant_command(d: float) -> Command:
    return command([0.0], [d])


def command(times, values, what: str = "drive") -> Command:
    """Validate breakpoints. Raises InputError naming what is wrong (one line)."""
    times, values = [float(t) for t in times], [float(v) for v in values]
    if not times or len(times) != len(values):
        raise InputError(f"{what} needs at least one breakpoint")
    for t, d in zip(times, values):
        if not math.isfinite(t) or t < 0:
            raise InputError(f"{what}: time {t:g} must be a finite number of seconds >= 0")
        if not math.isfinite(d) or abs(d) > MAX_DRIVE:
            raise InputError(f"{what}: drive {d:g} at t = {t:g} s must be finite, within +-{MAX_DRIVE:g}")
    for a, b in itertools.pairwise(times):
        if not b > a:
            raise InputError(f"{what}: times must increase, got {a:g} then {b:g}")
    return Command(tuple(times), tuple(values))


def parse(text: str, what: str = "--drive") -> Command:
    """``"2.5"`` (constant) or ``"0=1,10=3"`` (``t=d`` pairs: linear in time between them).

    Raises:
      InputError: one line naming the malformed piece.
    """
    text = str(text).strip()
    form = f"{what} must be a number (constant drive) or T=D pairs like 0=1,10=3, got '{text}'"
    if not text:
        raise InputError(form)
    if "=" not in text:
        try:
            level = float(text)
        except ValueError:
            raise InputError(form) from None
        return command([0.0], [level], what)
    times, values = [], []
    for piece in text.split(","):
        t, sep, d = piece.partition("=")
        try:
            if not sep:
                raise ValueError
            times.append(float(t))
            values.append(float(d))
        except ValueError:
            raise InputError(f"{what}: '{piece.strip()}' is not a T=D pair (seconds=drive), in '{text}'") from None
    return command(times, values, what)


def per_step(cmd: Command, n_steps: int, dt: float) -> np.ndarray:
    """The drive each CPG step runs at: the command at the step's start time."""
    return cmd.at(np.arange(n_steps) * dt)


def with_constant_maps(config, default: float = 0.0):
    """A config (:class:`cpgjax.params.CPGConfig`) given constant drive maps: it runs as
    before at every drive, and a job can now vary the maps' coefficients."""
    from cpgjax.params import validate

    p = config.params
    if p.drive is not None:
        raise InputError("these params already have drive maps")
    maps = constant(p.omega, p.R, p.X)
    return validate(config.replace(params=p._replace(drive=maps), default_drive=float(default)), config.name or "params")
