# The iCub head as the yarp backend drives it (docs/robot.md, "The robot profile").
# Every key is required; units are in the names. A run with --backend yarp loads this profile
# (or the one given with --robot-profile) and checks every scenario's neck amplitude and velocity
# against it before anything moves.
# Sources: robotology/icub-main (iKin, the head control board), robotology/robots-configuration
# (head motor-control files, icubEyes.ini), robotology/icub-models (the head IMU frame).
name: icub
prefix: /icub                # ports <prefix>/head/rpc:i, ..., <prefix>/head/inertials/measures:o
control_period_ms: 10        # the control board's state:o period

# The head control board's joints, in board order (index 0..5). limits_deg: the real robot's
# range; velocity_limit_deg_s: what the backend may command (the firmware's software cap is
# 1000 deg/s; the neck is held far below it).
joints:
  - {name: neck_pitch,    index: 0, limits_deg: [-30, 22], velocity_limit_deg_s: 400}
  - {name: neck_roll,     index: 1, limits_deg: [-20, 20], velocity_limit_deg_s: 400}
  - {name: neck_yaw,      index: 2, limits_deg: [-45, 45], velocity_limit_deg_s: 400}
  - {name: eyes_tilt,     index: 3, limits_deg: [-30, 30], velocity_limit_deg_s: 1000}
  - {name: eyes_version,  index: 4, limits_deg: [-30, 30], velocity_limit_deg_s: 1000}
  - {name: eyes_vergence, index: 5, limits_deg: [0, 45],   velocity_limit_deg_s: 1000}

# The head IMU (multipleanalogsensorsserver, first gyro): which gyro axis (0 x, 1 y, 2 z) and
# sign give the rate about each neck joint. The legacy head IMU frame: x = -roll, y = pitch,
# z = yaw (tests/robot/imu_frame_test.cpp derives it from the neck's DH chain).
imu:
  gyro_axis: {neck_pitch: 1, neck_roll: 0, neck_yaw: 2}
  gyro_sign: {neck_pitch: 1, neck_roll: -1, neck_yaw: 1}

# The eye cameras (Dragonfly2 at 320x240; intrinsics are not on the wire). A vertical FOV of
# 50 deg is iCub_SIM's (fy 257 px); a calibrated robot has fx ~ fy ~ 220 px (icubEyes.ini).
cameras:
  width_px: 320
  height_px: 240
  fov_y_deg: 50

# Safety: what no scenario may ask of the neck, and how the backend guards the joints.
safety:
  neck_peak_velocity_deg_s: 150   # a scenario's peak neck velocity must not exceed this
  joint_limit_margin_deg: 1.0     # the motion must stay this far inside the limits
  watchdog_timeout_ms: 100        # no fresh command (or no state) this long: joints stopped
