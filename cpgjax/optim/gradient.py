"""Batched multi-start gradient ascent with an optax optimiser.

Each member of the population follows its own optimiser state (the optax update
is vmapped), so a member that is restarted gets a fresh state without disturbing
the others. A member whose value or gradient is not finite (contact dynamics can
blow up, see notes/mjx.md) takes no step and is restarted at a uniform draw in
the box; ``Evaluated.n_bad`` counts them so the log can say so.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import optax

from cpgjax.errors import JobError
from cpgjax.optim.methods import Evaluated, Evaluator, Method
from cpgjax.optim.space import Space, project, sample_uniform

# Optimisers a job may name; each takes ``learning_rate`` as its first argument.
OPTIMIZERS = ("adam", "adamw", "sgd", "rmsprop", "lion", "adabelief", "nadam", "radam", "yogi", "adagrad", "lamb", "novograd", "amsgrad")
SCHEDULES = ("constant", "cosine", "exponential", "warmup_cosine")


class GradientConfig(NamedTuple):
    """Attributes:
    optimizer: an optax optimiser name (see :data:`OPTIMIZERS`).
    learning_rate: peak step size in the space's coordinates (logits of the unit box
      for ``reparam``, fractions of each range for ``project``).
    schedule: learning-rate schedule over ``schedule_steps`` iterations.
    schedule_steps: length of the schedule, normally the job's iteration budget.
    end_fraction: the final learning rate as a fraction of the peak (cosine, exponential).
    warmup_steps: iterations of linear warm-up (warmup_cosine).
    clip_norm: per-member global gradient norm clip (0 disables); contact gradients
      reach 1e6 and more.
    options: extra keyword arguments for the optimiser (``b1``, ``momentum``, ...).
    """

    optimizer: str = "adam"
    learning_rate: float = 0.1
    schedule: str = "cosine"
    schedule_steps: int = 100
    end_fraction: float = 0.1
    warmup_steps: int = 0
    clip_norm: float = 10.0
    options: tuple[tuple[str, Any], ...] = ()


class GradientState(NamedTuple):
    z: jax.Array  # (P, dim)
    opt_state: Any  # optax state, every leaf with a leading P axis
    restarts: jax.Array  # () total restarted members so far


def make_schedule(cfg: GradientConfig) -> optax.Schedule:
    lr, n = cfg.learning_rate, max(int(cfg.schedule_steps), 1)
    if cfg.schedule == "constant":
        return optax.constant_schedule(lr)
    if cfg.schedule == "cosine":
        return optax.cosine_decay_schedule(lr, decay_steps=n, alpha=cfg.end_fraction)
    if cfg.schedule == "exponential":
        return optax.exponential_decay(lr, transition_steps=n, decay_rate=cfg.end_fraction)
    if cfg.schedule == "warmup_cosine":
        warm = min(int(cfg.warmup_steps), n - 1)
        return optax.warmup_cosine_decay_schedule(0.0, lr, warm, n, end_value=lr * cfg.end_fraction)
    raise JobError(f"unknown schedule '{cfg.schedule}' (choose from {', '.join(SCHEDULES)})")


def make_optimizer(cfg: GradientConfig) -> optax.GradientTransformation:
    if cfg.optimizer not in OPTIMIZERS:
        raise JobError(f"unknown optimizer '{cfg.optimizer}' (choose from {', '.join(OPTIMIZERS)})")
    try:
        opt = getattr(optax, cfg.optimizer)(make_schedule(cfg), **dict(cfg.options))
    except TypeError as err:
        raise JobError(f"optimizer '{cfg.optimizer}': {err}") from None
    if cfg.clip_norm > 0:
        opt = optax.chain(optax.clip_by_global_norm(cfg.clip_norm), opt)
    return opt


def _where_member(bad, a, b):
    """Per member (leading axis), a where bad else b; scalars (shared counters) stay b."""
    if getattr(b, "ndim", 0) == 0:
        return b
    return jnp.where(bad.reshape(bad.shape + (1,) * (b.ndim - 1)), a, b)


def make(cfg: GradientConfig, space: Space) -> Method:
    """The method; its learning rate is ``hyper`` (an argument of the compiled step, so
    runs that differ only in it share one program: a learning-rate sweep compiles once)."""
    return _make(cfg, space)._replace(hyper={"learning_rate": cfg.learning_rate},
                                      bind=lambda h: _make(cfg._replace(learning_rate=h["learning_rate"]), space))


def _make(cfg: GradientConfig, space: Space) -> Method:
    opt = make_optimizer(cfg)

    def init(key, z0) -> GradientState:
        del key
        return GradientState(z=z0, opt_state=jax.vmap(opt.init)(z0), restarts=jnp.zeros((), jnp.int32))

    def step(state: GradientState, key, ev: Evaluator):
        f, g = ev.value_and_grad(state.z)
        bad = ~jnp.isfinite(f) | ~jnp.all(jnp.isfinite(g), axis=-1)
        # optax minimises; we maximise, and a bad member must not poison its moments.
        g = jnp.where(bad[:, None], 0.0, -g)
        updates, opt_state = jax.vmap(opt.update)(g, state.opt_state, state.z)
        z = project(space, optax.apply_updates(state.z, updates))
        bad = bad | ~jnp.all(jnp.isfinite(z), axis=-1)
        fresh = sample_uniform(space, key, z.shape[0]).astype(z.dtype)
        fresh_opt = jax.vmap(opt.init)(fresh)
        z = jnp.where(bad[:, None], fresh, z)
        opt_state = jax.tree.map(lambda a, b: _where_member(bad, a, b), fresh_opt, opt_state)
        n_bad = jnp.sum(bad).astype(jnp.int32)
        new = GradientState(z=z, opt_state=opt_state, restarts=state.restarts + n_bad)
        return new, Evaluated(z=state.z, f=jnp.where(jnp.isfinite(f), f, -jnp.inf), n_bad=n_bad)

    return Method("gradient", init, step)
