# hardware_like: the paper's large lab arena (lab_6x5.yaml) with every realism knob set to
# what a Go1 with a typical 2-D LiDAR shows. Sources of each figure (numbers only):
#
# LiDAR (RPLIDAR A2M8 datasheet, Slamtec; cross-checked with RPLIDAR A3 and Hokuyo UST-10LX):
#   beams 400: A2M8 angular resolution 0.9 deg at its typical 10 Hz scan rate (A3: 0.225-0.3375
#     deg; UST-10LX: 0.25 deg over 270 deg).
#   noise_std_m 0.02: A2M8 accuracy 1 % of range up to 3 m (2 cm at the 2.12 m lab range);
#     UST-10LX +-40 mm accuracy; A3 1 % class.
#   quantization_m 0.001: A2M8 resolution < 0.5 mm up to 1.5 m, < 1 % beyond; its protocol
#     reports millimetres (q2 fixed point); 1 mm kept as the reported step.
#   dropout 0.01: no datasheet gives a figure (dark, glossy or glancing surfaces): judgement.
#   dropout_run_beams 4: a dark or glancing patch spans several neighbouring beams (4 beams of
#     0.9 deg: 13 cm at 2 m), so misses come in runs, not one beam at a time: judgement.
#   min_range_m 0.15: A2M8 distance range 0.15-12 m (A-series blind zone; A1: 0.15 m too).
#   scan_period_s 0.1: A2M8's typical 10 Hz scan rate; each beam is cast at its own time
#     over the turn while the robot moves (the scan is not deskewed).
#   tilt_with_body: the LiDAR is bolted to the trunk; floor_filter_m 0.05 (robot-side filter).
#   latency_s 0.02: driver and transport after a turn ends (the turn's own 0.1 s is now
#     scan_period_s: a beam's mean age is 0.05 + 0.02 s): judgement.
#   randomize.lidar_offset_m 0.01: a 1 cm mounting tolerance: judgement.
# IMU (typical MEMS IMU such as Bosch BMI088: gyro noise density 0.014 deg/s/sqrt(Hz); a
#   VectorNav VN-100 class attitude filter: 0.5 deg RMS roll / pitch):
#   control.imu_noise_std_rad_s 0.004: 0.014 deg/s/sqrt(Hz) = 2.4e-4 rad/s/sqrt(Hz) over a
#     ~230 Hz bandwidth gives 3.7e-3 rad/s per sample.
#   control.imu_tilt_noise_std_rad 0.008: 0.5 deg RMS.
#   localization.gyro_* and velocity_*: the odometry defaults (docs/SCENARIOS.md argues them).
#   localization.scan_matching stays false: odometry alone, the harsher case (a robot with a
#     LiDAR SLAM front end maps better; `--set robot.localization.scan_matching=true` gates
#     that case; docs/MARGINS.md, "Scan matching").
#   control.velocity_noise_std_mps 0.05: the leg-kinematics velocity estimate, as odometry's.
# Joints and motors (Unitree Go1 URDF, go1_description in unitreerobotics/unitree_ros):
#   control.motor_model torque_speed: stall torque = the URDF's effort limits 23.7 N m hip /
#     thigh, 35.55 N m knee; no-load speed = its velocity limits 30.1 / 30.1 / 20.06 rad/s.
#   control.encoder_noise_std_rad 0.001: the motor's rotor encoder behind its 6.33:1 gearbox
#     resolves ~3e-5 rad at the joint; gearbox backlash and compliance (order 0.05 deg) dominate:
#     judgement. control.encoder_velocity_noise_std_rad_s 0.03: that resolution differenced at
#     1 kHz: judgement.
#   randomize.motor_strength [0.9, 1.1]: legged_gym's motor strength range (motor-to-motor
#     spread, a warm motor's torque loss); pd_gain_spread 0.05: judgement.
#   randomize.joint_offset_rad 0.02: each joint's encoder zero off by up to 0.02 rad (about
#     1 degree of calibration error), unknown to the controller: judgement.
#   robot.model_revision menagerie_2024 (now every scenario's default): the inertials, joint
#     damping (2 N m s/rad, abduction 1) and friction loss (0.2 N m) of MuJoCo Menagerie's Go1;
#     randomize.joint_dynamics [0.9, 1.1]: each joint's damping and friction loss +-10 %
#     (judgement: motor-to-motor spread).
#   robot.actuation.latency_s 0.02: joint targets reach the motors 20 ms after the controller
#     computes them (a Go1's motor bus and board buffering, ~20-30 ms; walk-these-ways
#     randomizes 0-6 steps of its 50 Hz policy during training). The motor PD runs every
#     4 ms physics step (250 Hz).
#   randomize.link_mass [0.9, 1.1]: mujoco_playground's Go1 joystick randomization (every
#     link's mass). Its trunk COM +-5 cm (randomize.com_offset_m) is left out: the walker falls
#     with a 2 cm offset already (docs/REALISM.md).
# Body and floor: payload [0, 1] kg (the LiDAR, ~0.2 kg for an A2, its mount, a compute box
#   and cables); friction [0.4, 1.0] (mujoco_playground's floor friction range; legged_gym
#   [0.5, 1.25]; rubber feet on a lab floor sit in it); rough floor of 1 cm
#   (a lab floor's unevenness and mats); pushes of 10-30 N every 4-8 s (cable tug, bumps):
#   judgement.
name: hardware_like
seed: 0
arena:
  size_m: [6.0, 5.0]
  cell_size_m: 1.0
  obstacles:
    boxes: {count: 4, half_extent_m: [0.35, 0.45], height_m: 0.5, snap_to_cells: true}
  walls: {enabled: false}
  terrain: {kind: rough, amplitude_m: 0.01}
  # Every free cell reachable: 5 of 43 seeds drew a cell boxed in by three boxes and the
  # arena's edge, which caps their coverage at 25/26 = 0.962 under the 0.98 target.
  connected_free: true
robot:
  model: go1
  model_revision: menagerie_2024
  lidar: {beams: 400, range_m: 2.12, mount_height_m: 0.1, noise_std_m: 0.02, dropout: 0.01,
          quantization_m: 0.001, tilt_with_body: true, floor_filter_m: 0.05,
          dropout_run_beams: 4, min_range_m: 0.15, scan_period_s: 0.1}
  localization: {mode: odometry}
  latency_s: 0.02
  actuation: {latency_s: 0.02}
  control:
    imu_noise_std_rad_s: 0.004
    imu_tilt_noise_std_rad: 0.008
    velocity_noise_std_mps: 0.05
    encoder_noise_std_rad: 0.001
    encoder_velocity_noise_std_rad_s: 0.03
    motor_model: torque_speed
randomize:
  payload_kg: [0.0, 1.0]
  friction: [0.4, 1.0]
  motor_strength: [0.9, 1.1]
  pd_gain_spread: 0.05
  lidar_offset_m: 0.01
  push: {interval_s: [4.0, 8.0], force_n: [10.0, 30.0], duration_s: 0.1}
  joint_dynamics: [0.9, 1.1]
  link_mass: [0.9, 1.1]
  joint_offset_rad: 0.02
start: random
explorer: {name: tour}
locomotion: legged
limits:
  target_coverage: 0.98
  max_decisions: 150
  max_sim_time_s: 1800.0
  move_timeout_s: 20.0
recording:
  body_pose_rate_hz: 25.0
