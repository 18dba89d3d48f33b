r"""The search space: which entries of :class:`CPGParams` a job varies, tied how, bounded where.

A job varies a few *variables*; each variable sets one or more entries of the
parameter arrays (a tie), possibly with a sign flip (mirror symmetry, e.g.
``phi[left, middle] = -phi[right, middle]``). Entries no variable touches keep
the start gait's value.

Variables may also set drive-map coefficients (``d_lo``, ``omega_hi``, ...: the
fields of :class:`cpgjax.drive.DriveMap`, by their own names) when the start params
have drive maps.

Every method searches the same coordinates ``z`` (one per variable), and the
space's ``mode`` says how bounds are kept:

* ``"reparam"`` (default): ``z`` is unconstrained and

  .. math::  v = lo + (hi - lo)\,\sigma(z),

  so a gradient step, a CMA-ES sample or a random draw can never leave the box. The
  price: the gradient vanishes as ``v`` nears a bound, and optima on a bound are
  approached slowly.
* ``"project"``: ``z`` is the position in the unit box, ``v = lo + (hi - lo) z``; the
  gradient method projects (clips) ``z`` into ``[0, 1]`` after every step, and any other
  point is clipped when it is decoded (CMA-ES samples outside the box score as the
  nearest point on it).
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax.params import CPGParams, arrays, with_arrays

# Keeps logit() finite for a start value that sits on a bound.
_EDGE = 1e-4


class Variable(NamedTuple):
    """One searched scalar.

    Attributes:
      field: a CPGParams field name, or a drive-map field name (cpgjax.params.NAMES).
      index: tuple of index tuples into that field's array (all set by this variable).
      sign: one +1/-1 per index.
      lo, hi: bounds of the variable (the value before the sign), in the field's units.
      label: a name for logs and plots, e.g. ``phi[left<middle]``.
    """

    field: str
    index: tuple[tuple[int, ...], ...]
    sign: tuple[float, ...]
    lo: float
    hi: float
    label: str


MODES = ("reparam", "project")


class Space(NamedTuple):
    """Variables plus the start parameters they are written into, and how bounds are kept."""

    variables: tuple[Variable, ...]
    base: CPGParams
    mode: str = "reparam"

    @property
    def dim(self) -> int:
        return len(self.variables)

    @property
    def labels(self) -> list[str]:
        return [v.label for v in self.variables]

    @property
    def lo(self) -> np.ndarray:
        return np.array([v.lo for v in self.variables])

    @property
    def hi(self) -> np.ndarray:
        return np.array([v.hi for v in self.variables])


def values(space: Space, z) -> jax.Array:
    """Variable values (in their units) from unconstrained coordinates, (..., dim)."""
    lo = jnp.asarray(space.lo, jnp.result_type(z))
    hi = jnp.asarray(space.hi, jnp.result_type(z))
    u = jnp.clip(z, 0.0, 1.0) if space.mode == "project" else jax.nn.sigmoid(z)
    return lo + (hi - lo) * u


def coords(space: Space, v) -> np.ndarray:
    """Inverse of :func:`values`; values on a bound map to a large finite z."""
    u = (np.asarray(v, float) - space.lo) / (space.hi - space.lo)
    if space.mode == "project":
        return np.clip(u, 0.0, 1.0)
    u = np.clip(u, _EDGE, 1 - _EDGE)
    return np.log(u) - np.log1p(-u)


def decode(space: Space, z) -> CPGParams:
    """CPGParams for one point ``z`` of shape (dim,). Pure; vmap it for a population."""
    v = values(space, z)
    fields = {f: jnp.asarray(a, v.dtype) for f, a in arrays(space.base).items()}
    for k, var in enumerate(space.variables):
        arr = fields[var.field]
        for idx, s in zip(var.index, var.sign):
            arr = arr.at[idx].set(s * v[k])
        fields[var.field] = arr
    return with_arrays(space.base, **fields)


def encode(space: Space, params: CPGParams) -> np.ndarray:
    """z for a parameter set: each variable reads its first entry (clipped into bounds)."""
    v = []
    by_name = arrays(params)
    for var in space.variables:
        arr = np.asarray(by_name[var.field], float)
        v.append(var.sign[0] * arr[var.index[0]])
    return coords(space, np.array(v))


def sample_uniform(space: Space, key, n: int) -> jax.Array:
    """n points uniform in the box (in z coordinates), (n, dim)."""
    u = jax.random.uniform(key, (n, space.dim), minval=_EDGE, maxval=1 - _EDGE)
    if space.mode == "project":
        return u
    return jnp.log(u) - jnp.log1p(-u)


def project(space: Space, z):
    """Back into the box (a no-op for ``reparam``, where every z is inside)."""
    return jnp.clip(z, 0.0, 1.0) if space.mode == "project" else z


def make_space(base: CPGParams, variables: Sequence[Variable], mode: str = "reparam") -> Space:
    if mode not in MODES:
        raise ValueError(f"unknown bounds mode '{mode}' (choose from {', '.join(MODES)})")
    base = jax.tree.map(lambda a: np.asarray(a, float), base)
    return Space(tuple(variables), base, mode)
