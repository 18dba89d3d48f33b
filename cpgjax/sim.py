"""The CPG inside MuJoCo MJX physics: one ``lax.scan`` over CPG steps of ``T`` seconds,
each running ``T / timestep`` physics substeps.

Everything traced is an explicit argument (CPG params and state, the MJX model and
data, the event arrays), so callers can jit, vmap and grad over parameters, initial
conditions and model fields (friction, masses: pass a batched ``mjx.Model`` with
``in_axes``). What is static lives in a :class:`Plant`, built once per robot.

The evaluation protocol (what ``cpgjax evaluate`` prints and ``cpgjax grad``
differentiates, see docs/sim.md):

1. the CPG runs alone from the config's initial state for ``warmup`` seconds
   (default 10 s), so that amplitudes have ramped up and phases have locked: the
   objective measures the gait, not the seed's 0-to-R amplitude ramp;
2. ``n_starts`` starts each shift all phases so that the first oscillator's phase is
   the start's cycle phase (stratified over [0, 2 pi), jittered by ``seed``): the
   robot starts at evenly spread points of its cycle, with the locked phase
   differences kept;
3. the robot is placed with its joints at the first set-points and its lowest foot
   on the floor, and CPG + physics run for ``seconds``;
4. metrics are averaged over the starts; the objective is a named metric, higher is
   better (:data:`cpgjax.objectives.OBJECTIVES`).

Params with drive maps (:mod:`cpgjax.drive`) run at a drive command whose time counts
from the end of the warm-up, like pushes; the warm-up runs at the command's drive at
t = 0. Networks may have more oscillators than the robot has actuators: the registry's
oscillators come first and drive the actuators, the rest (hidden oscillators) only
couple (:meth:`cpgjax.robots.Robot.check_config`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import itertools
import math
import sys
from typing import TYPE_CHECKING, NamedTuple, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax import drive as drive_mod
from cpgjax import network, objectives, robots, sensors
from cpgjax.media import default_medium, world_medium
from cpgjax.errors import InputError, ModelError
from cpgjax.params import CPGConfig, CPGParams, CPGState

if TYPE_CHECKING:  # imported lazily at run time (see _mjx)
    import mujoco
from cpgjax.robots import Robot

# CPG-only seconds before physics: the seed's couplings (0.5/s times r = 0.21 rad for
# the middle oscillator) pull phases together at about 0.1/s, so 10 s moves them most
# of the way to the lock a params set asks for; phi then shapes the gait it tests.
DEFAULT_WARMUP = 10.0
DEFAULT_STARTS = 16
MAX_STARTS = 65536  # starts of one evaluation, a vmap batch: more is a typo, not a protocol
DEFAULT_T = 0.01  # s, the seed's CPG step


def _mjx():
    # Imported lazily: importing MJX costs a second, and MuJoCo must not be imported
    # before cpgjax.render.configure_gl has chosen a GL. Without the Warp backend MJX
    # prints "Failed to import warp" on stdout at import; it goes to stderr instead, so
    # a program's stdout (a notebook cell's result, a script's JSON) stays its own.
    if "mujoco.mjx" not in sys.modules:
        with contextlib.redirect_stdout(sys.stderr):
            import mujoco.mjx  # noqa: F401
    from mujoco import mjx

    return mjx


# --------------------------------------------------------------------------- the plant


@dataclasses.dataclass(frozen=True, eq=False)
class Plant:
    """A robot's model, compiled for MJX, with its oscillator-to-actuator map resolved.

    Hashes by identity, so it can be a static argument of jitted functions.

    Attributes:
      robot: the registry entry.
      mj_model: the MuJoCo C model.
      mjx_model: the same on the JAX device.
      T: CPG step, s.
      substeps: physics steps per CPG step.
      actuators: actuator ids, one per joint map (the network's first oscillators
        drive them; any after the robot's are hidden and drive nothing).
      qadr: qpos address of each actuator's joint.
      sign, offset, lo, hi: (A,) the map ``clip(sign * theta + offset, lo, hi)``.
      mix, phase_mix: (A, K) weights of the robot's K oscillators' outputs and phases
        in each actuator's set-point (``theta = mix @ outputs + phase_mix @ phases``);
        None where the maps are plain (actuator k reads oscillator k's output: the
        program is then the one-oscillator map exactly) or read no phase.
      links: joint equalities ``q[a] = c0 + c1 * q[b]`` as (a, b, c0, c1), used to
        place coupled joints consistently at the start.
      root_qadr: qpos address of the torso's free joint.
      foot_geoms: the robot's geoms in contact pairs (its feet; the pairs' other
        geoms, planes or boxes, are the world's), for placing the robot on the floor.
      mass: total mass, kg.
    """

    robot: Robot
    mj_model: mujoco.MjModel
    mjx_model: object
    T: float
    substeps: int
    actuators: np.ndarray
    qadr: np.ndarray
    sign: np.ndarray
    offset: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    links: tuple[tuple[int, int, float, float], ...]
    root_qadr: int
    torso: int
    foot_geoms: np.ndarray
    mass: float
    mix: np.ndarray | None = None
    phase_mix: np.ndarray | None = None

    @property
    def timestep(self) -> float:
        return float(self.mj_model.opt.timestep)

    def steps(self, seconds: float) -> int:
        """CPG steps in ``seconds``. Raises InputError if that is not whole."""
        return _whole_steps(seconds, self.T, "seconds")


def _whole_steps(seconds: float, T: float, what: str) -> int:
    if not math.isfinite(seconds) or seconds < 0:
        raise InputError(f"{what} must be a finite number of seconds >= 0, got {seconds}")
    n = network.check_steps(seconds, T, what)
    if abs(n * T - seconds) > 1e-9 * max(1.0, seconds):
        raise InputError(f"{what} = {seconds:g} s is not a whole number of CPG steps (T = {T:g} s)")
    return n


def _name(m, objtype, i: int) -> str:
    import mujoco

    return mujoco.mj_id2name(m, objtype, i) or f"#{i}"


def plant_from_model(robot: Robot, m: mujoco.MjModel, T: float = DEFAULT_T, source: str | None = None) -> Plant:
    """Resolve ``robot``'s map against a MuJoCo model and put the model on the device.

    Raises:
      ModelError: an actuator the map names is missing (the message lists those the
        model has), ``T`` is not a whole number of physics steps, or MJX cannot run
        the model.
    """
    import mujoco

    source = source or robot.mjcf
    dt = float(m.opt.timestep)
    substeps = int(round(T / dt))
    if substeps < 1 or abs(substeps * dt - T) > 1e-9:
        raise ModelError(
            f"{source}: CPG period T = {T:g} s is not a whole number of physics steps (timestep = {dt:g} s)"
        )
    ids, qadr, lo, hi = [], [], [], []
    for jm in robot.joints:
        r = robots.resolve(m, jm, source)
        ids.append(r.actuator)
        qadr.append(int(m.jnt_qposadr[r.joint]))
        lo.append(r.lo)
        hi.append(r.hi)
    links = []
    for e in range(m.neq):
        if m.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and m.eq_obj2id[e] >= 0:
            c = m.eq_data[e]
            links.append((int(m.jnt_qposadr[m.eq_obj1id[e]]), int(m.jnt_qposadr[m.eq_obj2id[e]]), float(c[0]), float(c[1])))
    torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.torso)
    if torso < 0:
        raise ModelError(f"{source}: no body '{robot.torso}' (the torso the objectives measure)")
    free = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE and m.jnt_bodyid[j] == torso]
    if not free:
        raise ModelError(f"{source}: body '{robot.torso}' has no free joint")
    feet = _robot_geoms(m, torso, {int(g) for pair in zip(m.pair_geom1, m.pair_geom2) for g in pair})
    if not feet:
        raise ModelError(f"{source}: no <contact><pair> with the floor: list the foot-floor pairs explicitly")
    mix, phase_mix = _mix(robot)
    mjx = _mjx()
    try:
        mx = mjx.put_model(m)
        # Tracing one step (no compile) surfaces what MJX only rejects inside step,
        # e.g. fluid drag with the implicitfast integrator.
        jax.eval_shape(mjx.step, mx, mjx.make_data(mx))
    except (NotImplementedError, ValueError, TypeError) as err:
        raise ModelError(f"{source}: MJX cannot run this model: {' '.join(str(err).split())}") from None
    return Plant(
        robot=robot,
        mj_model=m,
        mjx_model=mx,
        T=float(T),
        substeps=substeps,
        actuators=np.array(ids),
        qadr=np.array(qadr),
        sign=np.array([jm.sign for jm in robot.joints], float),
        offset=np.array([jm.offset for jm in robot.joints], float),
        lo=np.array(lo, float),
        hi=np.array(hi, float),
        links=tuple(links),
        root_qadr=int(m.jnt_qposadr[free[0]]),
        torso=torso,
        foot_geoms=np.array(feet),
        mass=float(m.body_subtreemass[torso]),
        mix=mix,
        phase_mix=phase_mix,
    )


def _robot_geoms(m, torso: int, geoms) -> list[int]:
    """Those of ``geoms`` on the robot's bodies (the torso's kinematic tree); the rest
    (the floor, a pool's floor, steps) belong to the world."""
    root = int(m.body_rootid[torso])
    return sorted(g for g in geoms if m.geom_bodyid[g] != 0 and int(m.body_rootid[m.geom_bodyid[g]]) == root)


def _mix(robot: Robot) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The maps' weights as (A, K) matrices over the robot's K oscillators (outputs,
    phases); (None, None) for plain maps, so that their program stays as it was."""
    names = robot.oscillators
    if all(jm.single for jm in robot.joints) and tuple(jm.oscillator for jm in robot.joints) == names:
        return None, None
    where = {n: k for k, n in enumerate(names)}
    out = {src: np.zeros((len(robot.joints), len(names))) for src in robots.SOURCES}
    for a, jm in enumerate(robot.joints):
        for name, w in jm.terms:
            out[jm.source][a, where[name]] += w
    return (out["output"] if out["output"].any() else None), (out["phase"] if out["phase"].any() else None)


def load_model(path) -> mujoco.MjModel:
    return robots.load_model(path)


@functools.lru_cache(maxsize=8)
def load_plant(robot: Robot, T: float = DEFAULT_T) -> Plant:
    """The registry robot's plant (cached: one per robot and T per process)."""
    return plant_from_model(robot, load_model(robot.mjcf_path), T)


def check_differentiable(plant: Plant) -> None:
    """Reverse mode cannot pass the constraint solver's while loop (docs/sim.md)."""
    it = int(plant.mj_model.opt.iterations)
    if it != 1:
        raise ModelError(f"{plant.robot.mjcf}: gradients need <option iterations=\"1\"/>, the model has iterations={it}")


# --------------------------------------------------------------------------- one rollout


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
        state = network.step(params, state, T, drive=level, readings=readings)
        theta, phase = network.output(state), network.phase(state)
        ctrl = controls(plant, theta, phase)
        d = d.replace(ctrl=ctrl)
        d, p = jax.lax.scan(physics, d, None, length=plant.substeps, unroll=unroll > 1)
        pos, heading, up_z = _pose(plant, d.qpos)
        feet = plant.foot_geoms
        # geom_xpos is from the last substep's kinematics, one substep behind qpos.
        touch = d.geom_xpos[feet, 2] - model.geom_size[feet, 0] < 0.0
        return (state, d), (pos, heading, up_z, jnp.mean(p), theta, ctrl, phase, touch, d.qpos)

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
    pos, heading, up_z, power, theta, ctrl, phase, contact, qpos = ys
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


def phase_shifts(seed: int, n_starts: int, dtype=jnp.float32):
    """The cycle phase each start begins at, rad: stratified over [0, 2 pi) (one in each
    of n_starts equal bins, jittered within it by ``seed``), so the mean over starts of
    a periodic function of the start phase is close to its cycle average."""
    if not 1 <= n_starts <= MAX_STARTS:
        raise InputError(f"n_starts must be from 1 to {MAX_STARTS}, got {n_starts}")
    u = jax.random.uniform(jax.random.PRNGKey(network.check_seed(seed)), (n_starts,), dtype)
    return (jnp.arange(n_starts, dtype=dtype) + u) * (2 * jnp.pi / n_starts)


def run_starts(plant: Plant, params: CPGParams, init: CPGState, shifts, n_steps: int, n_warm: int,
               events: Events | None = None, model=None, **rollout_kw) -> SimOut:
    """The evaluation protocol's rollouts, one per phase shift; SimOut leaves get a
    leading axis of len(shifts). They run in the robot's medium
    (:func:`cpgjax.media.default_medium`) unless ``rollout_kw`` names one."""

    warm = warm_up(params, init, plant.T, n_warm, None if events is None or events.drive is None else events.drive[0])
    rollout_kw.setdefault("medium", default_medium(plant))

    def one(shift):
        state = warm
        # Re-reference the phases so the first oscillator starts at ``shift``: where in
        # its cycle a start begins then does not depend on omega through the warm-up
        # (which would add a spurious, noisy term to d objective / d omega).
        state = network.shift(state, shift)
        data = initial_data(plant, network.output(state), model, phi0=network.phase(state))
        return rollout(plant, params, state, data, n_steps, events, model, **rollout_kw)[2]

    return jax.vmap(one)(shifts)


def batch_metrics(plant: Plant, outs: SimOut) -> dict:
    """Per-start metrics (arrays of n_starts)."""
    return jax.vmap(lambda o: objectives.metrics(o, plant.mass, plant.T, plant.robot.fall_up_z))(outs)


def _check_objective(objective: str) -> None:
    if objective not in objectives.OBJECTIVES:
        raise InputError(f"unknown objective '{objective}' (choose from {', '.join(objectives.OBJECTIVES)})")


def _as_params(params: CPGParams, dtype) -> CPGParams:
    return jax.tree.map(lambda a: jnp.asarray(a, dtype), params)


def _as_events(events: Events | None, dtype) -> Events | None:
    return None if events is None else jax.tree.map(lambda a: jnp.asarray(a, dtype), events)


def default_init(robot: Robot, objective: str) -> CPGState:
    """Initial CPG state for an objective when none is given: the robot's gait of the
    same name (forward, backward, cw, ccw), i.e. phases on its locked pattern; a robot
    without that gait starts from its first."""
    gait = {"forward": "forward", "backward": "backward", "turn_cw": "cw", "turn_ccw": "ccw"}[objective]
    return robot.gait(gait if gait in robot.gaits else robot.gaits[0]).init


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


def make_objective(
    robot: Robot,
    seconds: float,
    objective: str = "forward",
    n_starts: int = DEFAULT_STARTS,
    seed: int = 0,
    *,
    init: CPGState | None = None,
    warmup: float = DEFAULT_WARMUP,
    T: float = DEFAULT_T,
    remat: bool = True,
    chunk: int | None = None,
    truncate: bool = False,
    unroll: int = 1,
    pushes: Sequence[Push] = (),
    drive: drive_mod.Command | None = None,
    world: str | None = None,
    score_from: float = 0.0,
    dtype=jnp.float32,
):
    """``f(params) -> scalar``: the mean over ``n_starts`` starts of the named objective
    (higher is better). Pure; jit, vmap and grad it.

    Args:
      robot: a registry robot.
      seconds: physics horizon, s (a whole number of CPG steps).
      objective: a key of :data:`cpgjax.objectives.OBJECTIVES`.
      n_starts: starts averaged over (each a phase shift from ``seed``).
      seed: fixes the starts.
      init: CPG state the warm-up starts from; default the robot gait that matches the
        objective (phases matter: the seed's couplings lock phases in tens of seconds).
      warmup: CPG-only seconds before the physics starts.
      T: CPG step, s.
      remat, chunk, truncate, unroll: see :func:`rollout`.
      pushes: shoves on the torso (:class:`Push`), the same in every start: a gait
        tuned with them has to keep walking when pushed.
      drive: the drive command (params with drive maps; time from the end of the
        warm-up). Params without maps take none.
      world: ``ground``, ``water`` or ``pool`` (:data:`cpgjax.media.WORLDS`); default
        the robot's (``Robot.world``).
      score_from: seconds (from the end of the warm-up) before the metrics start: the
        objective scores only what the robot does after it (a job's transition term,
        which ramps the drive first), though the rollout runs all of ``seconds``.
      dtype: float32 (default) or float64 (needs ``jax.enable_x64``).

    Returns:
      ``f`` with attributes ``physics_steps`` (simulator steps per call), ``plant``,
      ``shifts`` (the starts' phase shifts, from ``seed``) and ``with_shifts(params,
      shifts)`` (the same objective with the shifts as an argument; ``f(params)`` is
      ``f.with_shifts(params, f.shifts)``).
    """
    _check_objective(objective)
    plant = load_plant(robot, T)
    n_steps = plant.steps(seconds)
    if n_steps < 1:
        raise InputError(f"seconds must be at least one CPG step ({T:g} s), got {seconds:g}")
    if n_starts < 1:
        raise InputError(f"n_starts must be >= 1, got {n_starts}")
    n_warm = _whole_steps(warmup, T, "warmup")
    k0 = _whole_steps(score_from, T, "score_from")
    if k0 >= n_steps:
        raise InputError(f"score_from = {score_from:g} s leaves nothing of the {seconds:g} s rollout to score")
    init = default_init(robot, objective) if init is None else init
    init = type(init)(*(jnp.asarray(a, dtype) for a in init))  # the model's State
    network.check_starts(network.model_of(init), n_starts)
    shifts = phase_shifts(seed, n_starts, dtype)
    pick = objectives.OBJECTIVES[objective]
    levels = None if drive is None else drive_mod.per_step(drive, n_steps, T)
    events = _as_events(build_events(plant, n_steps, pushes, n_osc=len(init[0]), drive=levels, state_type=type(init)), dtype)
    medium = world_medium(plant, world)

    def with_shifts(params: CPGParams, start_shifts):
        outs = run_starts(plant, _as_params(params, dtype), init, jnp.asarray(start_shifts, dtype), n_steps, n_warm,
                          events, remat=remat, chunk=chunk, truncate=truncate, unroll=unroll, medium=medium)
        m = batch_metrics(plant, window(outs, k0) if k0 else outs)
        return jnp.mean(pick(m))

    def f(params: CPGParams):
        return with_shifts(params, shifts)

    f.physics_steps = n_starts * n_steps * plant.substeps
    f.plant = plant
    # What with_shifts runs (for callers that want per-start metrics of the same protocol).
    f.init, f.n_steps, f.n_warm, f.events = init, n_steps, n_warm, events
    # The starts as a traced argument: a jitted caller that passes ``f.shifts`` to
    # ``f.with_shifts`` compiles one program for every seed (``f`` itself bakes them in
    # as constants, so each seed is a new program).
    f.shifts = shifts
    f.with_shifts = with_shifts
    return f


# --------------------------------------------------------------------------- evaluate


@functools.partial(jax.jit, static_argnames=("plant", "n_steps", "n_warm", "objective", "world"))
def _evaluate_jit(plant, params, init, shifts, events, n_steps, n_warm, objective, world):
    outs = run_starts(plant, params, init, shifts, n_steps, n_warm, events, remat=False,
                      medium=world_medium(plant, world))
    m = batch_metrics(plant, outs)
    mean = {k: jnp.mean(v.astype(shifts.dtype)) for k, v in m.items()}
    mean["objective"] = objectives.OBJECTIVES[objective](mean)
    return mean, m, outs


def evaluate(
    robot: Robot,
    config: CPGConfig,
    seconds: float,
    seed: int = 0,
    objective: str = "forward",
    n_starts: int = DEFAULT_STARTS,
    warmup: float = DEFAULT_WARMUP,
    pushes: Sequence[Push] = (),
    perturbations: Sequence[network.Perturbation] = (),
    return_outputs: bool = False,
    drive: drive_mod.Command | None = None,
    world: str | None = None,
) -> dict:
    """Run the evaluation protocol for a params file and return its metrics.

    ``objective`` is exactly what ``make_objective(robot, seconds, objective, n_starts,
    seed, init=config.init, warmup=warmup, pushes=pushes)(config.params)`` returns
    (without perturbations).

    Returns:
      dict with forward_m, lateral_m, yaw_rad, energy_j, cost_of_transport (means over
      starts), fell (any start fell), fell_fraction, objective, objective_name,
      physics_steps (simulator steps this evaluation took), n_starts, seconds, seed,
      diverged_starts (starts whose simulator state turned NaN or inf) and diverged
      (any did, or a metric is not finite: the metrics are then no score);
      with ``return_outputs`` also ``outputs`` (SimOut of numpy arrays, one per start).
      Params with drive maps run at ``drive`` (default: the config's default drive);
      given a command, the result also has ``drive`` (the command as text) and
      ``segments``: the same metrics for each stretch between consecutive breakpoints
      (``t0``, ``t1`` s from the end of the warm-up, drives ``d0``, ``d1`` at them).
      ``world``: as :func:`make_objective` (the result names it).
    """
    _check_objective(objective)
    robot.check_config(config)
    network.check_starts(config.model, n_starts)
    plant = load_plant(robot, float(config.T))
    n_steps = plant.steps(seconds)
    if n_steps < 1:
        raise InputError(f"seconds must be at least one CPG step ({config.T:g} s), got {seconds:g}")
    if n_starts < 1:
        raise InputError(f"n_starts must be >= 1, got {n_starts}")
    n_warm = _whole_steps(warmup, plant.T, "warmup")
    levels = network.drive_steps(config.params, n_steps, plant.T, drive, config.default_drive)
    events = build_events(plant, n_steps, pushes, perturbations, n_osc=config.n, drive=levels, state_type=type(config.init))
    dtype = jnp.float32 if not jax.config.jax_enable_x64 else jnp.float64
    params = _as_params(config.params, dtype)
    init = type(config.init)(*(jnp.asarray(a, dtype) for a in config.init))
    events = _as_events(events, dtype)
    world_medium(plant, world)  # an unknown world is an InputError before anything compiles
    mean, per, outs = _evaluate_jit(plant, params, init, phase_shifts(seed, n_starts, dtype), events, n_steps, n_warm,
                                    objective, world)
    result = {k: float(v) for k, v in mean.items()}
    result["fell_fraction"] = result.pop("fell")
    result["fell"] = bool(np.any(np.asarray(per["fell"])))
    result.update(objective_name=objective, physics_steps=int(n_starts * n_steps * plant.substeps),
                  n_starts=n_starts, seconds=float(seconds), seed=int(seed),
                  world=world or ("own water" if getattr(robot, "water", None) is not None else robot.world))
    if drive is not None:
        result["drive"] = str(drive)
        result["segments"] = segment_metrics(plant, drive, outs, seconds)
    result["diverged_starts"] = _diverged_starts(outs)
    result["diverged"] = result["diverged_starts"] > 0 or not all(np.isfinite(v) for v in result.values() if isinstance(v, float))
    if return_outputs:
        result["outputs"] = jax.tree.map(np.asarray, outs)
    return result


def _diverged_starts(outs: SimOut) -> int:
    """Starts whose recorded state (positions, torso pose) holds a NaN or inf."""
    n = outs.qpos.shape[0]
    ok = np.ones(n, bool)
    for a in (outs.qpos, outs.pos, outs.up_z):
        ok &= np.all(np.isfinite(np.asarray(a).reshape(n, -1)), axis=1)
    return int(np.sum(~ok))


def window(outs: SimOut, k0: int, k1: int | None = None) -> SimOut:
    """Batched outputs (leading axis: starts) of CPG steps k0..k1 only: pos, heading
    and up_z keep their sample before step k0 (index 0 is the start)."""
    end = None if k1 is None else k1 + 1
    return SimOut(*(a[:, k0:end] if f in ("pos", "heading", "up_z") else a[:, k0:k1]
                    for f, a in zip(SimOut._fields, outs)))


def segment_metrics(plant: Plant, drive: drive_mod.Command, outs: SimOut, seconds: float) -> list[dict]:
    """Means over starts of the metrics of each stretch between the command's breakpoints
    (and the run's start and end); ``fell`` is whether any start fell in it."""
    out = []
    edges = drive.breakpoints(seconds)
    for t0, t1 in itertools.pairwise(edges):
        k0, k1 = round(t0 / plant.T), round(t1 / plant.T)
        if k1 <= k0:
            continue
        per = batch_metrics(plant, window(outs, k0, k1))
        row = {"t0": t0, "t1": t1, "d0": float(drive.at(t0)), "d1": float(drive.at(t1))}
        row.update({k: float(np.mean(np.asarray(v, float))) for k, v in per.items() if k != "fell"})
        row["fell_fraction"] = float(np.mean(np.asarray(per["fell"], float)))
        row["fell"] = bool(np.any(np.asarray(per["fell"])))
        out.append(row)
    return out


def grad(robot: Robot, config: CPGConfig, seconds: float, seed: int = 0, objective: str = "forward",
         n_starts: int = DEFAULT_STARTS, warmup: float = DEFAULT_WARMUP, world: str | None = None) -> tuple[float, CPGParams]:
    """The objective :func:`evaluate` reports and its gradient w.r.t. the CPG params
    (params with drive maps at their default drive)."""
    robot.check_config(config)
    drive = None if config.default_drive is None else drive_mod.constant_command(config.default_drive)
    f = make_objective(robot, seconds, objective, n_starts, seed, init=config.init, warmup=warmup, T=float(config.T),
                       drive=drive, world=world)
    check_differentiable(f.plant)
    value, g = _value_and_grad(f)(jax.tree.map(jnp.asarray, config.params))
    return float(value), jax.tree.map(np.asarray, g)


def _value_and_grad(f):
    return jax.jit(jax.value_and_grad(f))


def foot_names(plant: Plant) -> tuple[str, ...]:
    import mujoco

    return tuple(_name(plant.mj_model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in plant.foot_geoms)


def to_run(plant: Plant, config: CPGConfig, outputs: SimOut, start: int = 0, drive: drive_mod.Command | None = None):
    """One start of an evaluation as a :class:`cpgjax.runs.Run` (for ``cpgjax plot``);
    time counts from the end of the warm-up. With drive maps the run records the
    drive command at each sample's time (``drive``, else the config's default)."""
    from cpgjax import runs

    runs.require_phase(config.model)
    pick = jax.tree.map(lambda a: np.asarray(a[start]), outputs)
    n = len(pick.theta)
    t = np.arange(1, n + 1) * plant.T
    levels = None
    if getattr(config.params, "drive", None) is not None:
        levels = (drive or drive_mod.constant_command(config.default_drive)).at(t)
    return runs.Run(
        joints=tuple(config.joints), t=t, theta=pick.theta, phase=pick.phase,
        feet=foot_names(plant), contact=pick.contact, torso_xy=pick.pos[1:, :2], name=config.name or "",
        drive=levels,
    )
