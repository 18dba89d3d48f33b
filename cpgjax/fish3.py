"""fish3: a boxfish robot with a caudal fin and two pectoral fins (mjcf/fish3.xml),
after Crespi's BoxyBot (Lachat, Crespi and Ijspeert 2006; Crespi et al. 2008), and
its CPG: three amplitude-controlled phase oscillators, one per fin.

Sign conventions (the MJCF's joint axes are plain right-hand-rule axes, x forward, y
left, z up):

* ``caudal``: a positive set-point swings the fin blade to the fish's left (+y). The
  caudal hinge turns about +z with the blade behind it (at -x), so that is a negative
  joint angle (sign -1). A positive caudal offset X turns the fish left
  (counter-clockwise seen from above), like a rudder held to the left.
* ``pectoral_l``, ``pectoral_r``: a positive set-point pitches the fin's leading edge
  down (a positive rotation about +y, sign +1 on both sides). At 0 the fin is
  horizontal, edge-on to forward motion; pitched either way it brakes its side of the
  body, so a left offset turns the fish left.

Both were measured, not assumed: docs/fish.md has the displacements.

The network is Crespi's three oscillators with the RoFish port's gains (a_r = a_x = 20,
w = 5 between the caudal and each pectoral oscillator, phase biases 0.7 rad, the
pectorals lagging the caudal). Its frequency is 1.5 Hz, not RoFish's 3.5 rad/s: this
model swims fastest near 1.5 Hz at 0.6 rad (docs/fish.md), where the caudal servo's
peak speed (5.7 rad/s) reaches its no-load speed (6 rad/s).

The fish lives in water: :class:`Swimmer` is a registry robot with the water it
swims in (cpgjax.media), which the simulator's evaluation protocol applies unless a
caller passes another medium (:func:`cpgjax.sim.default_medium`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from cpgjax import media, robots
from cpgjax.errors import InputError
from cpgjax.params import CPGConfig, CPGParams, CPGState, validate
from cpgjax.robots import JointMap, Robot

JOINTS = ("caudal", "pectoral_l", "pectoral_r")
BODY_LENGTH = 0.29  # m, nose to the caudal fin's trailing edge at rest (mjcf/fish3.xml)
# The pool of mjcf/fish3.xml: the floor lies at z = -0.5 m, the simulator starts the
# fish with its keel at z = 0; the surface at z = 0.1 m keeps the (1 % buoyant) body
# floating just under it, its top about 5 mm down.
WATER = media.Water(surface_z=0.1)

OMEGA = 2 * math.pi * 1.5  # rad/s
GAIN = 20.0  # a_r = a_x, rad/s (RoFish)
COUPLING = 5.0  # 1/s, caudal <-> each pectoral (RoFish)
LAG = 0.7  # rad, each pectoral behind the caudal (RoFish's neighbour bias)
CAUDAL_R = 0.6  # rad, the caudal amplitude of every gait
TURN_CAUDAL_X = 0.3  # rad, caudal offset of the turning gaits
TURN_PECTORAL_X = 1.0  # rad, pitch of the braking pectoral fin in the turning gaits

# name -> (R, X) per oscillator (caudal, pectoral_l, pectoral_r), one-line description
_TABLE: dict[str, tuple[tuple[float, float, float], tuple[float, float, float], str]] = {
    "forward": ((CAUDAL_R, 0.0, 0.0), (0.0, 0.0, 0.0), "caudal fin beats, pectorals level"),
    "turn_left": ((CAUDAL_R, 0.0, 0.0), (TURN_CAUDAL_X, TURN_PECTORAL_X, 0.0),
                  "caudal offset left, left pectoral brakes"),
    "turn_right": ((CAUDAL_R, 0.0, 0.0), (-TURN_CAUDAL_X, 0.0, TURN_PECTORAL_X),
                   "caudal offset right, right pectoral brakes"),
}
GAITS = tuple(_TABLE)


def describe(name: str) -> str:
    return _TABLE[_check(name)][2]


def _check(name: str) -> str:
    if name not in _TABLE:
        raise InputError(f"unknown fish3 gait '{name}' (choose from {', '.join(GAITS)})")
    return name


def params(name: str = "forward") -> CPGParams:
    """Crespi's three-oscillator network with one gait's amplitudes and offsets."""
    R, X, _ = _TABLE[_check(name)]
    n = len(JOINTS)
    w, phi = np.zeros((n, n)), np.zeros((n, n))
    for p in (1, 2):
        # w[i, j] couples j into i and locks phi_j - phi_i at phi[i, j].
        w[0, p] = w[p, 0] = COUPLING
        phi[p, 0], phi[0, p] = LAG, -LAG
    return CPGParams(omega=np.full(n, OMEGA), w=w, phi=phi, R=np.array(R), X=np.array(X),
                     a_r=np.float64(GAIN), a_x=np.float64(GAIN))


def gait(name: str, T: float = 0.01) -> CPGConfig:
    """A whole params file: the gait's params, phases on the locked pattern, fins at rest."""
    z = np.zeros(len(JOINTS))
    init = CPGState(phi=np.array([0.0, -LAG, -LAG]), r=z, dr=z, x=z, dx=z)
    return validate(CPGConfig(JOINTS, params(name), init, T, name=name), f"fish3 gait '{name}'")


@dataclasses.dataclass(frozen=True)
class Swimmer(Robot):
    """A registry robot that lives in water.

    Attributes:
      water: the :class:`cpgjax.media.Water` it swims in by default.
    """

    water: media.Water = WATER


FISH3 = Swimmer(
    name="fish3",
    mjcf="fish3.xml",
    joints=(
        JointMap("caudal", "caudal", sign=-1.0),
        JointMap("pectoral_l", "pectoral_l", sign=1.0),
        JointMap("pectoral_r", "pectoral_r", sign=1.0),
    ),
    torso="body",
    gaits=GAITS,
    gait_fn=gait,
    description="a boxfish robot after Crespi's BoxyBot: caudal fin and two pectoral fins, in water",
)

robots.ROBOTS[FISH3.name] = FISH3
