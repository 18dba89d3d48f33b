"""CMA-ES baseline: evosax's ``CMA_ES`` (the library's, not ours) on the same space, and
evosax's separable CMA-ES (``Sep_CMA_ES``, Ros & Hansen 2008: a diagonal covariance,
O(dim) per sample instead of O(dim^2), learning rates that scale to hundreds of
variables) as ``sep_cmaes``, for high-dimensional networks.

It searches the same coordinates as the gradient method: with ``reparam`` every
sample is inside the bounds; with ``project`` a sample outside is scored (and
decoded) at the nearest point of the box, and CMA-ES is told the sample itself. evosax minimises: fitness is ``-f``, and a non-finite value
gets a large finite fitness so that it ranks last without turning the update NaN.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from evosax.algorithms import CMA_ES, Sep_CMA_ES

from cpgjax.optim.methods import Evaluated, Evaluator, Method
from cpgjax.optim.space import Space

_WORST = 1e30
# The distribution's mean starts at most this far out in z. A start value on a bound sits
# at z = +-9.2 under ``reparam`` (space._EDGE), where sigma 1 moves it by 1e-3 of its
# range: that coordinate would be frozen for the run. sigmoid(3) = 0.953, so the mean
# starts within 5 % of the range from the bound and every coordinate is searched.
MEAN_LIMIT = 3.0


class CMAESConfig(NamedTuple):
    """Attributes:
    sigma: initial step size in z coordinates (1 is about a third of the box around its middle).
    """

    sigma: float = 1.0


class CMAESState(NamedTuple):
    es: Any  # evosax's CMA-ES state (a pytree)


# Method name -> evosax class.
ALGORITHMS = {"cmaes": CMA_ES, "sep_cmaes": Sep_CMA_ES}


def make(cfg: CMAESConfig, space: Space, population: int, name: str = "cmaes") -> Method:
    es = ALGORITHMS[name](population_size=population, solution=jnp.zeros(space.dim))
    # evosax computes its defaults op by op: about 40 programs of one operation each, a
    # second of every run's start-up on a CPU. Traced, they are one program.
    es_params = jax.jit(lambda: es.default_params.replace(std_init=jnp.asarray(cfg.sigma)))()

    def init(key, z0) -> CMAESState:
        # The distribution starts at the population's first member, the start gait (its
        # coordinates on a bound pulled just inside, MEAN_LIMIT; a no-op for ``project``'s
        # unit box).
        return CMAESState(es.init(key, jnp.clip(z0[0], -MEAN_LIMIT, MEAN_LIMIT), es_params))

    def step(state: CMAESState, key, ev: Evaluator):
        k_ask, k_tell = jax.random.split(key)
        z, es_state = es.ask(k_ask, state.es, es_params)
        f = ev.value(z)
        ok = jnp.isfinite(f)
        es_state, _ = es.tell(k_tell, z, jnp.where(ok, -f, _WORST), es_state, es_params)
        return CMAESState(es_state), Evaluated(z=z, f=jnp.where(ok, f, -jnp.inf), n_bad=jnp.sum(~ok).astype(jnp.int32))

    return Method(name, init, step, member_state=False)
