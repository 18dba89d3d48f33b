"""The robot registry: which MJCF model, which actuator each oscillator drives and how.

Joint names, signs, offsets and limits live in the registry (this module's classes,
filled in by one module per robot) and nowhere else. A set-point
``theta`` from oscillator i becomes the actuator's control

    ctrl = clip(sign * theta + offset, lo, hi)

where ``[lo, hi]`` is the actuator joint's range in the MJCF (intersected with the
actuator's ctrlrange), unless the map names a tighter clamp. A map may instead read a
linear combination of oscillators, ``theta = sum_k w_k theta_k`` (the salamander's body
joint is its left minus its right oscillator), and may read the oscillators' phases
instead of their outputs (``source="phase"``: a joint that rotates continuously with
the phase, the salamander's limbs). Robots with such maps list their network's
oscillators (``Robot.network``).

This module holds what every robot is made of (:class:`JointMap`, :class:`Robot`) and
how a map is resolved against a MuJoCo model (:func:`resolve`); each robot is a module
of its own beside it (:mod:`cpgjax.robots.hexapod3`, ``salamander``, ``fish3``), and
:mod:`cpgjax.robots` lists them (``ROBOTS``, ``get_robot``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from cpgjax.errors import InputError, ModelError
from cpgjax.params import CPGConfig

if TYPE_CHECKING:  # MuJoCo's C library, imported where a model is read (never MJX here)
    import mujoco

_PACKAGE = Path(__file__).resolve().parents[1]  # cpgjax/


def mjcf_path(filename: str) -> Path:
    """Find a model file: ``mjcf/`` beside the package (a checkout or an editable
    install), then ``cpgjax/mjcf/`` inside it (a wheel that ships the models)."""
    for folder in (_PACKAGE.parent / "mjcf", _PACKAGE / "mjcf"):
        path = folder / filename
        if path.is_file():
            return path
    raise ModelError(f"model file '{filename}' not found in {_PACKAGE.parent / 'mjcf'} or {_PACKAGE / 'mjcf'}")


SOURCES = ("output", "phase")  # what a map reads of its oscillators


@dataclasses.dataclass(frozen=True)
class JointMap:
    """How oscillators drive one actuator.

    Attributes:
      oscillator: the oscillator's name (a params file's ``joints`` entry), or
        ``((name, weight), ...)``: the set-point is then the weighted sum of those
        oscillators' values (e.g. ``(("body_l0", 1.0), ("body_r0", -1.0))``).
      actuator: the MJCF actuator's name.
      sign: +1 or -1, set-point direction to actuator direction.
      offset: rad, added after the sign (the actuator's angle at set-point 0).
      clamp: optional (lo, hi) rad; None takes the joint's range from the MJCF.
      source: ``"output"`` (default): the oscillators' set-points theta;
        ``"phase"``: their phases phi (unbounded: the joint turns round with the phase).
    """

    oscillator: str | tuple[tuple[str, float], ...]
    actuator: str
    sign: float = 1.0
    offset: float = 0.0
    clamp: tuple[float, float] | None = None
    source: str = "output"

    def __post_init__(self):
        if self.source not in SOURCES:
            raise ModelError(f"joint map of actuator '{self.actuator}': source '{self.source}' is not one of {', '.join(SOURCES)}")
        for name, w in self.terms:
            if not math.isfinite(w):
                raise ModelError(f"joint map of actuator '{self.actuator}': weight of '{name}' is not finite")

    @property
    def terms(self) -> tuple[tuple[str, float], ...]:
        """``((oscillator, weight), ...)``: one term of weight 1 for a plain map."""
        if isinstance(self.oscillator, str):
            return ((self.oscillator, 1.0),)
        return tuple((str(n), float(w)) for n, w in self.oscillator)

    @property
    def single(self) -> bool:
        """One oscillator's output, weight 1: the map the firmware can run."""
        return isinstance(self.oscillator, str) and self.source == "output"

    def describe(self) -> str:
        terms = " ".join(f"{'-' if w < 0 else '+'} {'' if abs(w) == 1 else f'{abs(w):g} '}{n}" for n, w in self.terms)
        return f"{self.source}s ({terms.removeprefix('+ ')})"


@dataclasses.dataclass(frozen=True)
class Robot:
    """A robot the simulator can run.

    Attributes:
      name: registry key.
      mjcf: file name under ``mjcf/``.
      joints: one :class:`JointMap` per actuator; with plain maps (one oscillator
        each) in network order; a network may have more oscillators after the robot's
        (hidden: they only couple).
      torso: the body whose pose the objectives measure.
      gaits: names of the built-in gaits.
      gait_fn: name -> CPGConfig for those gaits.
      fall_up_z: the torso counts as fallen when its up axis' z component drops below.
      description: one line for people.
      network: the robot's oscillators in network order, where maps combine several
        (every name a map reads must be in it); empty (default): each plain map's
        oscillator, in map order.
      world: the world it runs in unless told otherwise (:data:`cpgjax.media.WORLDS`:
        ``ground``, ``water``, ``pool``).
      feet: geom names of the feet, which ``contact`` feedback reads (cpgjax.feedback).
      imu: site name of the IMU, which ``imu`` feedback reads (roll, pitch); None: none.
      light_sensors: site names of light sensors (``light`` feedback; each looks along
        its site's x axis).
      light: site name of the light source those sensors see; None: no light.
      light_distance: m, the distance at which a sensor facing the light reads 1/2
        (intensity falls off as 1 / (1 + (d / light_distance)^2)).
    """

    name: str
    mjcf: str
    joints: tuple[JointMap, ...]
    torso: str
    gaits: tuple[str, ...]
    gait_fn: Callable[[str], CPGConfig]
    fall_up_z: float = 0.5
    description: str = ""
    network: tuple[str, ...] = ()
    world: str = "ground"
    feet: tuple[str, ...] = ()
    imu: str | None = None
    light_sensors: tuple[str, ...] = ()
    light: str | None = None
    light_distance: float = 1.0

    def __post_init__(self):
        if not self.network and not all(isinstance(j.oscillator, str) for j in self.joints):
            raise ModelError(f"robot '{self.name}': maps that combine oscillators need the robot's network (Robot.network)")
        known = set(self.oscillators)
        for j in self.joints:
            for name, _ in j.terms:
                if name not in known:
                    raise ModelError(f"robot '{self.name}': actuator '{j.actuator}' reads '{name}', not one of its oscillators")

    @property
    def oscillators(self) -> tuple[str, ...]:
        if self.network:
            return tuple(self.network)
        return tuple(j.oscillator for j in self.joints)

    @property
    def mjcf_path(self) -> Path:
        return mjcf_path(self.mjcf)

    def gait(self, name: str) -> CPGConfig:
        if name not in self.gaits:
            raise InputError(f"robot '{self.name}' has no gait '{name}' (choose from {', '.join(self.gaits)})")
        return self.gait_fn(name)

    def hidden(self, config: CPGConfig) -> tuple[str, ...]:
        """The config's hidden oscillators: those after the robot's, which drive no
        actuator and only couple (the seed's "additional oscillators")."""
        return tuple(config.joints[len(self.oscillators):])

    def feedback_names(self, sensor: str) -> tuple[str, ...]:
        """What a feedback spec's ``source`` may name for ``sensor`` on this robot."""
        from cpgjax import feedback

        if sensor == "contact":
            return self.feet
        if sensor == "joint":
            return self.oscillators
        if sensor == "imu":
            return feedback.IMU_AXES if self.imu else ()
        if sensor == "light":
            return self.light_sensors if self.light else ()
        return ()

    def check_feedback(self, config: CPGConfig) -> None:
        """Every feedback source names something this robot has (before any compile)."""
        fb = getattr(config.params, "feedback", None)
        for spec in () if fb is None else fb.specs:
            have = self.feedback_names(spec.sensor)
            for name, _ in spec.sources():
                if name not in have:
                    what = f"choose from {', '.join(have)}" if have else f"the robot has no {spec.sensor} sensors"
                    raise InputError(f"feedback '{spec.name}': robot '{self.name}' has no {spec.sensor} source '{name}' ({what})")

    def _check_phase_maps(self, config: CPGConfig) -> None:
        """Joints that turn with a phase need a model that has one."""
        from cpgjax.network import has_phase
        from cpgjax.oscillators import MODELS

        model = getattr(config, "model", "phase")
        if any(j.source == "phase" for j in self.joints) and not has_phase(MODELS[model]):
            raise InputError(f"robot '{self.name}' turns joints with the oscillators' phases; model '{model}' has none")

    def check_config(self, config: CPGConfig) -> None:
        """A params file must name this robot's oscillators first, in this order; any
        oscillators after them are hidden (they couple, drive no actuator). Any model of
        :data:`cpgjax.oscillators.MODELS` may drive: its outputs are the set-points, rad."""
        joints, mine = tuple(config.joints), self.oscillators
        if joints[: len(mine)] == mine:
            self._check_phase_maps(config)
            self.check_feedback(config)
            return
        early = [j for j in joints[: len(mine)] if j not in mine]  # hidden ones placed among the robot's
        missing = [j for j in mine if j not in joints]
        if missing:
            why = f"it lacks {', '.join(repr(j) for j in missing)}"
        elif early:
            why = f"hidden oscillators ({', '.join(repr(j) for j in early)}) must come after the robot's"
        else:
            why = "they are in another order"
        raise InputError(
            f"params joints {list(joints)} do not match robot '{self.name}' oscillators {list(mine)}: {why}"
            " (the robot's come first, in that order; any after them are hidden: they couple, drive no actuator)"
        )


# --------------------------------------------------------------------------- against a model
# The simulator (cpgjax.sim) and the firmware export (cpgjax.export) both resolve a
# map here, with MuJoCo's C model only, so the board clamps where the simulator does.


@dataclasses.dataclass(frozen=True)
class Resolved:
    """A :class:`JointMap` resolved against a MuJoCo model.

    Attributes:
      actuator: actuator id.
      joint: id of the joint it drives.
      lo, hi: rad, the clamp of ``ctrl``: the joint's range (if limited), intersected
        with the actuator's ctrlrange (if limited) and the map's clamp (if any);
        infinite where nothing limits it.
    """

    actuator: int
    joint: int
    lo: float
    hi: float


def load_model(path) -> mujoco.MjModel:
    import mujoco

    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:
        raise ModelError(f"{path}: {' '.join(str(err).split())}") from None


def resolve(m: mujoco.MjModel, jm: JointMap, source: str) -> Resolved:
    """Find ``jm``'s actuator in ``m`` and the range its control is clamped to.

    Raises:
      ModelError: the model has no such actuator (the message lists those it has), or
        the actuator does not drive a hinge joint.
    """
    import mujoco

    a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, jm.actuator)
    if a < 0:
        what = f"oscillator '{jm.oscillator}'" if jm.single else jm.describe()
        have = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or f"#{i}" for i in range(m.nu)]
        raise ModelError(
            f"{source}: no actuator '{jm.actuator}' for {what} (the model has: {', '.join(have) or 'none'})"
        )
    if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
        raise ModelError(f"{source}: actuator '{jm.actuator}' must drive a joint")
    j = int(m.actuator_trnid[a, 0])
    if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
        kind = mujoco.mjtJoint(m.jnt_type[j]).name.removeprefix("mjJNT_").lower()
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
        raise ModelError(f"{source}: actuator '{jm.actuator}' drives {kind} joint '{name}'; an oscillator sets a hinge's angle (rad)")
    lo, hi = (float(m.jnt_range[j, 0]), float(m.jnt_range[j, 1])) if m.jnt_limited[j] else (-math.inf, math.inf)
    if m.actuator_ctrllimited[a]:
        lo, hi = max(lo, float(m.actuator_ctrlrange[a, 0])), min(hi, float(m.actuator_ctrlrange[a, 1]))
    if jm.clamp is not None:
        lo, hi = max(lo, float(jm.clamp[0])), min(hi, float(jm.clamp[1]))
    return Resolved(actuator=int(a), joint=j, lo=lo, hi=hi)


def resolve_robot(robot: Robot) -> tuple[Resolved, ...]:
    """Every joint map of ``robot`` against its own MJCF (read with MuJoCo's C library)."""
    m = load_model(robot.mjcf_path)
    return tuple(resolve(m, jm, robot.mjcf) for jm in robot.joints)
