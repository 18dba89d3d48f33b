"""Water as a force model: per-link quadratic drag and buoyancy, smoothly switched on
below a water surface and beyond a pool's edge (docs/water.md says why this and not
MuJoCo's inertia-box fluid model).

For each link (a body with geometry) with centre of mass c, body-frame rotation R,
linear velocity v at c and angular velocity w, both rotated into the body frame
(v_b = R^T v, w_b = R^T w), in still water of density rho:

    F_b   = -1/2 rho Cd_k A_k v_k |v_k|           per body axis k (drag)
    tau_b = -1/2 rho Cr   K_k w_k |w_k|           per body axis k (rotational drag)
    F_up  = -rho V g                              at the link's centre of buoyancy

where A_k is the link's frontal area across axis k and K_k its rotational drag
moment, both from the box that bounds the link's geoms in its own frame (K as
MuJoCo's inertia-box model: b_k (b_i^4 + b_j^4) / 32 with box sides b), and V the
sum of its geoms' volumes. Every term is scaled by the smooth wet fraction

    s = sigmoid((surface_z - z) / width) * sigmoid((x - shore_x) / width)

of the centre of buoyancy, so forces vanish on land and gradients pass through the
surface. The forces go to ``mjx.Data.xfrc_applied`` (force and torque at each
body's centre of mass) before each physics step (``cpgjax.sim.rollout(medium=)``),
as FARMS does; they use the data's kinematics and velocities from the previous step
(one physics step of lag, 5 ms on the salamander).

The maths is plain ``jax.numpy`` over explicit arrays; only :func:`links_from_model`
reads a MuJoCo model (host side, numpy, once).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax.errors import InputError

WATER_DENSITY = 1000.0  # kg/m^3, fresh water near 20 C
DEFAULT_WIDTH = 0.01  # m: wet fraction goes 0.12 -> 0.88 over +-2 cm of the surface
# Drag coefficients along the link's own axes (x along the body in the salamander's
# frames): a streamlined body moving along its length (0.3) against a blunt one
# broadside (1.2) -- the anisotropy undulatory swimming needs for thrust. FARMS-like
# ASSUMPTIONS to tune, not measured values.
DEFAULT_CD = (0.3, 1.2, 1.2)
DEFAULT_CD_ROT = 1.0


class Water(NamedTuple):
    """Where the water is and how it pulls (all leaves may be traced or vmapped).

    Attributes:
      density: kg/m^3 (0 turns the water off smoothly: every force is proportional).
      surface_z: m, height of the water surface (world z).
      shore_x: m, the pool's edge: water lies at x > shore_x (-inf: everywhere).
      width: m, the smooth indicator's width, at the surface and at the edge.
      cd: (3,) or (B, 3) drag coefficients along each link's x, y, z axes.
      cd_rot: () or (B,) rotational drag coefficient.
      gravity: (3,) m/s^2, for buoyancy (the model's own gravity).
    """

    density: jax.Array | float = WATER_DENSITY
    surface_z: jax.Array | float = 0.0
    shore_x: jax.Array | float = -math.inf
    width: jax.Array | float = DEFAULT_WIDTH
    cd: jax.Array | tuple = DEFAULT_CD
    cd_rot: jax.Array | float = DEFAULT_CD_ROT
    gravity: jax.Array | tuple = (0.0, 0.0, -9.81)


class Links(NamedTuple):
    """The geometry the water sees, one row per link (from :func:`links_from_model`).

    Attributes:
      body: (B,) body ids (numpy: a static index).
      half: (B, 3) half sides of the box bounding the link's geoms, body frame, m.
      volume: (B,) m^3.
      centre: (B, 3) centre of buoyancy (volume-weighted geom centres), body frame, m.
    """

    body: np.ndarray
    half: jax.Array
    volume: jax.Array
    centre: jax.Array


class Medium(NamedTuple):
    """What :func:`cpgjax.sim.rollout` takes as ``medium``: the water and the links."""

    water: Water
    links: Links


def pool(links: Links, depth: float = 0.12, shore_x: float = 1.0, **water) -> Medium:
    """The standard world's water: a pool ``depth`` m deep over the flat floor (z = 0)
    beyond x = ``shore_x``; the robot walks in along +x (docs/water.md)."""
    if not (math.isfinite(depth) and depth > 0):
        raise InputError(f"pool depth must be a positive number of metres, got {depth}")
    return Medium(Water(surface_z=depth, shore_x=shore_x, **water), links)


# The worlds a robot runs in (``Robot.world`` its default; ``--world``, a job's
# ``options.world``): the flat floor (z = 0) dry, under water 20 cm deep everywhere
# (deeper than the salamander floats), or with the pool of :func:`pool` beyond x = 1 m.
WORLDS = ("ground", "water", "pool")
DEEP = 0.2  # m, the "water" world's surface


def world(name: str, links: Links) -> Medium | None:
    """The medium of a named world (None for dry ground: the rollout without media)."""
    if name == "ground":
        return None
    if name == "water":
        return Medium(Water(surface_z=DEEP), links)
    if name == "pool":
        return pool(links)
    raise InputError(f"unknown world '{name}' (choose from {', '.join(WORLDS)})")


_world = world  # world_medium's argument shadows the name


@functools.lru_cache(maxsize=16)
def world_medium(plant, world: str | None = None) -> Medium | None:
    """The :class:`Medium` of a named world (:data:`WORLDS`) for a plant's links (a
    :class:`cpgjax.sim.Plant`: its ``robot`` and ``mj_model``); None for dry ground.
    Without a name, the robot's own: a swimmer's ``water`` (:mod:`cpgjax.robots.fish3`),
    else its ``world``. Cached per plant and world (a plant hashes by identity)."""
    if world is None:
        water = getattr(plant.robot, "water", None)
        if water is not None:
            return Medium(water, links_from_model(plant.mj_model))
        world = plant.robot.world
    if world not in WORLDS:
        raise InputError(f"unknown world '{world}' (choose from {', '.join(WORLDS)})")
    return _world(world, links_from_model(plant.mj_model))


def default_medium(plant) -> Medium | None:
    """The medium the robot lives in (:func:`world_medium` without a name)."""
    return world_medium(plant)


# --------------------------------------------------------------------------- the maths


def wet_fraction(water: Water, p):
    """Smooth indicator of being in the water at world points ``p`` (..., 3): about 1
    well below the surface and beyond the edge, about 0 above it or on land."""
    below = jax.nn.sigmoid((water.surface_z - p[..., 2]) / water.width)
    beyond = jax.nn.sigmoid((p[..., 0] - water.shore_x) / water.width)
    return below * beyond


def point_velocity(cvel, xipos, root_com):
    """World angular and linear velocity at each body's centre of mass, from MuJoCo's
    com-based ``cvel`` (rows [angular, linear] at the subtree centre of the body's root)."""
    ang, lin = cvel[..., :3], cvel[..., 3:]
    return ang, lin + jnp.cross(ang, xipos - root_com)


def forces(water: Water, links: Links, xpos, xmat, xipos, ang, lin):
    """Drag and buoyancy on each link, world frame, at its centre of mass.

    Args:
      water, links: the medium.
      xpos, xmat: (B, 3), (B, 3, 3) body frame origins and rotations.
      xipos: (B, 3) centres of mass.
      ang, lin: (B, 3) world angular velocity and linear velocity at the centre of mass.

    Returns:
      (B, 6): force (N) and torque (N m), world frame, as ``xfrc_applied`` rows.
    """
    rho = water.density
    side = 2 * links.half
    bx, by, bz = side[:, 0], side[:, 1], side[:, 2]
    area = jnp.stack([by * bz, bx * bz, bx * by], -1)
    k_rot = jnp.stack([bx * (by**4 + bz**4), by * (bx**4 + bz**4), bz * (bx**4 + by**4)], -1) / 32.0
    to_body = jnp.swapaxes(xmat, -1, -2)
    v = jnp.einsum("bij,bj->bi", to_body, lin)
    w = jnp.einsum("bij,bj->bi", to_body, ang)
    cd = jnp.asarray(water.cd)
    cd_rot = jnp.asarray(water.cd_rot)[..., None]
    f_b = -0.5 * rho * cd * area * v * jnp.abs(v)
    t_b = -0.5 * rho * cd_rot * k_rot * w * jnp.abs(w)
    centre = xpos + jnp.einsum("bij,bj->bi", xmat, links.centre)
    s = wet_fraction(water, centre)[:, None]
    f_up = -rho * links.volume[:, None] * jnp.asarray(water.gravity) * s
    force = s * jnp.einsum("bij,bj->bi", xmat, f_b) + f_up
    torque = s * jnp.einsum("bij,bj->bi", xmat, t_b) + jnp.cross(centre - xipos, f_up)
    return jnp.concatenate([force, torque], -1)


def xfrc(medium: Medium, model, data):
    """The medium's forces as a full ``xfrc_applied`` array (nbody, 6), from an
    mjx.Model and mjx.Data (their fields only)."""
    body = medium.links.body
    nbody = data.xfrc_applied.shape[0]
    if isinstance(body, np.ndarray) and np.array_equal(body, np.arange(1, nbody)):
        # every body but the world (the usual case): slices, no gather or scatter
        b = slice(1, None)
    else:
        b = jnp.asarray(body)
    root_com = data.subtree_com[np.asarray(model.body_rootid)[1:] if isinstance(b, slice) else jnp.asarray(model.body_rootid)[b]]
    ang, lin = point_velocity(data.cvel[b], data.xipos[b], root_com)
    f = forces(medium.water, medium.links, data.xpos[b], data.xmat[b], data.xipos[b], ang, lin)
    f = f.astype(data.xfrc_applied.dtype)
    if isinstance(b, slice):
        return jnp.concatenate([jnp.zeros((1, 6), f.dtype), f])
    return jnp.zeros_like(data.xfrc_applied).at[b].set(f)


# --------------------------------------------------------------------------- from a model

_SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX = 2, 3, 4, 5, 6  # mjtGeom


def _quat_mat(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _geom_shape(kind: int, size) -> tuple[np.ndarray, float]:
    """Half extents in the geom's frame and volume."""
    r, a, b = size
    if kind == _SPHERE:
        return np.array([r, r, r]), 4 / 3 * math.pi * r**3
    if kind == _CAPSULE:
        return np.array([r, r, a + r]), math.pi * r * r * 2 * a + 4 / 3 * math.pi * r**3
    if kind == _CYLINDER:
        return np.array([r, r, a]), math.pi * r * r * 2 * a
    if kind == _ELLIPSOID:
        return np.array([r, a, b]), 4 / 3 * math.pi * r * a * b
    if kind == _BOX:
        return np.array([r, a, b]), 8 * r * a * b
    raise InputError(f"geom type {kind} has no water geometry (use spheres, capsules, cylinders, ellipsoids, boxes)")


def links_from_model(m, bodies=None, dtype=jnp.float32) -> Links:
    """The water's view of a MuJoCo model: every body with geoms (or those named in
    ``bodies``, ids) except the world. Volumes of overlapping geoms add up (the
    salamander's do not overlap much; docs/water.md)."""
    ids = range(1, m.nbody) if bodies is None else bodies
    rows = []
    for b in ids:
        geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == b]
        if not geoms:
            continue
        lo, hi, vol, moment = np.full(3, np.inf), np.full(3, -np.inf), 0.0, np.zeros(3)
        for g in geoms:
            half, v = _geom_shape(int(m.geom_type[g]), m.geom_size[g])
            rot = _quat_mat(m.geom_quat[g])
            ext = np.abs(rot) @ half
            lo, hi = np.minimum(lo, m.geom_pos[g] - ext), np.maximum(hi, m.geom_pos[g] + ext)
            vol += v
            moment += v * m.geom_pos[g]
        rows.append((b, (hi - lo) / 2, vol, moment / vol))
    if not rows:
        raise InputError("the model has no bodies with geometry for the water to act on")
    body, half, vol, centre = zip(*rows)
    return Links(
        body=np.array(body),
        half=jnp.asarray(np.array(half), dtype),
        volume=jnp.asarray(np.array(vol), dtype),
        centre=jnp.asarray(np.array(centre), dtype),
    )
