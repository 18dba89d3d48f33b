r"""Matsuoka half-centre oscillators (Matsuoka 1985, 1987): two neurons that inhibit
each other, each with self-adaptation.

.. math::

   \tau \dot u_k = -u_k - \beta v_k - w_{inh}\, y_{\bar k} + s + \sum_j c_{ij} y_{k,j},
   \qquad \tau' \dot v_k = -v_k + y_k, \qquad y_k = \max(0, u_k)

for the two neurons ``k = 1, 2`` of each oscillator (``\bar k`` the other one); the
output is ``y_1 - y_2``. ``c[i, j]`` couples oscillator j's neuron k into oscillator
i's neuron k (positive excites, pulling towards in-phase; negative inhibits).

Matsuoka (2011, "Analysis of a neural oscillator", Biol. Cybern. 104:297)
approximates the frequency by

.. math::  \omega \approx \frac{1}{\tau'} \sqrt{\frac{(\tau + \tau')\beta - \tau w_{inh}}{\tau w_{inh}}}

which is exact at the Hopf onset ``w_inh = 1 + tau / tau'`` (see :func:`frequency`).
The frequency does not depend on ``s``; the amplitude is proportional to it.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax.numpy as jnp


class Params(NamedTuple):
    """Shapes for N oscillators (2N neurons). Dimensionless activities, times in s.

    Attributes:
      tau: (N,) membrane time constant, s.
      tau_a: (N,) adaptation time constant tau', s.
      beta: (N,) adaptation gain.
      w_inh: (N,) mutual inhibition between the two neurons.
      s: (N,) tonic drive of both neurons.
      c: (N, N) coupling between oscillators (see the module docstring).
    """

    tau: Any
    tau_a: Any
    beta: Any
    w_inh: Any
    s: Any
    c: Any


# Shape of each Params field for N units ("n": (N,), "nn": (N, N), "": scalar), for params files.
PARAM_SHAPES = {"tau": "n", "tau_a": "n", "beta": "n", "w_inh": "n", "s": "n", "c": "nn"}
POSITIVE = ("tau", "tau_a")  # fields that must be > 0 (time constants, rates)


class State(NamedTuple):
    """Membrane (u) and adaptation (v) states of neurons 1 and 2, each (N,)."""

    u1: Any
    u2: Any
    v1: Any
    v2: Any


def derivative(params: Params, state: State) -> State:
    y1, y2 = jnp.maximum(state.u1, 0.0), jnp.maximum(state.u2, 0.0)
    p = params
    du1 = (-state.u1 - p.beta * state.v1 - p.w_inh * y2 + p.s + p.c @ y1) / p.tau
    du2 = (-state.u2 - p.beta * state.v2 - p.w_inh * y1 + p.s + p.c @ y2) / p.tau
    return State(u1=du1, u2=du2, v1=(y1 - state.v1) / p.tau_a, v2=(y2 - state.v2) / p.tau_a)


def output(state: State):
    """y1 - y2 (flexor minus extensor), in the units of ``s``."""
    return jnp.maximum(state.u1, 0.0) - jnp.maximum(state.u2, 0.0)


def frequency(tau, tau_a, beta, w_inh):
    """Matsuoka's (2011) approximation of the angular frequency, rad/s."""
    return jnp.sqrt(((tau + tau_a) * beta - tau * w_inh) / (tau * w_inh)) / tau_a
