r"""Leaky-integrator neurons with adaptation, excitatory and inhibitory synapses and
synaptic gating (the non-spiking neurons of Klein et al.'s leg controller in the
seed; the rate form of Skinner et al. 1994's half-centre).

.. math::

   \tau_i \dot v_i = -v_i + I_i - b_i a_i + \sum_j g_{ij} w_{ij} s_j(v_j),
   \qquad \tau_{a,i} \dot a_i = -a_i + s_i(v_i)

   s_i(v) = 1 / (1 + e^{-(v - \vartheta_i) / k_i})

``w[i, j]`` is the synapse from j to i: positive excites, negative inhibits.
``gate[i, j]`` multiplies it: a context input, 1 lets the synapse through, 0 shuts
it (the gating of the seed's Klein et al. figure; a switch or an optimiser sets it).
``theta`` is the synaptic threshold: in a half-centre with mutual inhibition a high
threshold gives *release* (the active cell's adaptation pulls it below threshold,
freeing the other) and a low one *escape* (the inhibited cell's adaptation decays
until it fires despite the inhibition), in Skinner et al.'s terms. ``b = 0``
removes adaptation. The output is the membrane state ``v``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax


class Params(NamedTuple):
    """Shapes for N neurons. Activities are dimensionless, times in s.

    Attributes:
      tau: (N,) membrane time constant, s.
      tau_a: (N,) adaptation time constant, s.
      b: (N,) adaptation gain.
      I: (N,) input current (tonic drive).
      theta: (N,) synaptic threshold.
      k: (N,) slope of the synaptic sigmoid (smaller is steeper).
      w: (N, N) synaptic weights, ``w[i, j]`` from j to i.
      gate: (N, N) gating of each synapse, in [0, 1].
    """

    tau: Any
    tau_a: Any
    b: Any
    I: Any
    theta: Any
    k: Any
    w: Any
    gate: Any


# Shape of each Params field for N units ("n": (N,), "nn": (N, N), "": scalar), for params files.
PARAM_SHAPES = {"tau": "n", "tau_a": "n", "b": "n", "I": "n", "theta": "n", "k": "n", "w": "nn", "gate": "nn"}
POSITIVE = ("tau", "tau_a", "k")  # fields that must be > 0 (time constants, rates)


class State(NamedTuple):
    """Membrane (v) and adaptation (a) states, each (N,)."""

    v: Any
    a: Any


def activity(params: Params, v):
    """Synaptic output s(v) in (0, 1)."""
    return jax.nn.sigmoid((v - params.theta) / params.k)


def derivative(params: Params, state: State) -> State:
    s = activity(params, state.v)
    syn = (params.gate * params.w) @ s
    dv = (-state.v + params.I - params.b * state.a + syn) / params.tau
    return State(v=dv, a=(s - state.a) / params.tau_a)


def output(state: State):
    """Membrane states v."""
    return state.v
