<!--
  Trailblaze Go1-like quadruped (robot only: no floor, light or world extras).

  Written for Trailblaze from published figures; not copied from any other model file.
  Sources of the numbers:
    * Unitree Go1 public URDF (unitree_ros / go1_description): link masses, COM offsets,
      principal inertias, hip offsets (+-0.1881 x, +-0.04675 y), hip-to-thigh lateral offset
      0.08 m, thigh and calf lengths 0.213 m, foot sphere radius 0.02 m, trunk collision box
      0.3762 x 0.0935 x 0.114 m, joint ranges and effort limits (23.7 N m hip/thigh,
      35.55 N m knee).
    * Unitree Go1 datasheet: ~12 kg total mass, standing height ~0.28 m.
    * mujoco_menagerie unitree_go1 used only as a cross-check of the values (home pose
      thigh 0.9 rad / knee -1.8 rad, armature magnitudes).
  Simplifications: products of inertia dropped (diagonal inertia in the link frame; they are
  NOT small: the thigh's |iyz| is 75 % of its izz in Menagerie's figures); the foot (0.06 kg)
  is merged into the calf body; per-side COM y offsets mirrored (the hip's the wrong way:
  outboard). The scenario field robot.model_revision: menagerie_2024 corrects these
  (sim/go1/revision.py); this file stays as it is, the legacy revision.

  Conventions (see sim/go1_constants.py, which is the reference for all names and bits):
    * root body `trunk`; its freejoint is replaced by planar joints in sim/robot.py planar mode.
    * every robot geom is in geom group 3 (LiDAR rays exclude group 3).
    * collision bits: bit 0 (1) = obstacles & walls, bit 1 (2) = floor. Robot geoms are passive
      (contype 0); non-foot geoms conaffinity 1 (obstacles only), feet conaffinity 3 (obstacles
      and floor). So robot<->robot and floor<->non-foot never collide.
  Actuators: `general` affine PD servos tau = kp (ctrl - q) - kd qdot, clamped to the torque limit;
  the controller folds feed-forward torque and velocity into ctrl (sim/locomotion.py).
-->
<mujoco model="go1">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.004" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="go1">
      <geom group="3" contype="0" conaffinity="1" condim="3" friction="0.6 0.02 0.01"
            rgba="0.35 0.35 0.4 1"/>
      <joint damping="0.1" armature="0.005" frictionloss="0.05"/>
      <site group="3" size="0.01"/>
      <general gaintype="fixed" biastype="affine" gainprm="60" biasprm="0 -60 -2"
               forcelimited="true"/>
      <default class="abduction">
        <joint axis="1 0 0" range="-0.863 0.863"/>
        <general forcerange="-23.7 23.7"/>
      </default>
      <default class="hip">
        <joint axis="0 1 0" range="-0.686 4.501"/>
        <general forcerange="-23.7 23.7"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-2.818 -0.888" armature="0.01"/>
        <general forcerange="-35.55 35.55"/>
      </default>
      <default class="hip_link">
        <geom type="cylinder" size="0.046 0.02" zaxis="0 1 0"/>
      </default>
      <default class="thigh_link">
        <geom type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065"/>
      </default>
      <default class="calf_link">
        <geom type="capsule" size="0.009" fromto="0 0 -0.02 0 0 -0.19"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.02" pos="0 0 -0.213" conaffinity="3" priority="1"
              friction="1.0 0.02 0.01" solref="0.008 1" solimp="0.95 0.99 0.001"
              rgba="0.1 0.1 0.1 1"/>
        <site type="sphere" size="0.021" pos="0 0 -0.213"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="trunk" pos="0 0 0.285" childclass="go1">
      <freejoint name="root"/>
      <inertial pos="0.011611 0.004437 0.000108" mass="5.204"
                diaginertia="0.016813 0.063010 0.071655"/>
      <geom name="trunk_box" type="box" size="0.1881 0.04675 0.057"/>
      <site name="imu" pos="0 0 0"/>
      <site name="lidar" pos="0 0 0.1"/>

      <!-- front right -->
      <body name="FR_hip" pos="0.1881 -0.04675 0">
        <inertial pos="-0.005657 -0.008752 -0.000102" mass="0.591"
                  diaginertia="0.000334 0.000619 0.000401"/>
        <joint name="FR_hip_joint" class="abduction"/>
        <geom name="FR_hip_geom" class="hip_link"/>
        <body name="FR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.003342 0.018054 -0.033451" mass="0.92"
                    diaginertia="0.004432 0.004486 0.000740"/>
          <joint name="FR_thigh_joint" class="hip"/>
          <geom name="FR_thigh_geom" class="thigh_link"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.00098 -0.1462" mass="0.1959"
                      diaginertia="0.001485 0.001497 0.000040"/>
            <joint name="FR_calf_joint" class="knee"/>
            <geom name="FR_calf_geom" class="calf_link"/>
            <geom name="FR_foot" class="foot"/>
            <site name="FR_foot" class="foot"/>
          </body>
        </body>
      </body>

      <!-- front left -->
      <body name="FL_hip" pos="0.1881 0.04675 0">
        <inertial pos="-0.005657 0.008752 -0.000102" mass="0.591"
                  diaginertia="0.000334 0.000619 0.000401"/>
        <joint name="FL_hip_joint" class="abduction"/>
        <geom name="FL_hip_geom" class="hip_link"/>
        <body name="FL_thigh" pos="0 0.08 0">
          <inertial pos="-0.003342 -0.018054 -0.033451" mass="0.92"
                    diaginertia="0.004432 0.004486 0.000740"/>
          <joint name="FL_thigh_joint" class="hip"/>
          <geom name="FL_thigh_geom" class="thigh_link"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 -0.00098 -0.1462" mass="0.1959"
                      diaginertia="0.001485 0.001497 0.000040"/>
            <joint name="FL_calf_joint" class="knee"/>
            <geom name="FL_calf_geom" class="calf_link"/>
            <geom name="FL_foot" class="foot"/>
            <site name="FL_foot" class="foot"/>
          </body>
        </body>
      </body>

      <!-- rear right -->
      <body name="RR_hip" pos="-0.1881 -0.04675 0">
        <inertial pos="0.005657 -0.008752 -0.000102" mass="0.591"
                  diaginertia="0.000334 0.000619 0.000401"/>
        <joint name="RR_hip_joint" class="abduction"/>
        <geom name="RR_hip_geom" class="hip_link"/>
        <body name="RR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.003342 0.018054 -0.033451" mass="0.92"
                    diaginertia="0.004432 0.004486 0.000740"/>
          <joint name="RR_thigh_joint" class="hip"/>
          <geom name="RR_thigh_geom" class="thigh_link"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.00098 -0.1462" mass="0.1959"
                      diaginertia="0.001485 0.001497 0.000040"/>
            <joint name="RR_calf_joint" class="knee"/>
            <geom name="RR_calf_geom" class="calf_link"/>
            <geom name="RR_foot" class="foot"/>
            <site name="RR_foot" class="foot"/>
          </body>
        </body>
      </body>

      <!-- rear left -->
      <body name="RL_hip" pos="-0.1881 0.04675 0">
        <inertial pos="0.005657 0.008752 -0.000102" mass="0.591"
                  diaginertia="0.000334 0.000619 0.000401"/>
        <joint name="RL_hip_joint" class="abduction"/>
        <geom name="RL_hip_geom" class="hip_link"/>
        <body name="RL_thigh" pos="0 0.08 0">
          <inertial pos="-0.003342 -0.018054 -0.033451" mass="0.92"
                    diaginertia="0.004432 0.004486 0.000740"/>
          <joint name="RL_thigh_joint" class="hip"/>
          <geom name="RL_thigh_geom" class="thigh_link"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 -0.00098 -0.1462" mass="0.1959"
                      diaginertia="0.001485 0.001497 0.000040"/>
            <joint name="RL_calf_joint" class="knee"/>
            <geom name="RL_calf_geom" class="calf_link"/>
            <geom name="RL_foot" class="foot"/>
            <site name="RL_foot" class="foot"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="FR_hip" joint="FR_hip_joint" class="abduction"/>
    <general name="FR_thigh" joint="FR_thigh_joint" class="hip"/>
    <general name="FR_calf" joint="FR_calf_joint" class="knee"/>
    <general name="FL_hip" joint="FL_hip_joint" class="abduction"/>
    <general name="FL_thigh" joint="FL_thigh_joint" class="hip"/>
    <general name="FL_calf" joint="FL_calf_joint" class="knee"/>
    <general name="RR_hip" joint="RR_hip_joint" class="abduction"/>
    <general name="RR_thigh" joint="RR_thigh_joint" class="hip"/>
    <general name="RR_calf" joint="RR_calf_joint" class="knee"/>
    <general name="RL_hip" joint="RL_hip_joint" class="abduction"/>
    <general name="RL_thigh" joint="RL_thigh_joint" class="hip"/>
    <general name="RL_calf" joint="RL_calf_joint" class="knee"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <velocimeter name="imu_vel" site="imu"/>
  </sensor>

  <keyframe>
    <key name="home"
         qpos="0 0 0.285 1 0 0 0
               0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8"
         ctrl="0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8"/>
  </keyframe>
</mujoco>
