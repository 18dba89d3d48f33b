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
model, at 0.6 rad, swims fastest near 1.5 Hz (docs/fish.md), where the caudal servo's
peak speed (5.7 rad/s) reaches its no-load speed (6 rad/s).

Phototaxis (Crespi et al. 2008, after Braitenberg): two light sensors on the front
corners (sites light_l, light_r, each facing 45 degrees outwards; intensity
``(1 + cos a) / 2 / (1 + (d / LIGHT_DISTANCE)^2)`` from the light site, cpgjax.sensors)
each modulate the opposite pectoral fin through the CPG's offset (a ``light`` /
``offset`` feedback term, cpgjax.feedback): ``X_l = G - G s_r``, ``X_r = G - G s_l``.
Without light both fins brake (pitched G, clamped at the joint's 80 degrees); light on
one side releases the far fin's brake, so the fish turns towards the light (the
crossed connection of Braitenberg's vehicle 2b, with a brake in place of a motor).
Swapping the sensors turns it away.

The fish lives in water: :class:`Swimmer` is a registry robot with the water it
swims in (cpgjax.media), which the simulator's evaluation protocol applies unless a
caller passes another medium (:func:`cpgjax.media.default_medium`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from cpgjax import media
from cpgjax.errors import InputError
from cpgjax.feedback import Feedback, Spec
from cpgjax.params import CPGConfig, CPGParams, CPGState, validate
from cpgjax.robots.registry import JointMap, Robot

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
LIGHT_SENSORS = ("light_l", "light_r")  # sites of mjcf/fish3.xml
# m: a sensor facing the light reads 1/2 at this distance (cpgjax.sensors). At 5 m the
# intensity changes by 1.3 x between the start (10 body lengths) and the light:
# the taxis steers by bearing. At 2.9 m both fins stay braked near the start and the
# fish never approaches (docs/fish.md).
LIGHT_DISTANCE = 5.0
LIGHT_GAIN = 1.8  # rad per unit of intensity, and the pectorals' braking offset in the dark

# name -> (R, X) per oscillator (caudal, pectoral_l, pectoral_r)
_TABLE: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "forward": ((CAUDAL_R, 0.0, 0.0), (0.0, 0.0, 0.0)),  # caudal fin beats, pectorals level
    "turn_left": ((CAUDAL_R, 0.0, 0.0), (TURN_CAUDAL_X, TURN_PECTORAL_X, 0.0)),  # caudal left, left fin brakes
    "turn_right": ((CAUDAL_R, 0.0, 0.0), (-TURN_CAUDAL_X, 0.0, TURN_PECTORAL_X)),
}
# forward, each light sensor releasing the opposite pectoral fin's brake; and the same
# with the two sensors swapped (it turns away)
PHOTOTAXIS = ("phototaxis", "phototaxis_swapped")
GAITS = tuple(_TABLE) + PHOTOTAXIS


def _check(name: str) -> str:
    if name not in GAITS:
        raise InputError(f"unknown fish3 gait '{name}' (choose from {', '.join(GAITS)})")
    return name


def light_feedback(crossed: float = -LIGHT_GAIN, uncrossed: float = 0.0) -> Feedback:
    """The light sensors' four possible connections to the pectoral offsets, with their
    gains: each sensor to the opposite fin (``crossed``) and to its own side's fin
    (``uncrossed``). Phototaxis is (-G, 0); the swapped sensors are (0, -G); (0, 0) is
    open loop, bit for bit (cpgjax.feedback), in a program of the same shape."""
    pl, pr = JOINTS.index("pectoral_l"), JOINTS.index("pectoral_r")
    specs = (
        Spec("light_r>pectoral_l", "light", ("light_r",), pl, "offset"),
        Spec("light_l>pectoral_r", "light", ("light_l",), pr, "offset"),
        Spec("light_l>pectoral_l", "light", ("light_l",), pl, "offset"),
        Spec("light_r>pectoral_r", "light", ("light_r",), pr, "offset"),
    )
    return Feedback(specs, np.array([crossed, crossed, uncrossed, uncrossed], float))


def params(name: str = "forward") -> CPGParams:
    """Crespi's three-oscillator network with one gait's amplitudes and offsets (and,
    for the phototaxis gaits, the light feedback)."""
    if name in PHOTOTAXIS:
        p = params("forward")
        fb = light_feedback(-LIGHT_GAIN, 0.0) if name == "phototaxis" else light_feedback(0.0, -LIGHT_GAIN)
        return p._replace(X=np.array([0.0, LIGHT_GAIN, LIGHT_GAIN]), feedback=fb)
    R, X = _TABLE[_check(name)]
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


def cycle_state(p: CPGParams, dtype=None) -> CPGState:
    """The CPG on its locked cycle, amplitudes and offsets at their targets R and X: a
    start that swims from the first step (no ramp, no warm-up)."""
    import jax.numpy as jnp

    z = jnp.zeros(len(JOINTS), dtype)
    phi = jnp.asarray([0.0, -LAG, -LAG], dtype)
    return CPGState(phi, jnp.asarray(p.R, dtype), z, jnp.asarray(p.X, dtype), z)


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
    light_sensors=LIGHT_SENSORS,
    light="light",
    light_distance=LIGHT_DISTANCE,
)
