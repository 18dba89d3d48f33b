r"""The search space: which entries of :class:`CPGParams` a job varies, tied how, bounded where.

A job varies a few *variables*; each variable sets one or more entries of the
parameter arrays (a tie), possibly with a sign flip (mirror symmetry, e.g.
``phi[left, middle] = -phi[right, middle]``). Entries no variable touches keep
the start gait's value.

Every method searches the same unconstrained coordinates ``z`` (one per
variable); bounds are kept by reparametrisation,

.. math::  v = lo + (hi - lo)\,\sigma(z),

so a gradient step, a CMA-ES sample or a random draw can never leave the box, and
no method needs a projection of its own.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax.params import CPGParams

# Keeps logit() finite for a start value that sits on a bound.
_EDGE = 1e-4


class Variable(NamedTuple):
    """One searched scalar.

    Attributes:
      field: a CPGParams field name.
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


class Space(NamedTuple):
    """Variables plus the start parameters they are written into."""

    variables: tuple[Variable, ...]
    base: CPGParams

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
    return lo + (hi - lo) * jax.nn.sigmoid(z)


def coords(space: Space, v) -> np.ndarray:
    """Inverse of :func:`values`; values on a bound map to a large finite z."""
    u = (np.asarray(v, float) - space.lo) / (space.hi - space.lo)
    u = np.clip(u, _EDGE, 1 - _EDGE)
    return np.log(u) - np.log1p(-u)


def decode(space: Space, z) -> CPGParams:
    """CPGParams for one point ``z`` of shape (dim,). Pure; vmap it for a population."""
    v = values(space, z)
    fields = {f: jnp.asarray(getattr(space.base, f), v.dtype) for f in CPGParams._fields}
    for k, var in enumerate(space.variables):
        arr = fields[var.field]
        for idx, s in zip(var.index, var.sign):
            arr = arr.at[idx].set(s * v[k])
        fields[var.field] = arr
    return CPGParams(**fields)


def encode(space: Space, params: CPGParams) -> np.ndarray:
    """z for a parameter set: each variable reads its first entry (clipped into bounds)."""
    v = []
    for var in space.variables:
        arr = np.asarray(getattr(params, var.field), float)
        v.append(var.sign[0] * arr[var.index[0]])
    return coords(space, np.array(v))


def sample_uniform(space: Space, key, n: int) -> jax.Array:
    """n points uniform in the box (in z coordinates), (n, dim)."""
    u = jax.random.uniform(key, (n, space.dim), minval=_EDGE, maxval=1 - _EDGE)
    return jnp.log(u) - jnp.log1p(-u)


def make_space(base: CPGParams, variables: Sequence[Variable]) -> Space:
    base = CPGParams(*(np.asarray(a, float) for a in base))
    return Space(tuple(variables), base)
