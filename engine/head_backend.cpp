#include "engine/head_backend.h"

namespace vorbench {

double HeadState::head_velocity_deg_s(Plane plane) const {
  return plane == Plane::kHorizontal ? neck_vel_deg_s[2] : neck_vel_deg_s[0];
}

double HeadState::gyro_velocity_deg_s(Plane plane) const {
  return plane == Plane::kHorizontal ? gyro_deg_s[2] : gyro_deg_s[0];
}

double HeadState::eye_velocity_deg_s(Plane plane) const {
  return plane == Plane::kHorizontal ? eyes_vel_deg_s[1] : eyes_vel_deg_s[0];
}

double HeadState::eye_position_deg(Plane plane) const {
  return plane == Plane::kHorizontal ? eyes_deg[1] : eyes_deg[0];
}

}  // namespace vorbench
