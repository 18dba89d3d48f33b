"""Oscillator and neuron models, one module each, behind one interface.

Each module provides ``Params`` and ``State`` (NamedTuple pytrees), ``output(state)``
(joint set-points or the neuron's membrane variable) and either
``derivative(params, state)`` (an ODE, integrated by :mod:`cpgjax.integrate`) or
``step(params, state)`` (a discrete map, one iteration per network step).
:data:`MODELS` names them for :mod:`cpgjax.network`.
"""

from cpgjax.oscillators import hopf, kuramoto, leaky, matsuoka, phase, rulkov

MODELS = {"phase": phase, "kuramoto": kuramoto, "hopf": hopf, "matsuoka": matsuoka, "leaky": leaky, "rulkov": rulkov}


def is_map(module) -> bool:
    """True for a discrete map (its own ``step``), False for an ODE (``derivative``)."""
    return not hasattr(module, "derivative")


__all__ = ["MODELS", "hopf", "is_map", "kuramoto", "leaky", "matsuoka", "phase", "rulkov"]
