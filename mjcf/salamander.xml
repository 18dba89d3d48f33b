<!--
  salamander: Salamandra robotica (Ijspeert, Crespi, Ryczko and Cabelguen 2007,
  Science 315:1416), the amphibious robot the seed's CPG section describes.

  Layout (the paper: a head, a chain of body elements with six actuated yaw joints in
  the horizontal plane, four limbs that rotate about a lateral axis; total length about
  0.85 m):
    head - body_1 - ... - body_6 - tail, joints joint_1 .. joint_6 between them (yaw,
    axis z, actuated) and tail_joint (yaw, PASSIVE: a spring, ASSUMPTION: the paper's
    robot drives six body joints; whether its last element is a passive tail is not
    stated in what we could check).
    Limbs: front pair on body_1 (behind the head), hind pair on body_4 (ASSUMPTION:
    the girdle positions are read off the paper's photograph, not published numbers).
    Each limb is one hinge about the body's lateral axis (y); zero = leg pointing
    straight down; unlimited, so a controller may rotate it continuously (as the
    paper's limbs do) or swing it. The sign that turns a set-point into a joint angle
    lives in cpgjax/robots.py only.

  Frame: x forward, y left, z up; the head (the free body, the "torso" objectives
  measure) at the front. Each element's frame sits at its front joint; its geometry
  extends backwards along -x.

  Dimensions and masses: ASSUMPTIONS except the total length:
    * total length 0.85 m (published): head 0.10 m + six elements of 0.09 m + tail
      0.21 m;
    * cross-section: capsules of radius 30 mm (a 6 cm diameter shell; the real robot's
      modules are about that size in the photograph), the tail 15 mm with a vertical fin
      (a thin box, 60 mm high) that only the water sees;
    * masses: head 0.20 kg, each element 0.18 kg (motor, gearbox, battery share,
      shell), tail 0.16 kg, each limb 0.03 kg: 1.56 kg. Each element displaces about
      0.20 kg of water (density about 910 kg/m^3; head 890, tail 870, limbs 1360), so
      the robot floats level, as the real one swims at the surface;
    * limbs: hip on the element's side (30 mm off the midline), leg 60 mm long
      (capsule radius 8 mm), foot sphere radius 12 mm 20 mm further out;
    * belly: the body capsules touch the floor too (contype/conaffinity, not pairs, so
      that the simulator's foot list is the four feet), friction 0.3 (plastic shell on
      a floor); feet friction 0.8 (rubber), ASSUMPTIONS.

  Servos (ASSUMPTIONS, DC motors with gearboxes and a position loop, as the paper's
  modules; no published torque): modelled like hexapod3.xml's:
    * body joints: stall torque 2.0 N m, no-load speed 6 rad/s: position kp 11.4 N m/rad
      (saturates about 10 deg off target), forcerange +-2.0 N m, joint damping
      0.33 N m s/rad (= stall torque / no-load speed: the back-EMF speed limit),
      armature 0.01 kg m^2 (a rotor of about 1e-6 kg m^2 through a 1:100 gearbox),
      range +-60 deg;
    * limbs: stall 1.0 N m, no-load 8 rad/s: kp 5.7, forcerange +-1.0 N m, damping
      0.125, armature 0.002; no range (continuous rotation);
    * tail: passive, stiffness 0.5 N m/rad, damping 0.02 N m s/rad, range +-60 deg.
    With explicit Euler at 5 ms, damping x timestep / armature stays below 0.35, the
    stability margin these values were chosen for.

  MJX settings as hexapod3.xml: Euler, timestep 5 ms (2 steps per 10 ms CPG step),
  iterations="1" (gradients), ls_iterations 4, eulerdamp off; the feet touch the floor
  through explicit pairs with the soft-onset contact of hexapod3 (solimp 0.01 0.95
  0.005). No fluid options: water is cpgjax's own force model (cpgjax/media.py,
  docs/water.md), applied through xfrc_applied.
-->
<mujoco model="salamander">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="1" ls_iterations="4" integrator="Euler">
    <flag eulerdamp="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" density="0" rgba="0.95 0.6 0.1 1"/>
    <default class="body">
      <joint type="hinge" axis="0 0 1" range="-1.0472 1.0472" armature="0.01" damping="0.33"/>
      <!-- belly contact with the floor: contype 2 meets the floor's conaffinity 2;
           elements never meet each other (conaffinity 0) -->
      <geom type="capsule" size="0.03" contype="2" conaffinity="0" condim="3" friction="0.3"
            solref="0.02 1" solimp="0.01 0.95 0.005"/>
      <position kp="11.4" forcerange="-2.0 2.0" ctrllimited="true" ctrlrange="-1.0472 1.0472"/>
    </default>
    <default class="limb">
      <joint type="hinge" axis="0 1 0" limited="false" armature="0.002" damping="0.125"/>
      <geom type="capsule" size="0.008" rgba="0.2 0.2 0.2 1"/>
      <position kp="5.7" forcerange="-1.0 1.0" ctrllimited="false"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.012" rgba="0.1 0.1 0.1 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="10 10 0.1" rgba="0.8 0.8 0.75 1" contype="0" conaffinity="2"
          friction="0.3"/>
    <body name="head" pos="0.5 0 0.072">
      <freejoint name="root"/>
      <site name="imu" pos="-0.05 0 0"/>
      <inertial pos="-0.05 0 0" mass="0.20" diaginertia="1.0e-4 2.5e-4 2.5e-4"/>
      <geom name="head" class="body" fromto="-0.03 0 0 -0.07 0 0"/>

      <body name="body_1" pos="-0.10 0 0">
        <joint name="joint_1" class="body"/>
        <inertial pos="-0.045 0 0" mass="0.18" diaginertia="8e-5 1.6e-4 1.6e-4"/>
        <geom name="body_1" class="body" fromto="-0.03 0 0 -0.06 0 0"/>
        <body name="limb_lf" pos="-0.045 0.03 0">
          <joint name="limb_lf" class="limb"/>
          <inertial pos="0 0.01 -0.03" mass="0.03" diaginertia="1e-5 1e-5 2e-6"/>
          <geom class="limb" fromto="0 0 0 0 0.02 -0.06"/>
          <geom name="foot_lf" class="foot" pos="0 0.02 -0.06"/>
        </body>
        <body name="limb_rf" pos="-0.045 -0.03 0">
          <joint name="limb_rf" class="limb"/>
          <inertial pos="0 -0.01 -0.03" mass="0.03" diaginertia="1e-5 1e-5 2e-6"/>
          <geom class="limb" fromto="0 0 0 0 -0.02 -0.06"/>
          <geom name="foot_rf" class="foot" pos="0 -0.02 -0.06"/>
        </body>

        <body name="body_2" pos="-0.09 0 0">
          <joint name="joint_2" class="body"/>
          <inertial pos="-0.045 0 0" mass="0.18" diaginertia="8e-5 1.6e-4 1.6e-4"/>
          <geom name="body_2" class="body" fromto="-0.03 0 0 -0.06 0 0"/>

          <body name="body_3" pos="-0.09 0 0">
            <joint name="joint_3" class="body"/>
            <inertial pos="-0.045 0 0" mass="0.18" diaginertia="8e-5 1.6e-4 1.6e-4"/>
            <geom name="body_3" class="body" fromto="-0.03 0 0 -0.06 0 0"/>

            <body name="body_4" pos="-0.09 0 0">
              <joint name="joint_4" class="body"/>
              <inertial pos="-0.045 0 0" mass="0.18" diaginertia="8e-5 1.6e-4 1.6e-4"/>
              <geom name="body_4" class="body" fromto="-0.03 0 0 -0.06 0 0"/>
              <body name="limb_lh" pos="-0.045 0.03 0">
                <joint name="limb_lh" class="limb"/>
                <inertial pos="0 0.01 -0.03" mass="0.03" diaginertia="1e-5 1e-5 2e-6"/>
                <geom class="limb" fromto="0 0 0 0 0.02 -0.06"/>
                <geom name="foot_lh" class="foot" pos="0 0.02 -0.06"/>
              </body>
              <body name="limb_rh" pos="-0.045 -0.03 0">
                <joint name="limb_rh" class="limb"/>
                <inertial pos="0 -0.01 -0.03" mass="0.03" diaginertia="1e-5 1e-5 2e-6"/>
                <geom class="limb" fromto="0 0 0 0 -0.02 -0.06"/>
                <geom name="foot_rh" class="foot" pos="0 -0.02 -0.06"/>
              </body>

              <body name="body_5" pos="-0.09 0 0">
                <joint name="joint_5" class="body"/>
                <inertial pos="-0.045 0 0" mass="0.18" diaginertia="8e-5 1.6e-4 1.6e-4"/>
                <geom name="body_5" class="body" fromto="-0.03 0 0 -0.06 0 0"/>

                <body name="body_6" pos="-0.09 0 0">
                  <joint name="joint_6" class="body"/>
                  <inertial pos="-0.045 0 0" mass="0.18" diaginertia="8e-5 1.6e-4 1.6e-4"/>
                  <geom name="body_6" class="body" fromto="-0.03 0 0 -0.06 0 0"/>

                  <body name="tail" pos="-0.09 0 0">
                    <joint name="tail_joint" class="body" stiffness="0.5" damping="0.02" armature="0.001"/>
                    <inertial pos="-0.09 0 0" mass="0.16" diaginertia="3e-5 6e-4 6e-4"/>
                    <geom name="tail" class="body" size="0.015" fromto="-0.015 0 0 -0.195 0 0"/>
                    <geom name="tail_fin" type="box" pos="-0.14 0 0" size="0.07 0.003 0.03" rgba="0.95 0.6 0.1 0.6"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <pair geom1="floor" geom2="foot_lf" condim="3" friction="0.8 0.8" solref="0.02 1" solimp="0.01 0.95 0.005"/>
    <pair geom1="floor" geom2="foot_rf" condim="3" friction="0.8 0.8" solref="0.02 1" solimp="0.01 0.95 0.005"/>
    <pair geom1="floor" geom2="foot_lh" condim="3" friction="0.8 0.8" solref="0.02 1" solimp="0.01 0.95 0.005"/>
    <pair geom1="floor" geom2="foot_rh" condim="3" friction="0.8 0.8" solref="0.02 1" solimp="0.01 0.95 0.005"/>
  </contact>

  <actuator>
    <position name="joint_1" class="body" joint="joint_1"/>
    <position name="joint_2" class="body" joint="joint_2"/>
    <position name="joint_3" class="body" joint="joint_3"/>
    <position name="joint_4" class="body" joint="joint_4"/>
    <position name="joint_5" class="body" joint="joint_5"/>
    <position name="joint_6" class="body" joint="joint_6"/>
    <position name="limb_lf" class="limb" joint="limb_lf"/>
    <position name="limb_rf" class="limb" joint="limb_rf"/>
    <position name="limb_lh" class="limb" joint="limb_lh"/>
    <position name="limb_rh" class="limb" joint="limb_rh"/>
  </actuator>

  <sensor>
    <framepos name="head_pos" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
