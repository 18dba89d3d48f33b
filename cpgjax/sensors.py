"""Sensor readings from ``mjx.Data``, one number per feedback spec (:mod:`cpgjax.feedback`).

:func:`reader` resolves a network's specs against a plant once (names to ids, on the
host, with MuJoCo's C model) and returns ``read(model, data) -> (K,)``, a pure JAX
function the rollout calls each CPG step on the data the last physics substep left.
Every reading is a smooth function of the simulator state where the physics is:

* ``contact``: the normal force of a foot geom, N: the constraint solver's force
  (``efc_force``) summed over the contacts that geom takes part in. The foot contacts'
  solimp makes it grow continuously from touchdown (mjcf/hexapod3.xml); it is 0 in
  the air and in the data a rollout starts from (no solve has run yet).
* ``joint``: ``(q - offset) * sign`` of the oscillator's joint, the angle in the
  oscillator's set-point units.
* ``imu``: roll ``atan2(R21, R22)`` or pitch ``atan2(-R20, hypot(R21, R22))`` of the
  IMU site's rotation matrix R (body x forward, z up: level is 0, 0).
* ``light``: ``(1 + cos a) / 2 / (1 + (d / d0)^2)`` for the light-source site at
  distance d and angle a off the sensor site's x axis (d0: the registry's
  ``light_distance``): 1 facing a light on top of it, 1/2 facing it at d0, 0 facing
  away; smooth everywhere (a cardioid, no clipped cosine).

A reader for a new sensor takes ``(plant, names_and_signs)`` and returns
``(model, data) -> scalar``; add it to :data:`_READERS`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import jax.numpy as jnp
import numpy as np

from cpgjax.errors import ModelError
from cpgjax.feedback import Spec


def _id(plant, objtype, name: str, what: str) -> int:
    import mujoco

    i = mujoco.mj_name2id(plant.mj_model, objtype, name)
    if i < 0:
        raise ModelError(f"{plant.robot.mjcf}: no {what} '{name}' (the robot registry names it for feedback)")
    return int(i)


def foot_forces(geoms: np.ndarray, data, pyramidal: bool = True):
    """Normal force on each geom of ``geoms`` (N), summed over its contacts;
    ``pyramidal``: the model's friction cone (MuJoCo's default) is pyramidal."""
    impl = data._impl  # MJX's JAX implementation keeps contacts and constraint forces here
    c = impl.contact
    addr, dim = np.asarray(c.efc_address), np.asarray(c.dim)
    rows = [(k, int(a), int(d)) for k, (a, d) in enumerate(zip(addr, dim)) if a >= 0]
    if not rows:
        return jnp.zeros(len(geoms), data.qpos.dtype)
    # A pyramidal cone's normal force is the sum of its 2 (dim - 1) edge forces; an
    # elliptic one's is its first row (MuJoCo's mj_contactForce).
    normal = []
    for k, a, d in rows:
        width = 1 if d == 1 else 2 * (d - 1)
        normal.append(jnp.sum(impl.efc_force[a : a + width]) if pyramidal else impl.efc_force[a])
    normal = jnp.stack(normal)
    ks = np.array([k for k, _, _ in rows])
    g = jnp.asarray(geoms)
    hit = (c.geom1[ks, None] == g[None]) | (c.geom2[ks, None] == g[None])
    return normal @ hit.astype(normal.dtype)


def _contact(plant, sources):
    import mujoco

    pyramidal = int(plant.mj_model.opt.cone) == int(mujoco.mjtCone.mjCONE_PYRAMIDAL)
    geoms = np.array([_id(plant, mujoco.mjtObj.mjOBJ_GEOM, n, "geom") for n, _ in sources])
    signs = np.array([s for _, s in sources])

    def read(model, data):
        return jnp.sum(signs * foot_forces(geoms, data, pyramidal))

    return read


def _joint(plant, sources):
    where = {j.oscillator: i for i, j in enumerate(plant.robot.joints)}
    idx = np.array([where[n] for n, _ in sources])
    qadr, sign, offset = plant.qadr[idx], plant.sign[idx], plant.offset[idx]
    signs = np.array([s for _, s in sources])

    def read(model, data):
        return jnp.sum(signs * (data.qpos[qadr] - offset) * sign)

    return read


def _imu(plant, sources):
    import mujoco

    site = _id(plant, mujoco.mjtObj.mjOBJ_SITE, plant.robot.imu, "site")

    def read(model, data):
        R = data.site_xmat[site].reshape(3, 3)
        axes = {"roll": jnp.arctan2(R[2, 1], R[2, 2]),
                "pitch": jnp.arctan2(-R[2, 0], jnp.sqrt(R[2, 1] ** 2 + R[2, 2] ** 2))}
        return sum(s * axes[n] for n, s in sources)

    return read


def _light(plant, sources):
    import mujoco

    sites = np.array([_id(plant, mujoco.mjtObj.mjOBJ_SITE, n, "site") for n, _ in sources])
    signs = np.array([s for _, s in sources])
    lamp = _id(plant, mujoco.mjtObj.mjOBJ_SITE, plant.robot.light, "site")
    d0 = float(plant.robot.light_distance)

    def read(model, data):
        rel = data.site_xpos[lamp][None] - data.site_xpos[sites]  # (S, 3)
        dist2 = jnp.sum(rel * rel, axis=-1)
        axis = data.site_xmat[sites].reshape(-1, 3, 3)[:, :, 0]  # each site's x axis, world frame
        cos = jnp.sum(axis * rel, axis=-1) / jnp.sqrt(dist2 + 1e-12)
        return jnp.sum(signs * 0.5 * (1 + cos) / (1 + dist2 / d0**2))

    return read


_READERS: dict[str, Callable] = {"contact": _contact, "joint": _joint, "imu": _imu, "light": _light}


@functools.lru_cache(maxsize=32)
def reader(plant, specs: tuple[Spec, ...]):
    """``read(model, data) -> (K,)`` for ``specs`` on ``plant`` (cached per plant and specs)."""
    for spec in specs:
        have = plant.robot.feedback_names(spec.sensor)
        for name, _ in spec.sources():
            if name not in have:
                raise ModelError(f"feedback '{spec.name}': robot '{plant.robot.name}' has no {spec.sensor} source '{name}'")
    reads = [_READERS[s.sensor](plant, s.sources()) for s in specs]

    def read(model, data):
        return jnp.stack([jnp.asarray(r(model, data), data.qpos.dtype) for r in reads])

    return read


@functools.lru_cache(maxsize=32)
def channel_reader(plant, chans: tuple[tuple[str, str], ...]):
    """``read(model, data) -> (C,)``: each (sensor, name) channel alone (the firmware's
    channels, :func:`cpgjax.feedback.channels`), in the units the specs sum: what a
    rollout with ``record_sensors`` records and a board's ``cpg_read_sensors`` reads."""
    reads = [_READERS[sensor](plant, ((name, 1.0),)) for sensor, name in chans]

    def read(model, data):
        return jnp.stack([jnp.asarray(r(model, data), data.qpos.dtype) for r in reads])

    return read
