"""Oscillator models, one module each. Each provides ``derivative(params, state)``
and ``output(state)``; :data:`MODELS` names them for the network step."""

from cpgjax.oscillators import phase

MODELS = {"phase": phase}

__all__ = ["MODELS", "phase"]
