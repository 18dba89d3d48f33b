<!--
  fish3: a boxfish-like swimming robot with three actuated fins, after BoxyBot
  (Lachat, Crespi and Ijspeert 2006, "BoxyBot: a swimming and crawling fish robot
  controlled by a central pattern generator"; Crespi et al. 2008 ran phototaxis on it):
  a rigid box body, one caudal fin, two pectoral fins. No open simulator model of
  BoxyBot was found: every dimension and mass below is an ASSUMPTION.

  Layout:
    body (the free body, the "torso" objectives measure): a box; caudal_joint (yaw,
    axis z, actuated) at its rear carries the caudal peduncle, and fin_joint (yaw,
    PASSIVE: a spring, ASSUMPTION) carries the caudal fin blade: a flexible fin in two
    rigid pieces. cpgjax's water (cpgjax/media.py) is drag and buoyancy only (no added
    mass, no lift); the passive joint lets the blade lag the peduncle, a short
    travelling wave, which swam 0.143 m/s against 0.107 m/s with the blade rigid
    (docs/fish.md).
    Pectoral fins: one on each side, hinge about the body's lateral axis (y) at the
    fin's mid-chord; zero = fin horizontal (edge-on to forward motion); a pitched fin
    brakes its side, which is how the offsets steer. The sign that turns a set-point
    into a joint angle lives in cpgjax/fish3.py only.
    Light sensors: sites light_l and light_r on the front corners, each facing 45 deg
    outwards (its x axis); cpgjax/fish3.py reads their poses.

  Frame: x forward, y left, z up.

  Dimensions and masses: ASSUMPTIONS (BoxyBot's photographs: a box of about 20 cm with
  a tail fin; no published numbers used):
    * body box 180 x 90 x 80 mm, with a 5 mm keel sphere under it (the only geom the
      floor pair sees);
    * caudal peduncle 40 x 8 x 50 mm, fin blade 70 x 3 x 90 mm: length 0.29 m overall
      (cpgjax/fish3.py BODY_LENGTH);
    * pectoral fins 60 mm chord x 80 mm span x 3 mm, hinge 30 mm ahead of the body's
      centre, 10 mm below it, on the body's sides (fins of 50 x 60 mm turned the fish
      less than half as fast);
    * about neutrally buoyant: each fin's mass is water's density times the volume the
      water model sees (cpgjax.media.links_from_model; geom density 1000); the body's
      explicit inertial is 1 % lighter than the water it displaces (1.2835 kg for
      1.2965e-3 m^3), 1.347 kg in all against 1.360 kg of water. Exactly neutral, the
      swimming fish drifted up or down by 1-2 cm/s (a few mN of net vertical force from
      the fin's wake, which nothing in the model holds); 1 % buoyant, it floats just
      under the surface, which holds its depth. The body's centre of mass sits 25 mm
      below its centre of buoyancy (battery low), so buoyancy rights it in roll and
      pitch.

  Servos (ASSUMPTIONS, hobby servos in a sealed box; BoxyBot's are not published),
  modelled like hexapod3.xml's: kp = stall torque / 10 deg, forcerange = stall torque,
  joint damping = stall torque / no-load speed (back-EMF speed limit):
    * caudal: stall 0.4 N m, no-load 6 rad/s: kp 2.3 N m/rad, damping 0.067 N m s/rad,
      armature 0.001 kg m^2, range +-60 deg;
    * pectorals: stall 0.2 N m, no-load 6 rad/s: kp 1.15, damping 0.033, armature
      5e-4, range +-80 deg (the firmware export's default servo pulses, 544-2400 us,
      reach +-81 deg);
    * fin_joint: passive, stiffness 0.05 N m/rad, damping 0.002 N m s/rad, armature
      2e-4 (numerical: it keeps the explicit drag on the light blade stable), range
      +-60 deg.
    With explicit Euler at 5 ms, damping x timestep / armature stays below 0.35, the
    margin salamander.xml's values were chosen for.

  The pool: floor plane at z = -0.5 m; the simulator places the keel at z = 0 at the
  start, so the fish starts half a metre above the floor; the water surface is at
  z = +0.1 m (cpgjax/fish3.py WATER), the body's top 1 cm under it.
  The light: site "light", 2.9 m (ten body lengths) to the left of the start, at the
  body's height: the start faces 90 degrees away from it (the phototaxis runs of
  docs/fish.md; move it with the model's site_pos). No fluid options: water is cpgjax's own force
  model, applied through xfrc_applied.

  MJX settings as hexapod3.xml: Euler, timestep 5 ms (2 steps per 10 ms CPG step),
  iterations="1" (gradients), ls_iterations 4, eulerdamp off, one contact pair (keel
  and floor, soft onset).
-->
<mujoco model="fish3">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="1" ls_iterations="4" integrator="Euler">
    <flag eulerdamp="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" density="1000" rgba="0.95 0.8 0.1 1"/>
    <default class="caudal">
      <joint type="hinge" axis="0 0 1" range="-1.0472 1.0472" armature="0.001" damping="0.067"/>
      <position kp="2.3" forcerange="-0.4 0.4" ctrllimited="true" ctrlrange="-1.0472 1.0472"/>
    </default>
    <default class="pectoral">
      <joint type="hinge" axis="0 1 0" range="-1.3963 1.3963" armature="0.0005" damping="0.033"/>
      <geom type="box" size="0.03 0.04 0.0015" rgba="0.2 0.5 0.9 0.8"/>
      <position kp="1.15" forcerange="-0.2 0.2" ctrllimited="true" ctrlrange="-1.3963 1.3963"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" pos="0 0 -0.5" size="20 20 0.1" rgba="0.3 0.5 0.7 1"/>
    <site name="light" pos="0 2.9 0.05" size="0.03" rgba="1 1 0.6 1"/>
    <body name="body" pos="0 0 0.05">
      <freejoint name="root"/>
      <inertial pos="0 0 -0.025" mass="1.2835" diaginertia="1.567e-3 4.19e-3 4.376e-3"/>
      <geom name="body" type="box" size="0.09 0.045 0.04" density="0"/>
      <geom name="keel" type="sphere" size="0.005" pos="0 0 -0.045" density="0"/>
      <site name="light_l" pos="0.09 0.045 0.02" euler="0 0 0.7854" size="0.006" rgba="1 1 1 1"/>
      <site name="light_r" pos="0.09 -0.045 0.02" euler="0 0 -0.7854" size="0.006" rgba="1 1 1 1"/>

      <body name="caudal" pos="-0.09 0 0">
        <joint name="caudal_joint" class="caudal"/>
        <geom name="peduncle" type="box" pos="-0.02 0 0" size="0.02 0.004 0.025"/>
        <body name="fin" pos="-0.04 0 0">
          <joint name="fin_joint" type="hinge" axis="0 0 1" range="-1.0472 1.0472" stiffness="0.05"
                 damping="0.002" armature="0.0002"/>
          <geom name="fin" type="box" pos="-0.035 0 0" size="0.035 0.0015 0.045" rgba="0.95 0.8 0.1 0.7"/>
        </body>
      </body>

      <body name="pectoral_l" pos="0.03 0.045 -0.01">
        <joint name="pectoral_l" class="pectoral"/>
        <geom name="pectoral_l" class="pectoral" pos="0 0.04 0"/>
      </body>
      <body name="pectoral_r" pos="0.03 -0.045 -0.01">
        <joint name="pectoral_r" class="pectoral"/>
        <geom name="pectoral_r" class="pectoral" pos="0 -0.04 0"/>
      </body>
    </body>
  </worldbody>

  <contact>
    <pair geom1="floor" geom2="keel" condim="3" friction="0.5 0.5" solref="0.02 1" solimp="0.01 0.95 0.005"/>
  </contact>

  <actuator>
    <position name="caudal" class="caudal" joint="caudal_joint"/>
    <position name="pectoral_l" class="pectoral" joint="pectoral_l"/>
    <position name="pectoral_r" class="pectoral" joint="pectoral_r"/>
  </actuator>
</mujoco>
