"""Oscillator and neuron models, one module each, behind one interface.

Each module provides ``Params`` and ``State`` (NamedTuple pytrees), ``output(state)``
(joint set-points or the neuron's membrane variable) and either
``derivative(params, state)`` (an ODE, integrated by :mod:`cpgjax.integrate`) or
``step(params, state)`` (a discrete map, one iteration per network step).
:data:`MODELS` names them for :mod:`cpgjax.network`.

Models with a phase variable also provide ``phase(state)`` (rad, (N,)),
``shift(state, delta)`` (the state moved along its cycle so that the first unit's
phase is ``delta``, the others kept relative to it: how the simulator spreads its
starts over the cycle) and ``set_phase(state, phi)`` (the same amplitudes at phases
``phi``). :func:`model_of` tells a pytree's model by its type, so the simulator needs
no extra argument to run any of them.
"""

from cpgjax.oscillators import hopf, kuramoto, leaky, matsuoka, phase, rulkov

MODELS = {"phase": phase, "kuramoto": kuramoto, "hopf": hopf, "matsuoka": matsuoka, "leaky": leaky, "rulkov": rulkov}


def model_of(tree) -> str:
    """The model name of a Params or State pytree (each model has its own NamedTuples)."""
    for name, m in MODELS.items():
        if isinstance(tree, (m.Params, m.State)):
            return name
    raise TypeError(f"not a model's Params or State: {type(tree).__name__}")


def has_phase(module) -> bool:
    """True for models whose state has a phase the simulator can shift its starts by."""
    return hasattr(module, "shift")


def is_map(module) -> bool:
    """True for a discrete map (its own ``step``), False for an ODE (``derivative``)."""
    return not hasattr(module, "derivative")


__all__ = ["MODELS", "has_phase", "hopf", "is_map", "kuramoto", "leaky", "matsuoka", "model_of", "phase", "rulkov"]
