r"""Rulkov's map neuron (Rulkov 2002, Phys. Rev. E 65, 041922, his first map), a
discrete model: one network step is one iteration, whatever ``dt`` (which only
labels time; Rulkov reads one iteration as about 0.5 ms).

.. math::

   x_{n+1} = \frac{\alpha}{1 + x_n^2} + y_n + \beta^e I_n, \qquad
   y_{n+1} = y_n - \mu (x_n - \sigma - \sigma^e I_n)

``x`` is the fast (membrane) variable, ``y`` the slow one (``mu`` about 0.001).
``alpha`` sets the fast map's shape (bursting needs alpha > 4) and ``sigma`` the
excitation. The input ``I`` of neuron i is its synaptic current
``sum_j g_ij H(x_j) (x_rp_ij - x_i)``, Rulkov's chemical synapse, with a steep
sigmoid ``H`` in place of his step at threshold ``x_th`` so that gradients exist.
An inhibitory synapse has a reversal potential ``x_rp`` below the resting ``x``.
The output is ``x``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

SPIKE_SLOPE = 0.02  # width of the smoothed spike indicator H, in units of x


class Params(NamedTuple):
    """Shapes for N neurons, all dimensionless.

    Attributes:
      alpha: (N,) nonlinearity of the fast map.
      mu: (N,) rate of the slow variable.
      sigma: (N,) excitation (tonic input to the slow variable).
      beta_e: () gain of the synaptic current into x.
      sigma_e: () gain of the synaptic current into the slow variable.
      g: (N, N) synaptic conductances, ``g[i, j]`` from j to i.
      x_rp: (N, N) synaptic reversal potentials.
      x_th: () presynaptic threshold for a spike.
    """

    alpha: Any
    mu: Any
    sigma: Any
    beta_e: Any
    sigma_e: Any
    g: Any
    x_rp: Any
    x_th: Any


# Shape of each Params field for N units ("n": (N,), "nn": (N, N), "": scalar), for params files.
PARAM_SHAPES = {"alpha": "n", "mu": "n", "sigma": "n", "beta_e": "", "sigma_e": "", "g": "nn", "x_rp": "nn", "x_th": ""}
POSITIVE = ("mu",)  # fields that must be > 0 (time constants, rates)


class State(NamedTuple):
    """Fast (x) and slow (y) variables, each (N,)."""

    x: Any
    y: Any


def synaptic_current(params: Params, x):
    pre = jax.nn.sigmoid((x - params.x_th) / SPIKE_SLOPE)
    return jnp.sum(params.g * pre[None, :] * (params.x_rp - x[:, None]), axis=1)


def step(params: Params, state: State) -> State:
    """One iteration of the map (the model's own step rule, not an ODE)."""
    x, y = state.x, state.y
    i_syn = synaptic_current(params, x)
    x_new = params.alpha / (1.0 + x * x) + y + params.beta_e * i_syn
    y_new = y - params.mu * (x - params.sigma - params.sigma_e * i_syn)
    return State(x=x_new, y=y_new)


def output(state: State):
    """The fast variable x."""
    return state.x
