<!--
  TactoFind scene: the D'Claw on its mount over a table with an open bin.

  Bin: inner size 0.50 x 0.50 m centred at the world origin, walls 0.05 m high and 0.01 m thick,
  its floor is the table top (z = 0). Objects are attached by tactofind_envs.scene with MjSpec.
  Physics: dt 2.5 ms, implicitfast, Newton, elliptic cones, impratio 10 (measured: slip
  during a lift drops from ~12 mm at impratio 1 to ~2 mm).
-->
<mujoco model="tactofind_scene">
  <include file="dclaw.xml"/>

  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0025" integrator="implicitfast" solver="Newton" cone="elliptic"
          impratio="10" tolerance="1e-8"/>
  <size memory="8M"/>

  <statistic center="0 0 0.15" extent="0.6"/>
  <visual>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-35" offwidth="1280" offheight="960"/>
    <quality shadowsize="2048"/>
  </visual>

  <default>
    <default class="scene_static">
      <geom group="3" contype="1" conaffinity="3" condim="3" friction="0.5 0.005 0.0001"/>
      <default class="bin_wall">
        <geom type="box" rgba="0.45 0.36 0.28 1" group="2"/>
      </default>
    </default>
  </default>

  <asset>
    <texture name="table_grid" type="2d" builtin="checker" rgb1="0.78 0.76 0.72"
             rgb2="0.72 0.70 0.66" width="256" height="256"/>
    <material name="table" texture="table_grid" texrepeat="8 8" reflectance="0.05"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.4 0.5 0.6" rgb2="0.1 0.1 0.15"
             width="256" height="256"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.4 -0.6 1.4" dir="-0.3 0.5 -1" diffuse="0.7 0.7 0.7" castshadow="true"/>
    <light name="fill" pos="-0.6 0.4 1.2" dir="0.4 -0.3 -1" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="table" class="scene_static" type="plane" size="0.8 0.8 0.02" material="table"
          group="2"/>
    <geom name="bin_wall_px" class="bin_wall" pos="0.255 0 0.025" size="0.005 0.26 0.025"/>
    <geom name="bin_wall_nx" class="bin_wall" pos="-0.255 0 0.025" size="0.005 0.26 0.025"/>
    <geom name="bin_wall_py" class="bin_wall" pos="0 0.255 0.025" size="0.25 0.005 0.025"/>
    <geom name="bin_wall_ny" class="bin_wall" pos="0 -0.255 0.025" size="0.25 0.005 0.025"/>
    <camera name="bin_view" pos="0.55 -0.55 0.65" xyaxes="0.707 0.707 0 -0.42 0.42 0.80"/>
    <camera name="top_down" pos="0 0 1.2" xyaxes="1 0 0 0 1 0"/>
  </worldbody>

  <!-- Pairs that provably cannot touch, left out of collision detection: the palm's lowest
       point is the mount's lowest height (0.08 m, dclaw_mount_z's range), above the bin's
       walls (0.05 m) and the table, whatever the fingers do (tests/test_model.py). -->
  <contact>
    <exclude body1="world" body2="dclaw_palm"/>
  </contact>

  <keyframe>
    <!-- Hand parked high above the bin centre with fingers in the probing pose. -->
    <key name="home" qpos="0 0 0.45 0  0 0.18 0.34  0 0.18 0.34  0 0.18 0.34"
         ctrl="0 0 0.45 0  0 0.18 0.34  0 0.18 0.34  0 0.18 0.34"/>
  </keyframe>
</mujoco>
