r"""Coupled Hopf oscillators (Righetti & Ijspeert 2006, "Programmable central pattern
generators"), written in complex form ``z = x + i y``:

.. math::

   \dot z_i = \left(\gamma (\mu_i - |z_i|^2) + i \omega_i\right) z_i
              + \sum_j w_{ij} e^{-i \varphi_{ij}} z_j

Uncoupled, every orbit leaves the origin for the limit cycle ``|z| = sqrt(mu)``
(``mu`` is the amplitude squared, rad^2) and turns at ``omega`` rad/s. The coupling
rotates the sender's state by ``-varphi_ij``, so, as in the phase model, ``w[i, j]``
pulls ``arg z_j - arg z_i`` towards ``varphi[i, j]`` (in phase terms it adds
``w_ij (r_j / r_i) sin(phi_j - phi_i - varphi_ij)`` to ``dphi_i/dt``).
The output is ``x``, the joint set-point in rad.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax.numpy as jnp


class Params(NamedTuple):
    """Shapes for N oscillators.

    Attributes:
      mu: (N,) squared amplitude of the limit cycle, rad^2.
      omega: (N,) angular frequency, rad/s.
      gamma: () convergence rate towards the limit cycle, 1/(rad^2 s).
      w: (N, N) coupling weights, 1/s; ``w[i, j]`` is the influence of j on i.
      phi: (N, N) phase biases, rad.
    """

    mu: Any
    omega: Any
    gamma: Any
    w: Any
    phi: Any


# Shape of each Params field for N units ("n": (N,), "nn": (N, N), "": scalar), for params files.
PARAM_SHAPES = {"mu": "n", "omega": "n", "gamma": "", "w": "nn", "phi": "nn"}
POSITIVE = ("gamma",)  # fields that must be > 0 (time constants, rates)


class State(NamedTuple):
    """The oscillator's Cartesian state, each (N,), rad."""

    x: Any
    y: Any


def derivative(params: Params, state: State) -> State:
    x, y = state.x, state.y
    radial = params.gamma * (params.mu - (x * x + y * y))
    # Sender j rotated by -phi_ij: (cos p x_j + sin p y_j, cos p y_j - sin p x_j).
    c, s = jnp.cos(params.phi), jnp.sin(params.phi)
    cx = jnp.sum(params.w * (c * x[None, :] + s * y[None, :]), axis=1)
    cy = jnp.sum(params.w * (c * y[None, :] - s * x[None, :]), axis=1)
    return State(x=radial * x - params.omega * y + cx, y=radial * y + params.omega * x + cy)


def output(state: State):
    """Joint set-points, rad."""
    return state.x


def phase(state):
    """The oscillators' phases, rad (for run files and phase plots)."""
    return jnp.arctan2(state.y, state.x)


def shift(state, delta):
    """Every oscillator rotated by one angle, so that the first one's phase is
    ``delta``: radii and relative phases kept. A rotation, not a square root, so its
    gradient is finite even for an oscillator at the origin."""
    a = delta - jnp.arctan2(state.y[0], state.x[0])
    c, s = jnp.cos(a), jnp.sin(a)
    return State(x=c * state.x - s * state.y, y=s * state.x + c * state.y)


def set_phase(state, phi):
    """The same radii at phases ``phi``."""
    r = jnp.hypot(state.x, state.y)
    return State(x=r * jnp.cos(phi), y=r * jnp.sin(phi))
