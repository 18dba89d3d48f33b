"""The search harness: one module per method (gradient, cmaes and sep_cmaes, hybrid,
random_search), the rule behind ``method = "auto"`` (auto), the search space (bounds by
reparametrisation, tied entries), objectives by robot, early stopping (stopping), and the
loop with checkpoints (harness)."""

from cpgjax.optim import auto, cmaes, gradient, harness, hybrid, objective, random_search, space, stopping
from cpgjax.optim.harness import Progress, Result, RunStore, search
from cpgjax.optim.methods import Evaluated, Evaluator, Method
from cpgjax.optim.objective import Objective
from cpgjax.optim.space import Space, Variable

__all__ = [
    "Evaluated",
    "Evaluator",
    "Method",
    "Objective",
    "Progress",
    "Result",
    "RunStore",
    "Space",
    "Variable",
    "auto",
    "cmaes",
    "gradient",
    "harness",
    "hybrid",
    "objective",
    "random_search",
    "search",
    "space",
    "stopping",
]
