"""One rollout: the CPG inside MuJoCo MJX physics, one ``lax.scan`` over CPG steps of
``T`` seconds, each running ``T / timestep`` physics substeps (:func:`rollout`); what
happens during it (:class:`Events`: kicks, pushes, the drive) and what it records
(:class:`SimOut`); the map from set-points to controls and the start at rest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax import feedback, network, sensors
from cpgjax.errors import InputError
from cpgjax.params import CPGParams, CPGState
from cpgjax.sim.plant import Plant, _mjx


class Events(NamedTuple):
    """Things that happen during a rollout of ``n`` CPG steps, as arrays.

    Attributes:
      kick: CPGState of (n, N): added to the CPG state just before step k.
      push: (n, 6): force (N) and torque (N m), world frame, on the torso during step k.
      drive: (n,) the drive step k runs at (params with drive maps), or None.
    """

    kick: CPGState
    push: jax.Array
    drive: jax.Array | None = None


class SimOut(NamedTuple):
    """What a rollout of n CPG steps recorded (index 0 is the start).

    Attributes:
      pos: (n+1, 3) torso position, m.
      heading: (n+1,) torso yaw, rad (wrapped; objectives unwrap it).
      up_z: (n+1,) z component of the torso's up axis (1 upright, < 0 upside down).
      power: (n,) actuator mechanical power |torque x speed|, W, mean over substeps.
      theta: (n, N) CPG set-points of every oscillator (hidden ones included), rad.
      ctrl: (n, A) actuator controls after sign, offset and clamp, rad.
      phase: (n, N) CPG phases, rad.
      contact: (n, F) foot touching the floor (``plant.foot_geoms`` order).
      qpos: (n, nq) generalised positions, for rendering and parity checks.
      sensors: (n, C) with ``rollout(record_sensors=True)``: the readings of each
        feedback channel (:func:`cpgjax.feedback.channels`: contact N, joint and imu
        rad, light 1) step k's CPG update was fed; None otherwise (no leaf, so the
        programs without it are unchanged).
    """

    pos: jax.Array
    heading: jax.Array
    up_z: jax.Array
    power: jax.Array
    theta: jax.Array
    ctrl: jax.Array
    phase: jax.Array
    contact: jax.Array
    qpos: jax.Array
    sensors: jax.Array | None = None


def controls(plant: Plant, theta, phi=None):
    """Oscillator set-points (and phases, for maps that read them) -> actuator controls
    (the maps' weights, sign, offset, clamp to the joint range). Only the robot's
    oscillators (the network's first) drive; hidden ones after them do not."""
    if plant.mix is None and plant.phase_mix is None:
        n_act = len(plant.sign)
        if theta.shape[-1] != n_act:
            theta = theta[..., :n_act]
        return jnp.clip(plant.sign * theta + plant.offset, plant.lo, plant.hi)
    u = 0.0
    for mix, value in ((plant.mix, theta), (plant.phase_mix, phi)):
        if mix is None:
            continue
        if value is None:
            raise InputError(f"robot '{plant.robot.name}' has joints driven by oscillator phases: pass the phases too")
        u = u + value[..., : mix.shape[1]] @ jnp.asarray(mix.T, value.dtype)
    return jnp.clip(plant.sign * u + plant.offset, plant.lo, plant.hi)


def _pose(plant: Plant, qpos):
    r = plant.root_qadr
    pos = qpos[r : r + 3]
    w, x, y, z = qpos[r + 3], qpos[r + 4], qpos[r + 5], qpos[r + 6]
    heading = jnp.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    up_z = 1 - 2 * (x * x + y * y)
    return pos, heading, up_z


def initial_data(plant: Plant, theta0, model=None, floor_z: float = 0.0, phi0=None):
    """Physics state at rest: joints at ``controls(theta0, phi0)``, torso level with its
    lowest foot on the floor (so no start with a foot under it)."""
    mjx = _mjx()
    model = plant.mjx_model if model is None else model
    ctrl = controls(plant, theta0, phi0)
    q = jnp.asarray(plant.mj_model.qpos0, ctrl.dtype)
    r = plant.root_qadr
    q = q.at[r : r + 3].set(jnp.asarray(plant.mj_model.body_pos[plant.torso], ctrl.dtype))
    q = q.at[plant.qadr].set(ctrl)
    for a, b, c0, c1 in plant.links:
        q = q.at[a].set(c0 + c1 * q[b])
    data = mjx.make_data(plant.mjx_model).replace(qpos=q, ctrl=ctrl)
    data = mjx.kinematics(model, data)
    feet = plant.foot_geoms
    lowest = jnp.min(data.geom_xpos[feet, 2] - model.geom_size[feet, 0])
    q = q.at[r + 2].add(floor_z - lowest)
    return mjx.kinematics(model, data.replace(qpos=q))


def rollout(
    plant: Plant,
    params: CPGParams,
    cpg: CPGState,
    data,
    n_steps: int,
    events: Events | None = None,
    model=None,
    *,
    remat: bool = True,
    chunk: int | None = None,
    truncate: bool = False,
    unroll: int = 1,
    medium=None,
    record_sensors: bool = False,
):
    """Run CPG and physics together for ``n_steps`` CPG steps.

    Each step: add the event kick to the CPG state, read the sensors of any feedback
    terms (``params.feedback``, :mod:`cpgjax.feedback`), take one Euler CPG step (the
    seed's order: the set-point sent is the updated state's output), map it to the
    actuators, apply the push, run ``plant.substeps`` physics steps.

    Args:
      plant: from :func:`load_plant`.
      params: CPG parameters (traced).
      cpg: CPG state at the start.
      data: mjx.Data at the start (e.g. :func:`initial_data`).
      n_steps: number of CPG steps (static).
      events: optional kicks and pushes, arrays of n_steps.
      model: an mjx.Model to use instead of the plant's (e.g. one with randomised
        friction or masses, vmapped).
      remat: checkpoint each CPG step so reverse mode stores only the carry per step,
        not every intermediate of the physics (memory grows as steps x carry).
      chunk: split the scan into chunks of this many steps, each checkpointed as a
        whole: reverse mode then stores one carry per chunk plus one chunk's steps.
      truncate: with ``chunk``, stop gradients through the physics state at chunk
        boundaries (truncated backpropagation, measured in docs/sim.md; off by default).
      unroll: CPG steps per loop iteration of the scan (> 1 also unrolls the physics
        substeps): fewer loop iterations on an accelerator, longer compiles.
      medium: optional :class:`cpgjax.media.Medium` (water): its forces are added to
        ``xfrc_applied`` before every physics substep. None (default) leaves the
        program as it was without media.
      record_sensors: also return each feedback channel's reading every step
        (``SimOut.sensors``, the rows ``firmware_check(sensor_trace=)`` replays);
        needs ``params.feedback``. Off (default), the program is the one without it.

    Returns:
      (final CPG state, final mjx.Data, :class:`SimOut`).
    """
    if isinstance(unroll, bool) or not isinstance(unroll, int) or unroll < 1:
        raise InputError(f"unroll must be a whole number >= 1, got {unroll!r}")
    mjx = _mjx()
    model = plant.mjx_model if model is None else model
    T = plant.T

    def physics(d, _):
        d = mjx.step(model, d)
        return d, jnp.sum(jnp.abs(d.qfrc_actuator * d.qvel))

    if medium is not None:
        from cpgjax import media

        dry = physics

        def physics(d, _):
            # The push stays in xfrc_applied between substeps; the medium's part is
            # recomputed each substep and not carried over.
            base = d.xfrc_applied
            d, p = dry(d.replace(xfrc_applied=base + media.xfrc(medium, model, d)), _)
            return d.replace(xfrc_applied=base), p

    fb = getattr(params, "feedback", None)
    read = None if fb is None else sensors.reader(plant, fb.specs)
    record = None
    if record_sensors:
        if fb is None:
            raise InputError("record_sensors needs feedback terms (params.feedback): open loop reads no sensors")
        record = sensors.channel_reader(plant, tuple(feedback.channels(fb.specs)))

    def body(carry, xs):
        state, d = carry
        level = None
        if events is not None:
            kick, push, level = xs
            state = jax.tree.map(jnp.add, state, kick)
            d = d.replace(xfrc_applied=d.xfrc_applied.at[plant.torso].set(push))
        # Closed loop: the sensors read the data the last substep left (one CPG step
        # of latency, as a board reading its sensors before the update has).
        readings = None if read is None else read(model, d)
        channels = () if record is None else (record(model, d),)
        state = network.step(params, state, T, drive=level, readings=readings)
        theta, phase = network.output(state), network.phase(state)
        ctrl = controls(plant, theta, phase)
        d = d.replace(ctrl=ctrl)
        d, p = jax.lax.scan(physics, d, None, length=plant.substeps, unroll=unroll > 1)
        pos, heading, up_z = _pose(plant, d.qpos)
        feet = plant.foot_geoms
        # geom_xpos is from the last substep's kinematics, one substep behind qpos.
        touch = d.geom_xpos[feet, 2] - model.geom_size[feet, 0] < 0.0
        return (state, d), (pos, heading, up_z, jnp.mean(p), theta, ctrl, phase, touch, d.qpos, *channels)

    if remat:
        body = jax.checkpoint(body)
    xs = None if events is None else (events.kick, events.push, events.drive)
    if chunk is None or chunk >= n_steps:
        (state, d), ys = jax.lax.scan(body, (cpg, data), xs, length=n_steps, unroll=unroll)
    else:
        if n_steps % chunk:
            raise InputError(f"chunk = {chunk} must divide the rollout's {n_steps} steps")
        n_chunks = n_steps // chunk

        @jax.checkpoint
        def outer(carry, xs_c):
            if truncate:
                carry = (carry[0], jax.lax.stop_gradient(carry[1]))
            return jax.lax.scan(body, carry, xs_c, length=chunk, unroll=unroll)

        xs_c = None if xs is None else jax.tree.map(lambda a: a.reshape((n_chunks, chunk) + a.shape[1:]), xs)
        (state, d), ys = jax.lax.scan(outer, (cpg, data), xs_c, length=n_chunks)
        ys = jax.tree.map(lambda a: a.reshape((n_steps,) + a.shape[2:]), ys)
    pos0, heading0, up0 = _pose(plant, data.qpos)
    pos, heading, up_z, power, theta, ctrl, phase, contact, qpos, *recorded = ys
    out = SimOut(
        pos=jnp.concatenate([pos0[None], pos]),
        heading=jnp.concatenate([heading0[None], heading]),
        up_z=jnp.concatenate([up0[None], up_z]),
        power=power,
        theta=theta,
        ctrl=ctrl,
        phase=phase,
        contact=contact,
        qpos=qpos,
        sensors=recorded[0] if recorded else None,
    )
    return state, d, out


def warm_up(params: CPGParams, init: CPGState, T: float, n_steps: int, drive=None) -> CPGState:
    """The CPG alone (no physics) for ``n_steps`` steps at a constant ``drive`` (params
    with drive maps); returns the final state."""
    if n_steps == 0:
        return init

    def body(s, _):
        return network.step(params, s, T, drive=drive), None

    state, _ = jax.lax.scan(body, init, None, length=n_steps)
    return state


class Push(NamedTuple):
    """A push on the torso: ``force`` (N, world x y z) from ``time`` for ``duration`` s."""

    time: float
    duration: float
    force: Sequence[float]


def build_events(plant: Plant, n_steps: int, pushes: Sequence[Push] = (),
                 perturbations: Sequence[network.Perturbation] = (), *, n_osc: int | None = None,
                 drive: np.ndarray | None = None, state_type: type = CPGState) -> Events | None:
    """Host-side: pushes, CPG state perturbations and the drive of each step (``drive``,
    (n_steps,), from :func:`cpgjax.network.drive_steps`) as :class:`Events` arrays (None
    if there are none, which keeps the rollout's compiled program the event-free one).
    ``n_osc``: oscillators in the network (default one per actuator); ``state_type``:
    the model's State, whose fields perturbations name."""
    if not pushes and not perturbations and drive is None:
        return None
    n = len(plant.robot.oscillators) if n_osc is None else n_osc
    _, sched = network.build_schedule(
        CPGParams(*(np.zeros(s) for s in [(n,), (n, n), (n, n), (n,), (n,), (), ()])),
        n, plant.T, n_steps, (), perturbations, state_type=state_type)
    push = np.zeros((n_steps, 6))
    for p in pushes:
        force = np.asarray(p.force, float)
        if force.shape != (3,) or not np.all(np.isfinite(force)):
            raise InputError("push force must be 3 finite numbers (N, world x y z)")
        if not (math.isfinite(p.time) and math.isfinite(p.duration)) or p.time < 0 or p.duration <= 0:
            raise InputError(f"push time must be >= 0 and duration > 0 s, got {p.time:g}, {p.duration:g}")
        k0 = int(round(p.time / plant.T))
        k1 = max(k0 + 1, int(round((p.time + p.duration) / plant.T)))
        if k0 >= n_steps:
            raise InputError(f"push at t = {p.time:g} s is after the end of the run ({n_steps * plant.T:g} s)")
        push[k0:k1, :3] += force
    if drive is not None:
        drive = np.asarray(drive, float)
        if drive.shape != (n_steps,) or not np.all(np.isfinite(drive)):
            raise InputError(f"drive must be {n_steps} finite numbers, one per CPG step")
    return Events(kick=sched.kick, push=push, drive=drive)
