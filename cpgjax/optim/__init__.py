"""The search harness: one module per method (gradient, cmaes, random_search), the search
space (bounds by reparametrisation, tied entries), objectives by robot, and the loop with
checkpoints (harness)."""

from cpgjax.optim import cmaes, gradient, harness, objective, random_search, space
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
    "cmaes",
    "gradient",
    "harness",
    "objective",
    "random_search",
    "search",
    "space",
]
