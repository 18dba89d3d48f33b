"""The salamander robot (mjcf/salamander.xml) as a registry robot: how Ijspeert's
20-oscillator network (:func:`cpgjax.networks.salamander_drive`) drives its ten
actuators, its gaits, and the world it runs in. docs/salamander.md says why.

* Body: joint ``joint_k`` (k = 1..6, head to tail) is set to the left minus the right
  oscillator of body segment k - 1, ``theta = x_l - x_r`` (Ijspeert 2007: the
  difference of the two sides' motoneuron outputs), with sign -1: a positive yaw of
  ``joint_k`` about +z swings the body behind it to the right (the right side
  shortens), so a positive set-point, the left oscillator ahead, shortens the left
  side, as the left muscles would. Measured: with sign +1 the walk goes backwards
  (-0.13 m in 3 s at d = 2, against +0.13 m). The network has eight segments; the
  last two (behind ``joint_6``: the passive tail) drive nothing and only couple.
* Limbs: each limb joint rotates continuously with its oscillator's phase,
  ``angle = phi`` (the paper's limbs rotate, they do not swing): phase 0 points the leg
  straight down, and a growing phase sweeps the foot backwards under the body (a
  positive rotation about the body's lateral axis +y), so every limb pushes the robot
  forward while its foot is down. Above d = 3 the limb oscillators stop (Ijspeert's
  drive maps) and the limbs stay where their phases stopped.

The default world is the pool (:func:`cpgjax.media.pool`): ground up to x = 1 m, water
12 cm deep beyond; the head starts at x = 0.5 m facing the water.
"""

from __future__ import annotations

from cpgjax import networks
from cpgjax.params import CPGConfig
from cpgjax.robots import JointMap, Robot

BODY_JOINTS = 6  # actuated yaw joints, head to tail
LIMBS = ("limb_lf", "limb_rf", "limb_lh", "limb_rh")  # oscillator = actuator name
WALK_DRIVE = 2.0  # Ijspeert's walking range is 1 <= d <= 3
SWIM_DRIVE = 4.0  # swimming: 3 < d <= 5 (limbs off)
GAIT_DRIVES = {"walk": WALK_DRIVE, "swim": SWIM_DRIVE}
LENGTH = 0.85  # m, head to tail tip (the MJCF's, published)


def _body(k: int) -> JointMap:
    return JointMap(((f"body_l{k}", 1.0), (f"body_r{k}", -1.0)), f"joint_{k + 1}", sign=-1.0)


JOINTS = tuple(_body(k) for k in range(BODY_JOINTS)) + tuple(JointMap(limb, limb, source="phase") for limb in LIMBS)


def gait(name: str) -> CPGConfig:
    """The drive-map network at the gait's drive (``walk`` 2, ``swim`` 4): one params set
    for every drive, so ``--drive`` ramps from one gait into the other."""
    return networks.salamander_drive(default=GAIT_DRIVES[name]).replace(name=f"salamander_{name}")


SALAMANDER = Robot(
    name="salamander",
    mjcf="salamander.xml",
    joints=JOINTS,
    torso="head",
    gaits=tuple(GAIT_DRIVES),
    gait_fn=gait,
    network=networks.SALAMANDER_JOINTS,
    world="pool",
    description="Salamandra robotica (Ijspeert et al. 2007): 6 body joints, 4 rotating limbs, walks and swims",
)

# Registers itself; cpgjax.robots imports this module at its end (either may be imported first).
from cpgjax import robots as _robots  # noqa: E402

_robots.ROBOTS[SALAMANDER.name] = SALAMANDER
