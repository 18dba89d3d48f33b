r"""Amplitude-controlled phase oscillators (Crespi et al. 2008; the seed's eqs. 1-4).

.. math::

   \dot\phi_i = \omega_i + \sum_j w_{ij} r_j \sin(\phi_j - \phi_i - \varphi_{ij})

   \ddot r_i = a_r \left(\tfrac{a_r}{4}(R_i - r_i) - \dot r_i\right), \quad
   \ddot x_i = a_x \left(\tfrac{a_x}{4}(X_i - x_i) - \dot x_i\right)

   \theta_i = x_i + r_i \sin\phi_i

The amplitude and offset equations are critically damped (double pole at
``-a/2``), so r and x reach R and X without overshoot. The output uses a sine, as
the seed does, rather than Crespi's cosine: zero offset then means the hexapod's
neutral posture.
"""

from __future__ import annotations

import jax.numpy as jnp

from cpgjax.params import CPGParams, CPGState

Params, State = CPGParams, CPGState  # the interface's names for this model's pytrees


def phase_rate(params: CPGParams, state: CPGState):
    """dphi/dt, (N,). ``diff[i, j] = phi_j - phi_i - phi_bias[i, j]``."""
    diff = state.phi[None, :] - state.phi[:, None] - params.phi
    return params.omega + jnp.sum(params.w * state.r[None, :] * jnp.sin(diff), axis=1)


def derivative(params: CPGParams, state: CPGState) -> CPGState:
    """Time derivative of the state, as a CPGState of rates."""
    ddr = params.a_r * (params.a_r / 4 * (params.R - state.r) - state.dr)
    ddx = params.a_x * (params.a_x / 4 * (params.X - state.x) - state.dx)
    return CPGState(phi=phase_rate(params, state), r=state.dr, dr=ddr, x=state.dx, dx=ddx)


def output(state: CPGState):
    """Joint set-points theta_i, rad."""
    return state.x + state.r * jnp.sin(state.phi)


def phase(state):
    """The oscillators' phases, rad (for run files and phase plots)."""
    return state.phi


def shift(state, delta):
    """Phases moved so that the first oscillator's is ``delta``; amplitudes kept."""
    return state._replace(phi=state.phi - state.phi[0] + delta)


def set_phase(state, phi):
    return state._replace(phi=phi)
