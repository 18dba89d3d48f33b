"""Hybrid search: CMA-ES for the global search, then gradient refinement of the best
points it found, on one budget.

Iterations ``0 .. switch-1`` are CMA-ES (evosax, :mod:`cpgjax.optim.cmaes`); the
hybrid keeps an archive of the ``population`` best points CMA-ES has evaluated. From
iteration ``switch`` on, those points are the members of the gradient method
(:mod:`cpgjax.optim.gradient`: per-member optax steps, non-finite members restarted),
whose schedule spans the remaining iterations. Both phases evaluate ``population``
members per iteration, so an iteration costs the same forward simulator steps in
either phase; a gradient evaluation is counted at its forward steps, as the gradient
method counts it (its backward pass is wall time, which the benchmarks measure).

Coordinates: the hybrid searches the unit box (the space's ``project`` mode), which is
what the projected gradient needs to reach optima on a bound. CMA-ES samples logits
``y`` and is scored at ``sigmoid(y)``: exactly what it sees with ``reparam`` (every
sample inside the box, no flat clipped faces, which stalled it in a test).

The phase is the iteration counter in the state (a leaf, so it is checkpointed and a
resumed run switches at the same iteration).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from cpgjax.errors import JobError
from cpgjax.optim import cmaes, gradient
from cpgjax.optim.methods import Evaluated, Evaluator, Method
from cpgjax.optim.space import _EDGE, Space


class HybridConfig(NamedTuple):
    """Attributes:
    switch: CMA-ES iterations before the gradient phase (>= 1).
    sigma: CMA-ES's initial step size in logit units (1 is about a quarter of each range).
    gradient: the refinement's settings; its ``schedule_steps`` should be the iterations
      left after ``switch``.
    """

    switch: int
    sigma: float = 1.0
    gradient: gradient.GradientConfig = gradient.GradientConfig(learning_rate=0.05)


class HybridState(NamedTuple):
    i: jax.Array  # () iterations done: the phase
    cma: cmaes.CMAESState
    elite_z: jax.Array  # (P, dim) the best points CMA-ES evaluated, unit box
    elite_f: jax.Array  # (P,) their values
    grad: gradient.GradientState


def _logit(u):
    u = jnp.clip(u, _EDGE, 1 - _EDGE)
    return jnp.log(u) - jnp.log1p(-u)


def make(cfg: HybridConfig, space: Space, population: int) -> Method:
    """The method; the gradient phase's learning rate is ``hyper`` (as the gradient
    method's: runs that differ only in it share one compiled program)."""
    method = _make(cfg, space, population)
    rebind = lambda h: _make(cfg._replace(gradient=cfg.gradient._replace(learning_rate=h["learning_rate"])), space, population)
    return method._replace(hyper={"learning_rate": cfg.gradient.learning_rate}, bind=rebind)


def _make(cfg: HybridConfig, space: Space, population: int) -> Method:
    if space.mode != "project":
        raise JobError("the hybrid searches the unit box: its bounds must be kept by 'project'")
    if cfg.switch < 1:
        raise JobError(f"the hybrid needs at least one CMA-ES iteration, got switch = {cfg.switch}")
    cma = cmaes.make(cmaes.CMAESConfig(sigma=cfg.sigma), space, population)
    grad = gradient.make(cfg.gradient, space)

    def init(key, z0) -> HybridState:
        k_cma, k_grad = jax.random.split(key)
        f0 = jnp.full(z0.shape[:1], -jnp.inf, z0.dtype)
        return HybridState(jnp.zeros((), jnp.int32), cma.init(k_cma, _logit(z0)), z0, f0, grad.init(k_grad, z0))

    def explore(state: HybridState, key, ev: Evaluator):
        in_box = Evaluator(value=lambda y: ev.value(jax.nn.sigmoid(y)), value_and_grad=None)
        cma_state, e = cma.step(state.cma, key, in_box)
        z = jax.nn.sigmoid(e.z)
        # The archive: the best P of the old elites and the new samples.
        f_all = jnp.concatenate([state.elite_f, e.f])
        z_all = jnp.concatenate([state.elite_z, z])
        _, top = jax.lax.top_k(f_all, population)
        elite_z, elite_f = z_all[top], f_all[top]
        # The refinement starts from the archive as it stands when the phase changes.
        grad_state = grad.init(key, elite_z)
        return state._replace(cma=cma_state, elite_z=elite_z, elite_f=elite_f, grad=grad_state), Evaluated(z, e.f, e.n_bad)

    def refine(state: HybridState, key, ev: Evaluator):
        grad_state, e = grad.step(state.grad, key, ev)
        return state._replace(grad=grad_state), e

    def step(state: HybridState, key, ev: Evaluator):
        new, e = jax.lax.cond(state.i < cfg.switch, lambda s: explore(s, key, ev), lambda s: refine(s, key, ev), state)
        return new._replace(i=state.i + 1), e

    # CMA-ES's distribution is one replicated state; so is the rest (the archive is small).
    return Method("hybrid", init, step, member_state=False)
