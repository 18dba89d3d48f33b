r"""Kuramoto phase oscillators: the phase model with unit amplitudes and no amplitude
or offset dynamics (its special case ``r_j = 1``, see ``phase.py``).

.. math::

   \dot\phi_i = \omega_i + \sum_j w_{ij} \sin(\phi_j - \phi_i - \varphi_{ij}),
   \qquad \theta_i = \sin\phi_i

Two oscillators with ``w_12 = w_21 = K`` and no bias lock iff
``|omega_2 - omega_1| <= 2 K``, at ``phi_2 - phi_1 = arcsin((omega_2 - omega_1) / 2K)``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax.numpy as jnp


class Params(NamedTuple):
    """Shapes for N oscillators.

    Attributes:
      omega: (N,) natural frequencies, rad/s.
      w: (N, N) coupling strengths K_ij, 1/s; ``w[i, j]`` is the influence of j on i.
      phi: (N, N) phase biases, rad.
    """

    omega: Any
    w: Any
    phi: Any


# Shape of each Params field for N units ("n": (N,), "nn": (N, N), "": scalar), for params files.
PARAM_SHAPES = {"omega": "n", "w": "nn", "phi": "nn"}
POSITIVE = ()  # fields that must be > 0 (time constants, rates)


class State(NamedTuple):
    phi: Any  # (N,) phases, rad


def derivative(params: Params, state: State) -> State:
    diff = state.phi[None, :] - state.phi[:, None] - params.phi
    return State(phi=params.omega + jnp.sum(params.w * jnp.sin(diff), axis=1))


def output(state: State):
    """Unit-amplitude set-points sin(phi), rad."""
    return jnp.sin(state.phi)


def phase(state):
    """The oscillators' phases, rad (for run files and phase plots)."""
    return state.phi


def shift(state, delta):
    """Phases moved so that the first oscillator's is ``delta``."""
    return state._replace(phi=state.phi - state.phi[0] + delta)


def set_phase(state, phi):
    return state._replace(phi=phi)
