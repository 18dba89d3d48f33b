"""hexapod3: the seed's 3-servo micro hexapod (mjcf/hexapod3.xml), driven by the seed's
three oscillators; its gaits are the seed's table (:mod:`cpgjax.gaits`, which the CPG
alone and the exporter read without a robot).

hexapod3 sign conventions (from the mechanism's geometry; the MJCF's joint axes are
plain right-hand-rule axes, x forward, y left, z up):

* ``left``, ``right``: a positive set-point swings that side's legs forward (feet
  towards +x). The left legs stand at +y, so a forward swing is a negative rotation
  about +z (sign -1); the right legs stand at -y (sign +1). This is the usual mirrored
  servo mounting (or ``write(90 + theta)`` on one side and ``90 - theta`` on the other).
* ``middle``: a positive set-point presses the left middle foot down, lifting the left
  front and back feet, so the right front and back feet and the left middle foot carry
  the robot. That is a negative roll about +x (sign -1).

The seed does not state either convention. These are the ones under which the seed's
forward row walks forward (its stance side sweeps backward while the other side is
lifted); with the middle sign flipped, forward and backward swap, and with the two side
signs equal, the walking rows turn in place and the turning rows walk. docs/sim.md
holds the reasoning and the measured displacements.
"""

from __future__ import annotations

from cpgjax import gaits
from cpgjax.robots.registry import JointMap, Robot

HEXAPOD3 = Robot(
    name="hexapod3",
    mjcf="hexapod3.xml",
    joints=(
        JointMap("middle", "middle", sign=-1.0),
        JointMap("left", "left", sign=-1.0),
        JointMap("right", "right", sign=1.0),
    ),
    torso="torso",
    gaits=gaits.BUILTIN,
    gait_fn=gaits.hexapod_gait,
    description="the seed's 3-servo micro hexapod (Thingiverse thing:5156), SG90-class servos",
    feet=("foot_lf", "foot_lb", "foot_rf", "foot_rb", "foot_ml", "foot_mr"),
    imu="imu",
)
