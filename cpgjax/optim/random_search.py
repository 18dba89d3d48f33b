"""Random search baseline: uniform draws in the box, the first batch being the starting
population (so it sees the start gait too, as the other methods do)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from cpgjax.optim.methods import Evaluated, Evaluator, Method
from cpgjax.optim.space import Space, sample_uniform


class RandomState(NamedTuple):
    z: jax.Array  # (P, dim) the batch the next step evaluates


def make(space: Space) -> Method:
    def init(key, z0) -> RandomState:
        del key
        return RandomState(z0)

    def step(state: RandomState, key, ev: Evaluator):
        f = ev.value(state.z)
        ok = jnp.isfinite(f)
        nxt = sample_uniform(space, key, state.z.shape[0]).astype(state.z.dtype)
        return RandomState(nxt), Evaluated(z=state.z, f=jnp.where(ok, f, -jnp.inf), n_bad=jnp.sum(~ok).astype(jnp.int32))

    return Method("random", init, step)
