<!--
  hexapod3: the seed's 3-servo micro hexapod (Thingiverse thing:5156 by Ijon Tichy;
  the seed's Fig. 1: eight printed parts, nine screws, three 9 g servos).

  Mechanism (the seed, section "Experiments with a 3 DOF hexapod"):
    * left servo  - swings the left front and left back legs about vertical axes; the
      two legs are mechanically coupled (a parallel link), modelled as a joint equality
      left_back = left_front.
    * right servo - the same on the right.
    * middle servo - rolls the middle leg pair about the body's long axis, so that one
      middle foot presses down and lifts that side's front and back feet off the floor
      ("selects which of the sides makes ground contact").
  Zero joint angles are the seed's reference posture: side legs perpendicular to the
  body, middle segment flat.

  Frame: x forward, y left, z up. Joint axes are geometric (right-hand rule); the
  sign that turns a CPG set-point into a joint angle lives in cpgjax/robots.py only.

  Dimensions and masses: ASSUMPTIONS from the lead's description (body about 8-10 cm
  long, 3 x 9 g servos) and the SG90 datasheet, not measured on the printed parts:
    * body (frame + 3 servos) 90 x 40 x 25 mm, 36 g (3 x 9 g SG90 + about 9 g of PLA);
    * side legs: hinge 35 mm fore/aft of centre and 22 mm off the midline, foot 32 mm
      further out and 30 mm below the hinge, 2 g each (PLA);
    * middle leg pair: 110 mm tip to tip, feet 30 mm below the roll axis, 3 g;
    * feet: 4 mm spheres of PLA, friction 0.6 against a table (PLA on wood/laminate,
      0.4-0.7 in published tables); the control board and battery are off board
      (tethered), so they add no mass.
    Total 47 g.

  Servos (SG90 datasheet, 4.8 V): stall torque 1.8 kg cm = 0.176 N m; speed
  0.1 s / 60 deg = 10.5 rad/s no load.
    * position actuator kp = 1.0 N m/rad: the servo's P loop saturates at stall torque
      about 10 deg off target (0.176 / 0.175 rad);
    * forcerange +-0.176 N m: the stall torque;
    * joint damping 0.0168 N m s/rad = stall torque / no-load speed: the motor's
      back-EMF, so that at full torque the joint cannot exceed 10.5 rad/s;
    * armature 1e-4 kg m^2: reflected rotor inertia (about 1e-9 kg m^2 rotor times a
      gear ratio of about 1:300 squared) -- ASSUMPTION, order of magnitude only;
    * joint ranges: side +-60 deg, middle +-30 deg (where the printed parts would
      collide); the seed's amplitudes are 40 and 12 deg.

  MJX settings: iterations="1" (reverse-mode differentiation cannot pass the solver's
  while loop), few ls_iterations, eulerdamp off, and only six contact pairs (each
  foot against the floor) -- links never collide with each other or the floor, which
  was what made gradients NaN on the first toy model (docs/sim.md).
  Foot contacts: solref "0.02 1" (MuJoCo's default time constant) and solimp
  "0.01 0.95 0.005": the contact's impedance starts near 0 at first touch and reaches
  0.95 at 5 mm of penetration, so the contact force grows continuously from zero
  instead of jumping at touchdown (MuJoCo's default dmin = 0.9). That made each
  rollout 50-100x smoother in the CPG parameters and brought autodiff within 17 % of
  finite differences (docs/sim.md has the numbers). The cost: feet sink up to about
  2.7 mm into the floor (1.2 mm with the default solimp).
-->
<mujoco model="hexapod3">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="1" ls_iterations="4" integrator="Euler">
    <flag eulerdamp="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" density="0" rgba="0.9 0.9 0.9 1"/>
    <joint type="hinge" armature="1e-4" damping="0.0168" limited="true"/>
    <position kp="1.0" forcerange="-0.176 0.176" ctrllimited="true"/>
    <default class="leg">
      <geom type="capsule" size="0.002" rgba="0.2 0.7 0.3 1"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.004" rgba="0.2 0.5 0.2 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 1" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="5 5 0.1" rgba="0.8 0.8 0.75 1"/>
    <body name="torso" pos="0 0 0.034">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="0.036" diaginertia="1.2e-5 3.2e-5 4.0e-5"/>
      <geom name="torso" type="box" size="0.045 0.02 0.0125"/>
      <geom name="servo_left" type="box" size="0.006 0.0115 0.011" pos="0.035 0.012 0.002" rgba="0.2 0.3 0.9 1"/>
      <geom name="servo_right" type="box" size="0.006 0.0115 0.011" pos="0.035 -0.012 0.002" rgba="0.2 0.3 0.9 1"/>
      <site name="imu" pos="0 0 0"/>

      <body name="left_front" pos="0.035 0.022 0">
        <joint name="left_front" axis="0 0 1" range="-1.0472 1.0472"/>
        <inertial pos="0 0.02 -0.012" mass="0.002" diaginertia="3e-7 1e-7 3e-7"/>
        <geom class="leg" fromto="0 0 0 0 0.032 0"/>
        <geom class="leg" fromto="0 0.032 0 0 0.032 -0.03"/>
        <geom name="foot_lf" class="foot" pos="0 0.032 -0.03"/>
      </body>
      <body name="left_back" pos="-0.035 0.022 0">
        <joint name="left_back" axis="0 0 1" range="-1.0472 1.0472"/>
        <inertial pos="0 0.02 -0.012" mass="0.002" diaginertia="3e-7 1e-7 3e-7"/>
        <geom class="leg" fromto="0 0 0 0 0.032 0"/>
        <geom class="leg" fromto="0 0.032 0 0 0.032 -0.03"/>
        <geom name="foot_lb" class="foot" pos="0 0.032 -0.03"/>
      </body>
      <body name="right_front" pos="0.035 -0.022 0">
        <joint name="right_front" axis="0 0 1" range="-1.0472 1.0472"/>
        <inertial pos="0 -0.02 -0.012" mass="0.002" diaginertia="3e-7 1e-7 3e-7"/>
        <geom class="leg" fromto="0 0 0 0 -0.032 0"/>
        <geom class="leg" fromto="0 -0.032 0 0 -0.032 -0.03"/>
        <geom name="foot_rf" class="foot" pos="0 -0.032 -0.03"/>
      </body>
      <body name="right_back" pos="-0.035 -0.022 0">
        <joint name="right_back" axis="0 0 1" range="-1.0472 1.0472"/>
        <inertial pos="0 -0.02 -0.012" mass="0.002" diaginertia="3e-7 1e-7 3e-7"/>
        <geom class="leg" fromto="0 0 0 0 -0.032 0"/>
        <geom class="leg" fromto="0 -0.032 0 0 -0.032 -0.03"/>
        <geom name="foot_rb" class="foot" pos="0 -0.032 -0.03"/>
      </body>
      <body name="middle" pos="0 0 0">
        <joint name="middle" axis="1 0 0" range="-0.5236 0.5236"/>
        <inertial pos="0 0 -0.01" mass="0.003" diaginertia="3e-6 2e-7 3e-6"/>
        <geom class="leg" fromto="0 -0.055 0 0 0.055 0"/>
        <geom class="leg" fromto="0 0.055 0 0 0.055 -0.03"/>
        <geom class="leg" fromto="0 -0.055 0 0 -0.055 -0.03"/>
        <geom name="foot_ml" class="foot" pos="0 0.055 -0.03"/>
        <geom name="foot_mr" class="foot" pos="0 -0.055 -0.03"/>
      </body>
    </body>
  </worldbody>

  <contact>
    <pair geom1="floor" geom2="foot_lf" condim="3" friction="0.6 0.6" solref="0.02 1" solimp="0.01 0.95 0.005"/>
    <pair geom1="floor" geom2="foot_lb" condim="3" friction="0.6 0.6" solref="0.02 1" solimp="0.01 0.95 0.005"/>
    <pair geom1="floor" geom2="foot_rf" condim="3" friction="0.6 0.6" solref="0.02 1" solimp="0.01 0.95 0.005"/>
    <pair geom1="floor" geom2="foot_rb" condim="3" friction="0.6 0.6" solref="0.02 1" solimp="0.01 0.95 0.005"/>
    <pair geom1="floor" geom2="foot_ml" condim="3" friction="0.6 0.6" solref="0.02 1" solimp="0.01 0.95 0.005"/>
    <pair geom1="floor" geom2="foot_mr" condim="3" friction="0.6 0.6" solref="0.02 1" solimp="0.01 0.95 0.005"/>
  </contact>

  <equality>
    <!-- the parallel link that makes one servo swing both legs of a side -->
    <joint name="left_link" joint1="left_back" joint2="left_front" polycoef="0 1 0 0 0"/>
    <joint name="right_link" joint1="right_back" joint2="right_front" polycoef="0 1 0 0 0"/>
  </equality>

  <actuator>
    <position name="middle" joint="middle" ctrlrange="-0.5236 0.5236"/>
    <position name="left" joint="left_front" ctrlrange="-1.0472 1.0472"/>
    <position name="right" joint="right_front" ctrlrange="-1.0472 1.0472"/>
  </actuator>

  <sensor>
    <framepos name="torso_pos" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
