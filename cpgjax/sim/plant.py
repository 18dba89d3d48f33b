"""The plant: a robot's MuJoCo model compiled for MJX, with its oscillator-to-actuator
map resolved (:class:`Plant`, built once per robot and CPG step, :func:`load_plant`).

Everything the rollout (:mod:`cpgjax.sim.scan`) and the evaluation protocol
(:mod:`cpgjax.sim.protocol`) take as static lives here: actuator ids and qpos
addresses, the map's signs, offsets, clamps and weights, the torso, the feet.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import sys
from typing import TYPE_CHECKING

import jax
import numpy as np

from cpgjax import network, robots
from cpgjax.errors import InputError, ModelError
from cpgjax.robots import Robot

if TYPE_CHECKING:  # imported lazily at run time (see _mjx)
    import mujoco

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


def foot_names(plant: Plant) -> tuple[str, ...]:
    import mujoco

    return tuple(_name(plant.mj_model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in plant.foot_geoms)
