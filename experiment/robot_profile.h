// A robot profile (robots/icub.yaml, docs/robot.md "The robot profile"): what the yarp backend
// must know about a robot that is not on the wire: its port prefix, the head joints' limits and
// velocity limits, the IMU's axes and signs, the cameras' intrinsics, the control period and the
// safety limits. `vorbench run --backend yarp` loads one (--robot-profile, default
// robots/icub.yaml) and checks the scenario's neck amplitude and velocity against it before
// anything moves.
#pragma once

#include <array>
#include <string>

#include "engine/head_motion.h"

namespace vorbench::experiment {

struct ProfileJoint {
  std::string name;
  double min_deg = 0.0, max_deg = 0.0;
  double velocity_limit_deg_s = 0.0;
};

struct RobotProfile {
  std::string file;  // where it was loaded from
  std::string name;
  std::string prefix;
  double control_period_ms = 10.0;
  std::array<ProfileJoint, 6> joints;  // board order: neck pitch, roll, yaw, eyes tilt, version,
                                       // vergence
  std::array<int, 3> gyro_axis{};      // per neck joint (pitch, roll, yaw): gyro axis 0..2
  std::array<double, 3> gyro_sign{};   // and sign, +1 or -1
  int camera_width_px = 320, camera_height_px = 240;
  double camera_fov_y_deg = 50.0;
  double neck_peak_velocity_deg_s = 150.0;
  double joint_limit_margin_deg = 1.0;
  double watchdog_timeout_ms = 100.0;
};

// The board-order joint names a profile must list.
constexpr std::array<const char*, 6> kProfileJointNames = {
    "neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt", "eyes_version", "eyes_vergence"};

// Loads and checks a profile; throws ScenarioError (experiment/scenario.h) naming the file, the
// line and the key, with the fix.
RobotProfile load_robot_profile(const std::string& file);

// Checks a scenario's motion against the profile: the neck's peak velocity against
// safety.neck_peak_velocity_deg_s and the joint's velocity limit, its position extent against
// the joint's limits less the margin. Throws std::invalid_argument naming the scenario, what it
// asks, the profile's file and key, and the fix.
void check_motion_against_profile(const RobotProfile& profile, const HeadMotion& motion,
                                  const std::string& scenario);

}  // namespace vorbench::experiment
