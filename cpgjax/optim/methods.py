"""What every search method looks like to the harness.

A method is a pair of pure functions over its own NamedTuple state (optax's
habit): ``init(key, z0) -> state`` and ``step(state, key, ev) -> (state,
Evaluated)``. ``z0`` is the (P, dim) starting population in the space's
unconstrained coordinates; ``ev`` is the harness's batched objective (sharded
over devices), so a method never knows how many devices there are.
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple

import jax


class Evaluated(NamedTuple):
    """The points a step evaluated and what they scored.

    Attributes:
      z: (P, dim) the points.
      f: (P,) objective values, higher is better; ``-inf`` where not finite.
      n_bad: () how many members were repaired or restarted for a non-finite value
        or gradient in this step.
    """

    z: jax.Array
    f: jax.Array
    n_bad: jax.Array


class Evaluator(NamedTuple):
    """Batched objective over (P, dim) coordinates.

    Attributes:
      value: z -> f, (P,).
      value_and_grad: z -> (f, df/dz), (P,) and (P, dim).
    """

    value: Callable[[jax.Array], jax.Array]
    value_and_grad: Callable[[jax.Array], tuple[jax.Array, jax.Array]]


class Method(NamedTuple):
    name: str
    init: Callable[[jax.Array, jax.Array], Any]
    step: Callable[[Any, jax.Array, Evaluator], tuple[Any, Evaluated]]
    # How many objective evaluations (forward rollouts) one step costs per member.
    evals_per_member: int = 1
    # True: every state leaf with a leading population axis is sharded over devices;
    # False: the state is one distribution (CMA-ES) and lives replicated.
    member_state: bool = True
    # Settings that enter the compiled step as arguments, not constants (a dict of
    # numbers, e.g. the gradient's learning rate), and ``bind(hyper) -> Method``, the same
    # method with them traced: runs that differ only there share one compiled program
    # (a learning-rate sweep compiles once). None: the method has none.
    hyper: Any = None
    bind: Callable[[Any], Method] | None = None
