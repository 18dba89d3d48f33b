"""What a rollout achieved, from the simulator's outputs only (:class:`cpgjax.sim.SimOut`).

Every function takes one rollout's outputs (arrays with a leading time axis) and
returns a scalar; vmap them for batches. All are differentiable except :func:`fell`.
Signs: x forward, y left, yaw counter-clockwise seen from above (right-hand rule
about +z), so a clockwise turn has a negative ``yaw_change``.
"""

from __future__ import annotations

import jax.numpy as jnp

GRAVITY = 9.81  # m/s^2


def _wrap(angle):
    return jnp.mod(angle + jnp.pi, 2 * jnp.pi) - jnp.pi


def _heading0(out):
    h = out.heading[0]
    return jnp.stack([jnp.cos(h), jnp.sin(h)])


def forward_progress(out):
    """Displacement of the torso along its initial heading, m."""
    d = out.pos[-1, :2] - out.pos[0, :2]
    return jnp.dot(d, _heading0(out))


def lateral_drift(out):
    """Displacement to the left of the initial heading, m."""
    d = out.pos[-1, :2] - out.pos[0, :2]
    u = _heading0(out)
    return u[0] * d[1] - u[1] * d[0]


def yaw_change(out):
    """Total heading change, rad, unwrapped (sums per-step increments, so several
    turns add up); positive is counter-clockwise."""
    return jnp.sum(_wrap(jnp.diff(out.heading)))


def fell(out, up_z_min: float = 0.5):
    """True if the torso's up axis ever tipped below ``up_z_min`` (z component)."""
    return jnp.any(out.up_z < up_z_min)


def energy(out, dt):
    """Mechanical work of the actuators, J (|torque x joint speed| integrated over
    CPG steps of ``dt`` s)."""
    return jnp.sum(out.power) * dt


def cost_of_transport(out, mass, dt, eps: float = 1e-4):
    """Energy per weight per distance travelled (dimensionless); ``eps`` m keeps a robot
    that stands still finite."""
    d = jnp.linalg.norm(out.pos[-1, :2] - out.pos[0, :2])
    return energy(out, dt) / (mass * GRAVITY * jnp.maximum(d, eps))


def metrics(out, mass, dt, up_z_min: float = 0.5) -> dict:
    """All of the above for one rollout."""
    return {
        "forward_m": forward_progress(out),
        "lateral_m": lateral_drift(out),
        "yaw_rad": yaw_change(out),
        "fell": fell(out, up_z_min),
        "energy_j": energy(out, dt),
        "cost_of_transport": cost_of_transport(out, mass, dt),
    }


# Optimisation objectives: higher is better (an optimiser maximises them).
OBJECTIVES = {
    "forward": lambda m: m["forward_m"],
    "backward": lambda m: -m["forward_m"],
    "turn_cw": lambda m: -m["yaw_rad"],
    "turn_ccw": lambda m: m["yaw_rad"],
}
