<!--
  D'Claw three-fingered hand (ROBEL dimensions, see dclaw_facts.md) hanging palm-down from a
  Cartesian x/y/z/yaw mount that stands in for the UR5e of the TactoFind paper.

  Conventions
  - Mount joint values are world coordinates: dclaw_mount_x/y/z give the palm plate's centre in
    metres (z = height of the plate's underside above the table), dclaw_mount_yaw its yaw in rad.
  - Finger frames: local +y points radially out of the hand, local x is tangent. J0 (abduction)
    turns about the radial axis; J1/J2 (flexion) turn about the tangent; positive flexion curls the
    fingertip inwards, towards the hand's centre line.
  - Collision bits: the hand has contype 2 / conaffinity 1, the world and objects contype 1 /
    conaffinity 3, so the hand touches objects, bin and table but never itself (fingertip-fingertip
    contacts would fool the touch sensors).
  - Every fingertip carries a capsule sensing site that wraps the whole tip (GelSight 360 stand-in).
-->
<mujoco model="dclaw">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="dclaw">
      <joint damping="0.1" armature="0.001"/>
      <position kp="5" kv="0.1"/>
      <default class="dclaw_visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="dclaw_collision">
        <!-- Sliding friction 0.01, a floor: MuJoCo gives a pair the larger friction of its two
             geoms, so an object's own friction decides every contact with the hand. -->
        <geom group="3" contype="2" conaffinity="1" condim="3" friction="0.01 0.005 0.0001"
              solref="0.005 1" solimp="0.95 0.99 0.001"/>
        <default class="dclaw_servo">
          <geom type="box" size="0.0175 0.015 0.024" mass="0.093"/>
        </default>
        <!-- GelSight tips: silicone elastomer (friction ~1). The env sets them per episode to
             tip_friction, or to the floor when tip-object pairs follow the object. -->
        <default class="dclaw_tip">
          <geom friction="1.0 0.005 0.0001"/>
        </default>
      </default>
      <default class="dclaw_abduction">
        <joint axis="0 1 0" range="-0.45 1.35"/>
        <position ctrlrange="-0.45 0.48"/>
      </default>
      <default class="dclaw_flexion">
        <joint axis="-1 0 0" range="-2 2"/>
        <position ctrlrange="-2 2"/>
      </default>
      <default class="dclaw_touch">
        <site type="capsule" size="0.012 0.0135" group="4" rgba="0.2 0.8 0.3 0.3"/>
      </default>
    </default>
    <default class="mount">
      <joint type="slide" damping="0" armature="0"/>
      <general dyntype="none" gaintype="fixed" biastype="affine" gainprm="20000"
               biasprm="0 -20000 -300" forcerange="-150 150"/>
    </default>
  </default>

  <asset>
    <material name="dclaw_metal" rgba="0.55 0.57 0.6 1"/>
    <material name="dclaw_servo" rgba="0.12 0.12 0.13 1"/>
    <material name="dclaw_tip" rgba="0.85 0.85 0.9 1"/>
    <material name="mount_rail" rgba="0.35 0.35 0.4 1"/>
  </asset>

  <worldbody>
    <body name="mount_x" childclass="mount">
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <joint name="dclaw_mount_x" axis="1 0 0" range="-0.35 0.35"/>
      <body name="mount_y">
        <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        <joint name="dclaw_mount_y" axis="0 1 0" range="-0.35 0.35"/>
        <body name="mount_z">
          <inertial pos="0 0 0" mass="0.5" diaginertia="0.005 0.005 0.005"/>
          <joint name="dclaw_mount_z" axis="0 0 1" range="0.08 0.65"/>
          <geom class="dclaw_visual" type="cylinder" size="0.02 0.05" pos="0 0 0.06"
                material="mount_rail"/>
          <body name="dclaw_palm" childclass="dclaw">
            <inertial pos="0 0 0.002" mass="0.11" diaginertia="1.6e-4 1.6e-4 3.1e-4"/>
            <joint name="dclaw_mount_yaw" type="hinge" axis="0 0 1" range="-3.1416 3.1416"
                   damping="0" armature="0.01"/>
            <geom class="dclaw_visual" type="cylinder" size="0.075 0.002" pos="0 0 0.002"
                  material="dclaw_metal"/>
            <geom class="dclaw_collision" type="cylinder" size="0.075 0.002" pos="0 0 0.002"
                  mass="0"/>
            <site name="dclaw_palm_center" pos="0 0 0" size="0.004" group="4"/>

            <!-- Finger 0 at (0.03, -0.052): radial angle -pi/3, frame yaw -5pi/6. -->
            <body name="f0_knuckle" pos="0.03 -0.05196 -0.01425" euler="0 0 -2.618">
              <joint name="f0_j0" class="dclaw_abduction"/>
              <geom class="dclaw_visual" type="box" size="0.0175 0.015 0.024" pos="0 0 -0.03"
                    material="dclaw_servo"/>
              <geom class="dclaw_servo" pos="0 0 -0.03"/>
              <body name="f0_middle" pos="0 0 -0.0675">
                <joint name="f0_j1" class="dclaw_flexion"/>
                <geom class="dclaw_visual" type="box" size="0.0175 0.015 0.024" pos="0 0 -0.034"
                      material="dclaw_servo"/>
                <geom class="dclaw_servo" pos="0 0 -0.034"/>
                <body name="f0_distal" pos="0 0 -0.068">
                  <joint name="f0_j2" class="dclaw_flexion"/>
                  <geom class="dclaw_visual" type="box" size="0.01 0.012 0.014" pos="0 0 -0.018"
                        material="dclaw_metal"/>
                  <geom class="dclaw_collision" type="box" size="0.01 0.012 0.014" pos="0 0 -0.018"
                        mass="0.02"/>
                  <geom class="dclaw_visual" type="capsule" size="0.011" fromto="0 0 -0.042 0 0 -0.065"
                        material="dclaw_tip"/>
                  <geom name="f0_tip" class="dclaw_tip" type="capsule" size="0.011"
                        fromto="0 0 -0.042 0 0 -0.065" mass="0.018"/>
                  <site name="f0_touch" class="dclaw_touch" pos="0 0 -0.0535"/>
                  <site name="f0_tip_center" pos="0 0 -0.065" size="0.003" group="4"/>
                </body>
              </body>
            </body>

            <!-- Finger 1 at (0.03, 0.052): radial angle pi/3, frame yaw -pi/6. -->
            <body name="f1_knuckle" pos="0.03 0.05196 -0.01425" euler="0 0 -0.5236">
              <joint name="f1_j0" class="dclaw_abduction"/>
              <geom class="dclaw_visual" type="box" size="0.0175 0.015 0.024" pos="0 0 -0.03"
                    material="dclaw_servo"/>
              <geom class="dclaw_servo" pos="0 0 -0.03"/>
              <body name="f1_middle" pos="0 0 -0.0675">
                <joint name="f1_j1" class="dclaw_flexion"/>
                <geom class="dclaw_visual" type="box" size="0.0175 0.015 0.024" pos="0 0 -0.034"
                      material="dclaw_servo"/>
                <geom class="dclaw_servo" pos="0 0 -0.034"/>
                <body name="f1_distal" pos="0 0 -0.068">
                  <joint name="f1_j2" class="dclaw_flexion"/>
                  <geom class="dclaw_visual" type="box" size="0.01 0.012 0.014" pos="0 0 -0.018"
                        material="dclaw_metal"/>
                  <geom class="dclaw_collision" type="box" size="0.01 0.012 0.014" pos="0 0 -0.018"
                        mass="0.02"/>
                  <geom class="dclaw_visual" type="capsule" size="0.011" fromto="0 0 -0.042 0 0 -0.065"
                        material="dclaw_tip"/>
                  <geom name="f1_tip" class="dclaw_tip" type="capsule" size="0.011"
                        fromto="0 0 -0.042 0 0 -0.065" mass="0.018"/>
                  <site name="f1_touch" class="dclaw_touch" pos="0 0 -0.0535"/>
                  <site name="f1_tip_center" pos="0 0 -0.065" size="0.003" group="4"/>
                </body>
              </body>
            </body>

            <!-- Finger 2 at (-0.06, 0): radial angle pi, frame yaw pi/2. -->
            <body name="f2_knuckle" pos="-0.06 0 -0.01425" euler="0 0 1.5708">
              <joint name="f2_j0" class="dclaw_abduction"/>
              <geom class="dclaw_visual" type="box" size="0.0175 0.015 0.024" pos="0 0 -0.03"
                    material="dclaw_servo"/>
              <geom class="dclaw_servo" pos="0 0 -0.03"/>
              <body name="f2_middle" pos="0 0 -0.0675">
                <joint name="f2_j1" class="dclaw_flexion"/>
                <geom class="dclaw_visual" type="box" size="0.0175 0.015 0.024" pos="0 0 -0.034"
                      material="dclaw_servo"/>
                <geom class="dclaw_servo" pos="0 0 -0.034"/>
                <body name="f2_distal" pos="0 0 -0.068">
                  <joint name="f2_j2" class="dclaw_flexion"/>
                  <geom class="dclaw_visual" type="box" size="0.01 0.012 0.014" pos="0 0 -0.018"
                        material="dclaw_metal"/>
                  <geom class="dclaw_collision" type="box" size="0.01 0.012 0.014" pos="0 0 -0.018"
                        mass="0.02"/>
                  <geom class="dclaw_visual" type="capsule" size="0.011" fromto="0 0 -0.042 0 0 -0.065"
                        material="dclaw_tip"/>
                  <geom name="f2_tip" class="dclaw_tip" type="capsule" size="0.011"
                        fromto="0 0 -0.042 0 0 -0.065" mass="0.018"/>
                  <site name="f2_touch" class="dclaw_touch" pos="0 0 -0.0535"/>
                  <site name="f2_tip_center" pos="0 0 -0.065" size="0.003" group="4"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="dclaw_mount_x" class="mount" joint="dclaw_mount_x" ctrlrange="-0.35 0.35"/>
    <general name="dclaw_mount_y" class="mount" joint="dclaw_mount_y" ctrlrange="-0.35 0.35"/>
    <!-- biasprm[0] (gravity feed-forward, m g of everything below the z carriage) is set from the
         compiled model by tactofind_envs.scene. -->
    <general name="dclaw_mount_z" class="mount" joint="dclaw_mount_z" ctrlrange="0.08 0.65"/>
    <position name="dclaw_mount_yaw" joint="dclaw_mount_yaw" kp="50" kv="0.8" ctrlrange="-3.1416 3.1416"
              forcerange="-5 5"/>
    <position name="f0_j0" class="dclaw_abduction" joint="f0_j0"/>
    <position name="f0_j1" class="dclaw_flexion" joint="f0_j1"/>
    <position name="f0_j2" class="dclaw_flexion" joint="f0_j2"/>
    <position name="f1_j0" class="dclaw_abduction" joint="f1_j0"/>
    <position name="f1_j1" class="dclaw_flexion" joint="f1_j1"/>
    <position name="f1_j2" class="dclaw_flexion" joint="f1_j2"/>
    <position name="f2_j0" class="dclaw_abduction" joint="f2_j0"/>
    <position name="f2_j1" class="dclaw_flexion" joint="f2_j1"/>
    <position name="f2_j2" class="dclaw_flexion" joint="f2_j2"/>
  </actuator>

  <sensor>
    <touch name="f0_touch" site="f0_touch"/>
    <touch name="f1_touch" site="f1_touch"/>
    <touch name="f2_touch" site="f2_touch"/>
    <framepos name="f0_tip_pos" objtype="site" objname="f0_tip_center"/>
    <framepos name="f1_tip_pos" objtype="site" objname="f1_tip_center"/>
    <framepos name="f2_tip_pos" objtype="site" objname="f2_tip_center"/>
  </sensor>
</mujoco>
