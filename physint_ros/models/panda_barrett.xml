<!--
  physint emulator robot: a 7-DOF arm with the public Franka Emika Panda kinematic parameters
  and joint limits, a wrist force/torque sensor and a Barrett-like three-finger hand.

  ONE file for both engines, so they cannot disagree:
    * MuJoCo loads it for physics (physint_ros/sim/scene.py adds the tactile pads, the floor,
      the pedestal and the objects with mujoco.MjSpec);
    * pinocchio loads it with pin.buildModelFromMJCF for kinematics
      (physint_ros/core/kinematics.py).
  Therefore: primitive geoms only (pinocchio rejects builtin meshes), explicit <inertial> on
  every body, no tactile sensors here (MuJoCo's tactile sensor needs a builtin plate mesh).

  Kinematics (Franka Emika, modified DH, "Robot and interface specifications"):
    joint  a(m)     d(m)   alpha
      1    0        0.333   0
      2    0        0       -pi/2
      3    0        0.316   pi/2
      4    0.0825   0       pi/2
      5   -0.0825   0.384  -pi/2
      6    0        0       pi/2
      7    0.088    0       pi/2
    flange (link8): d = 0.107 along joint 7's axis.
  Limits: position (rad) as in the joint ranges below; velocity 2.175 rad/s (joints 1-4),
  2.61 rad/s (joints 5-7); torque 87 N m (1-4), 12 N m (5-7).
  Masses after Gaz et al. (2019, "Dynamic identification of the Franka Emika Panda robot"),
  inertias diagonalised and rounded; geometry: capsules along the kinematic chain.

  Hand (config/hands/barrett.yaml, docs/conventions.md), in the flange frame `ee`:
    body `palm` starts at the F/T sensor (ee z = +0.03, axes parallel to ee); the force and
    torque sensors on site `ft_sensor` measure the wrench between the flange and the palm (everything
    beyond the sensor: palm + fingers, 1.2 kg, centre of mass at ft_sensor z = 0.085).
    Palm box 0.09 x 0.09 x 0.08 centred at ee z = 0.07 (surface at ee z = 0.11).
    Finger bases at ee (0.025, 0.025, 0.11) f1, (0.025, -0.025, 0.11) f2, (-0.030, 0, 0.11) f3.
    Each finger frame has X toward the palm axis (the closing direction), Z along the palm
    normal; proximal and distal hinges about +Y close the finger (positive = closing).
    f1_spread rotates f1 by +s and f2_spread rotates f2 by -s about the palm normal (both are
    driven by one `spread` command); f3 has no spread joint.
    Proximal 0.070 m, distal 0.056 m, width 0.022 m. Site `<finger>_pad` is the tactile pad
    frame: centre of the inner face of the distal link, Z out of the pad, X toward the tip.

  Proximal joints extend outward to -0.6 rad (range and ctrlrange [-0.6, 2.44]; the real
  Barrett's fingers cannot, but its spread and wider palm give it a 10+ cm aperture): with
  the range starting at 0 the straight fingers' pads stand 35 mm apart (f1/f2 inner faces
  at ee x = +0.015, f3 at -0.020), so neither the 5 cm small_box nor the 8 cm deep large_box
  fits between them. At -0.6 rad with straight distals the inner faces clear x = +-0.064 at
  the depth of a box top 7.5 cm below the palm, the smallest extension found that lets the
  liftables' lift postures (config/hands/barrett.yaml: lift_precision, lift_power) open
  over the boxes and close flat onto their faces (lockstep lift_small / lift_large).
  Actuation: every arm joint has a position servo (kp) and a velocity servo (kv) so that
  tau = kp (q_des - q) + kv (dq_des - dq), clamped to the Panda torque limits; gravity is
  compensated (gravcomp) as an industrial controller does. Fingers have position servos.
  Contact groups: robot geoms contype 2 / conaffinity 1 (no self-collision), the scene uses
  contype 1 / conaffinity 3.
-->
<mujoco model="panda_barrett">
  <compiler angle="radian" autolimits="true"/>
  <!-- Elliptic friction cones, impratio 2 (MuJoCo's documented remedy against slip).
       MuJoCo's friction is a soft constraint: its regularisation lets a contact well inside
       its cone creep at a speed proportional to the tangential load. impratio scales only
       the frictional dimensions' impedance (the normal one, hence the pad penetration and
       its calibration geometry.pad.stiffness_kpa_per_mm, is unchanged). Both are global
       options: MuJoCo has no per-geom or per-pair cone type or impratio.
       Measured in lockstep (lift_large: 0.6 kg box, 9 / 9 / 18 N on the pads, 13-20 % of
       the cone; slip of the box in the hand over lift + 2 s hold, allowed 5 mm; pick_place:
       peak F/T change during the transport, cap 15 N):
         pyramidal, impratio 1 (MuJoCo default): lift_large 44 mm, falls; pick_place 2.6 N
         elliptic, impratio 1:   lift_large 3.0 mm;  pick_place passes
         elliptic, impratio 2:   lift_large 1.5 mm;  pick_place 4.5 N   <- chosen
         elliptic, impratio 3:   lift_large 1.0 mm;  pick_place 8.4 N
         elliptic, impratio 5:   lift_large 0.64 mm; pick_place 11.4 N
         elliptic, impratio 10:  lift_large 0.35 mm; pick_place fails (20.9 N)
       The pick_place cost: the closing fingertips drag the standing block down onto the
       table and a stiffer friction stores that as tangential stress that is released when
       the block leaves the table (f3 tip 9 N tangential at impratio 10). impratio 2 leaves
       both margins at about 30 % of their limits. -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="2"/>

  <default>
    <default class="robot">
      <!-- robot contacts win over the scene's (priority): a compliant skin, about
           100 kN/m per contact, so a 15 N push moves the hand well under 5 mm while force
           loops at the control rate stay stable; the fingertips are softer still -->
      <geom contype="2" conaffinity="1" condim="4" friction="1.0 0.02 0.001" priority="1"
            solref="0.05 1" solimp="0.9 0.95 0.002" rgba="0.92 0.92 0.95 1"/>
      <site group="4" size="0.005" rgba="1 0 0 0.5"/>
      <default class="arm">
        <joint damping="1.0" armature="0.1" actuatorfrcrange="-87 87"/>
        <geom type="capsule"/>
        <default class="arm_wrist">
          <joint damping="0.5" armature="0.03" actuatorfrcrange="-12 12"/>
        </default>
      </default>
      <default class="finger">
        <joint damping="0.05" armature="0.002" solreflimit="0.004 1"/>
        <geom rgba="0.25 0.25 0.28 1"/>
        <!-- fingertip: a soft pad; priority makes its contact parameters win -->
        <default class="fingertip">
          <geom priority="1" solref="0.02 1" solimp="0.9 0.95 0.002" friction="1.2 0.02 0.001"/>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="robot">
      <inertial pos="-0.041 0 0.05" mass="0.63" diaginertia="0.0032 0.0049 0.0046"/>
      <geom class="arm" fromto="0 0 0.02 0 0 0.14" size="0.075"/>
      <body name="link1" pos="0 0 0.333" gravcomp="1">
        <inertial pos="0.0039 0.0021 -0.0476" mass="4.97" diaginertia="0.0703 0.0706 0.0091"/>
        <joint name="panda_joint1" class="arm" axis="0 0 1" range="-2.8973 2.8973"/>
        <geom class="arm" fromto="0 0 -0.19 0 0 -0.06" size="0.06"/>
        <body name="link2" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
          <inertial pos="-0.0031 -0.0287 0.0035" mass="0.65" diaginertia="0.0080 0.0281 0.0260"/>
          <joint name="panda_joint2" class="arm" axis="0 0 1" range="-1.7628 1.7628"/>
          <geom class="arm" fromto="0 0 -0.06 0 0 0.06" size="0.06"/>
          <geom class="arm" fromto="0 0 0 0 -0.17 0" size="0.06"/>
          <body name="link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
            <inertial pos="0.0275 0.0393 -0.0665" mass="3.23" diaginertia="0.0372 0.0362 0.0108"/>
            <joint name="panda_joint3" class="arm" axis="0 0 1" range="-2.8973 2.8973"/>
            <geom class="arm" fromto="0 0 -0.14 0 0 0" size="0.055"/>
            <geom class="arm" fromto="0 0 0 0.0825 0 0" size="0.055"/>
            <body name="link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
              <inertial pos="-0.0532 0.1044 0.0275" mass="3.59" diaginertia="0.0259 0.0196 0.0283"/>
              <joint name="panda_joint4" class="arm" axis="0 0 1" range="-3.0718 -0.0698"/>
              <geom class="arm" fromto="0 0 -0.055 0 0 0.055" size="0.055"/>
              <geom class="arm" fromto="0 0 0 -0.0825 0.12 0" size="0.05"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0"
                    gravcomp="1">
                <inertial pos="-0.0120 0.0411 -0.0384" mass="1.23" diaginertia="0.0355 0.0295 0.0086"/>
                <joint name="panda_joint5" class="arm_wrist" axis="0 0 1" range="-2.8973 2.8973"/>
                <geom class="arm" fromto="0 0 -0.26 0 0 -0.04" size="0.045"/>
                <body name="link6" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                  <inertial pos="0.0601 -0.0141 -0.0105" mass="1.67" diaginertia="0.0020 0.0044 0.0054"/>
                  <joint name="panda_joint6" class="arm_wrist" axis="0 0 1" range="-0.0175 3.7525"/>
                  <geom class="arm" fromto="0 0 -0.05 0 0 0.05" size="0.045"/>
                  <geom class="arm" fromto="0 0 0 0.088 0 0" size="0.045"/>
                  <body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0"
                        gravcomp="1">
                    <inertial pos="0.0105 -0.0043 0.0616" mass="0.74" diaginertia="0.0125 0.0100 0.0048"/>
                    <joint name="panda_joint7" class="arm_wrist" axis="0 0 1" range="-2.8973 2.8973"/>
                    <geom class="arm" fromto="0 0 -0.04 0 0 0.095" size="0.04"/>
                    <!-- flange (Panda link8): frame `ee`. (Sites sit in the joint's body or in
                         a direct child of it: pinocchio 4.1.0 misplaces a site in a body
                         nested two fixed levels deep.) -->
                    <site name="ee" pos="0 0 0.107"/>
                    <geom type="cylinder" size="0.04 0.015" pos="0 0 0.122" rgba="0.3 0.3 0.3 1"/>
                    <!-- everything beyond the F/T sensor (ee z = +0.03) -->
                    <body name="palm" pos="0 0 0.137" gravcomp="1">
                      <inertial pos="-0.00791 0 0.0361" mass="0.599"
                                diaginertia="0.00076 0.00076 0.00085"/>
                      <site name="ft_sensor"/>
                      <geom name="palm" type="box" size="0.045 0.045 0.04" pos="0 0 0.04"
                            rgba="0.35 0.35 0.4 1"/>
                      <!-- finger 1: base (0.025, 0.025), X toward the palm axis -->
                      <body name="f1_knuckle" pos="0.025 0.025 0.08" quat="0 0 0 1"
                            gravcomp="1">
                        <inertial pos="0 0 0" mass="0.02" diaginertia="1.5e-6 1.5e-6 1.5e-6"/>
                        <joint name="f1_spread" class="finger" axis="0 0 1" range="0 3.1416"/>
                        <body name="f1_prox_link" gravcomp="1">
                          <inertial pos="0 0 0.035" mass="0.12"
                                    diaginertia="5.4e-5 5.3e-5 8.8e-6"/>
                          <joint name="f1_prox" class="finger" axis="0 1 0" range="-0.6 2.44"/>
                          <geom name="f1_prox_link" class="finger" type="box"
                                size="0.01 0.011 0.035" pos="0 0 0.035"/>
                          <body name="f1_dist_link" pos="0 0 0.07" gravcomp="1">
                            <inertial pos="0 0 0.028" mass="0.067"
                                      diaginertia="2.0e-5 2.0e-5 5.0e-6"/>
                            <joint name="f1_dist" class="finger" axis="0 1 0" range="0 1.6"/>
                            <geom name="f1_dist_link" class="fingertip" type="box"
                                  size="0.01 0.011 0.028" pos="0 0 0.028"/>
                            <site name="f1_pad" pos="0.01 0 0.028"
                                  quat="0 0.70710678 0 0.70710678"/>
                          </body>
                        </body>
                      </body>
                      <!-- finger 2: base (0.025, -0.025), spread mirrored -->
                      <body name="f2_knuckle" pos="0.025 -0.025 0.08" quat="0 0 0 1"
                            gravcomp="1">
                        <inertial pos="0 0 0" mass="0.02" diaginertia="1.5e-6 1.5e-6 1.5e-6"/>
                        <joint name="f2_spread" class="finger" axis="0 0 -1" range="0 3.1416"/>
                        <body name="f2_prox_link" gravcomp="1">
                          <inertial pos="0 0 0.035" mass="0.12"
                                    diaginertia="5.4e-5 5.3e-5 8.8e-6"/>
                          <joint name="f2_prox" class="finger" axis="0 1 0" range="-0.6 2.44"/>
                          <geom name="f2_prox_link" class="finger" type="box"
                                size="0.01 0.011 0.035" pos="0 0 0.035"/>
                          <body name="f2_dist_link" pos="0 0 0.07" gravcomp="1">
                            <inertial pos="0 0 0.028" mass="0.067"
                                      diaginertia="2.0e-5 2.0e-5 5.0e-6"/>
                            <joint name="f2_dist" class="finger" axis="0 1 0" range="0 1.6"/>
                            <geom name="f2_dist_link" class="fingertip" type="box"
                                  size="0.01 0.011 0.028" pos="0 0 0.028"/>
                            <site name="f2_pad" pos="0.01 0 0.028"
                                  quat="0 0.70710678 0 0.70710678"/>
                          </body>
                        </body>
                      </body>
                      <!-- finger 3: base (-0.030, 0), fixed opposite f1/f2, X = +x of ee -->
                      <body name="f3_prox_link" pos="-0.03 0 0.08" gravcomp="1">
                        <inertial pos="0 0 0.035" mass="0.12"
                                  diaginertia="5.4e-5 5.3e-5 8.8e-6"/>
                        <joint name="f3_prox" class="finger" axis="0 1 0" range="-0.6 2.44"/>
                        <geom name="f3_prox_link" class="finger" type="box"
                              size="0.01 0.011 0.035" pos="0 0 0.035"/>
                        <body name="f3_dist_link" pos="0 0 0.07" gravcomp="1">
                          <inertial pos="0 0 0.028" mass="0.067"
                                    diaginertia="2.0e-5 2.0e-5 5.0e-6"/>
                          <joint name="f3_dist" class="finger" axis="0 1 0" range="0 1.6"/>
                          <geom name="f3_dist_link" class="fingertip" type="box"
                                size="0.01 0.011 0.028" pos="0 0 0.028"/>
                          <site name="f3_pad" pos="0.01 0 0.028" quat="0 0.70710678 0 0.70710678"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- arm: position servo + velocity servo per joint (tau = kp e + kv de) -->
    <position name="panda_joint1_pos" joint="panda_joint1" kp="20000" ctrlrange="-2.8973 2.8973"/>
    <position name="panda_joint2_pos" joint="panda_joint2" kp="20000" ctrlrange="-1.7628 1.7628"/>
    <position name="panda_joint3_pos" joint="panda_joint3" kp="20000" ctrlrange="-2.8973 2.8973"/>
    <position name="panda_joint4_pos" joint="panda_joint4" kp="20000" ctrlrange="-3.0718 -0.0698"/>
    <position name="panda_joint5_pos" joint="panda_joint5" kp="4000" ctrlrange="-2.8973 2.8973"/>
    <position name="panda_joint6_pos" joint="panda_joint6" kp="4000" ctrlrange="-0.0175 3.7525"/>
    <position name="panda_joint7_pos" joint="panda_joint7" kp="4000" ctrlrange="-2.8973 2.8973"/>
    <velocity name="panda_joint1_vel" joint="panda_joint1" kv="250" ctrlrange="-2.175 2.175"/>
    <velocity name="panda_joint2_vel" joint="panda_joint2" kv="300" ctrlrange="-2.175 2.175"/>
    <velocity name="panda_joint3_vel" joint="panda_joint3" kv="250" ctrlrange="-2.175 2.175"/>
    <velocity name="panda_joint4_vel" joint="panda_joint4" kv="250" ctrlrange="-2.175 2.175"/>
    <velocity name="panda_joint5_vel" joint="panda_joint5" kv="40" ctrlrange="-2.61 2.61"/>
    <velocity name="panda_joint6_vel" joint="panda_joint6" kv="40" ctrlrange="-2.61 2.61"/>
    <velocity name="panda_joint7_vel" joint="panda_joint7" kv="25" ctrlrange="-2.61 2.61"/>
    <!-- hand: position servos; f1_spread and f2_spread both follow the `spread` command -->
    <position name="f1_spread" joint="f1_spread" kp="20" kv="0.3" ctrlrange="0 3.1416"
              forcerange="-2 2"/>
    <position name="f2_spread" joint="f2_spread" kp="20" kv="0.3" ctrlrange="0 3.1416"
              forcerange="-2 2"/>
    <position name="f1_prox" joint="f1_prox" kp="200" kv="1.5" ctrlrange="-0.6 2.44" forcerange="-2 2"/>
    <position name="f1_dist" joint="f1_dist" kp="100" kv="0.9" ctrlrange="0 1.6"
              forcerange="-1 1"/>
    <position name="f2_prox" joint="f2_prox" kp="200" kv="1.5" ctrlrange="-0.6 2.44" forcerange="-2 2"/>
    <position name="f2_dist" joint="f2_dist" kp="100" kv="0.9" ctrlrange="0 1.6"
              forcerange="-1 1"/>
    <position name="f3_prox" joint="f3_prox" kp="200" kv="1.5" ctrlrange="-0.6 2.44" forcerange="-2 2"/>
    <position name="f3_dist" joint="f3_dist" kp="100" kv="0.9" ctrlrange="0 1.6"
              forcerange="-1 1"/>
  </actuator>

  <sensor>
    <!-- wrist F/T between link8 and palm, at site ft_sensor, in ft_sensor axes -->
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
