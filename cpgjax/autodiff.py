"""Value and gradient of a scalar function, by reverse or by forward mode.

Reverse mode (``jax.value_and_grad``) costs a few forward passes whatever the number of
parameters, but it must store (or recompute) the rollout to run it backwards, and the
transposed physics step launches more, smaller kernels than the forward one. Forward
mode pushes one tangent per parameter through the same forward pass: the tangents are
vmapped, so on an accelerator they ride in the kernels the primal launches anyway, and
nothing is stored. For the few parameters a CPG search moves (7 to a few tens) and a
physics step that is bound by kernel latency, not arithmetic, forward mode can be the
cheaper gradient; benchmarks/gpu_scale.py measures where the crossover lies.

Forward mode also passes through ``while_loop`` (MuJoCo's constraint solver with more
than one iteration), which reverse mode cannot.
"""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp
from jax.flatten_util import ravel_pytree

from cpgjax.errors import InputError

MODES = ("reverse", "forward")


def value_and_grad(f: Callable, mode: str = "reverse") -> Callable:
    """``x -> (f(x), df/dx)`` for a scalar ``f`` of a pytree ``x``; the gradient has
    ``x``'s structure, whichever the mode."""
    if mode == "reverse":
        return jax.value_and_grad(f)
    if mode == "forward":
        return _value_and_jacfwd(f)
    raise InputError(f"gradient mode must be one of {', '.join(MODES)}, got {mode!r}")


def _value_and_jacfwd(f: Callable) -> Callable:
    def vg(x):
        flat, unravel = ravel_pytree(x)

        def along(t):
            return jax.jvp(lambda v: f(unravel(v)), (flat,), (t,))

        # The primal does not depend on the tangent, so vmap leaves it unbatched: one
        # primal pass, one batched tangent per parameter.
        value, slopes = jax.vmap(along, out_axes=(None, 0))(jnp.eye(flat.size, dtype=flat.dtype))
        return value, unravel(slopes)

    return vg
