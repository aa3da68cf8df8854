// A robot profile (experiment/robot_profile.h) applied to the yarp backend's options: shared by
// the backend's registration (`vorbench run --backend yarp`) and `vorbench robot-check`.
#pragma once

#include <algorithm>

#include "experiment/robot_profile.h"
#include "robot/yarp_backend.h"

namespace vorbench::app {

inline void apply_robot_profile(const vorbench::experiment::RobotProfile& p,
                                vorbench::robot::YarpBackendOptions* y) {
  y->robot_prefix = p.prefix;
  for (int j = 0; j < vorbench::robot::kHeadAxes; ++j) {
    y->joint_limits[j] = {p.joints[j].min_deg, p.joints[j].max_deg};
  }
  y->neck_velocity_limit_deg_s =
      std::min({p.joints[0].velocity_limit_deg_s, p.joints[1].velocity_limit_deg_s,
                p.joints[2].velocity_limit_deg_s});
  y->eye_velocity_limit_deg_s =
      std::min({p.joints[3].velocity_limit_deg_s, p.joints[4].velocity_limit_deg_s,
                p.joints[5].velocity_limit_deg_s});
  y->gyro_axis = p.gyro_axis;
  y->gyro_sign = p.gyro_sign;
  y->camera_fov_y_deg = p.camera_fov_y_deg;
  y->joint_limit_margin_deg = p.joint_limit_margin_deg;
  y->watchdog_timeout_ms = p.watchdog_timeout_ms;
}

}  // namespace vorbench::app
