"""``method = "auto"``: which method a job runs, from the number of variables, the
population and whether the objective has a gradient.

The thresholds are where measurements put the crossover (docs/optimize.md, "Choosing
a method"); the sweep over dimension (benchmarks/dim_sweep.py) is what moves them.
"""

from __future__ import annotations

from typing import NamedTuple

# At or below this population the gradient wins: on the CPU's hexapod-forward (7
# variables) the gradient at population 2 and 4 reached the target in 16k and 32-62k
# steps, CMA-ES at 4 in 151k; at population 8 CMA-ES took 90k and the gradient 111k.
GRADIENT_MAX_POPULATION = 4
CMAES_MAX_DIM = 30
"""Up to this many variables (with a population above :data:`GRADIENT_MAX_POPULATION`
and a gradient) auto picks CMA-ES, past it the hybrid. A PLACEHOLDER between the two
dimensions measured so far: on one H100 at population 256, hexapod-forward (7
variables) had CMA-ES at 90 % of the best in 6.9-9.2x less wall time than the gradient,
with a higher best on all 3 seeds (issue 15); nothing above 21 variables is measured.
What sets it: ``benchmarks/dim_sweep.py`` on one H100 over the levels 8, 21, 53 and
131 (optimize/hexapod-forward-physical, -full-physical, -hidden-53, -hidden-131;
docs/optimize.md, "Dimension sweep"): the smallest dimension where the hybrid's (or the
gradient's) wall time to 95 % of the best, compile excluded, falls below CMA-ES's on
the mean of 3 seeds, with held-out values no worse. Set it to the largest level below
that crossover (tests/test_optim_search.py checks that the choice flips here)."""
# Past this, full CMA-ES's covariance (dim^2 entries, an eigendecomposition each
# iteration) is the wrong tool without a gradient; the separable one is built for it
# (Ros & Hansen 2008).
FULL_COVARIANCE_MAX_DIM = 100


class Choice(NamedTuple):
    method: str
    reason: str
    dim: int
    population: int
    differentiable: bool


def choose(dim: int, population: int, differentiable: bool = True) -> Choice:
    """The method for a search of ``dim`` variables with ``population`` members."""

    def pick(method: str, reason: str) -> Choice:
        return Choice(method, reason, int(dim), int(population), bool(differentiable))

    if not differentiable:
        if dim > FULL_COVARIANCE_MAX_DIM:
            return pick("sep_cmaes", f"no gradient and {dim} > {FULL_COVARIANCE_MAX_DIM} variables: separable CMA-ES")
        return pick("cmaes", f"no gradient and {dim} <= {FULL_COVARIANCE_MAX_DIM} variables: CMA-ES")
    if population <= GRADIENT_MAX_POPULATION:
        return pick("gradient", f"population {population} <= {GRADIENT_MAX_POPULATION}: too few samples for an ES, the gradient uses each member fully")
    if dim <= CMAES_MAX_DIM:
        return pick("cmaes", f"{dim} <= {CMAES_MAX_DIM} variables with population {population}: CMA-ES was faster to the target there")
    return pick("hybrid", f"{dim} > {CMAES_MAX_DIM} variables: CMA-ES for the global search, then the gradient")
