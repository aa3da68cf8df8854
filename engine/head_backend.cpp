#include "engine/head_backend.h"

#include <cmath>
#include <numbers>

namespace vorbench {

const char* plane_name(Plane plane) {
  return plane == Plane::kHorizontal ? "horizontal" : "vertical";
}

double HeadMotion::velocity_deg_s(double t_s) const {
  return peak_velocity_deg_s * std::sin(2.0 * std::numbers::pi * frequency_hz * t_s);
}

double HeadMotion::position_deg(double t_s) const {
  return -amplitude_deg() * std::cos(2.0 * std::numbers::pi * frequency_hz * t_s);
}

double HeadMotion::acceleration_deg_s2(double t_s) const {
  const double w = 2.0 * std::numbers::pi * frequency_hz;
  return peak_velocity_deg_s * w * std::cos(w * t_s);
}

double HeadMotion::amplitude_deg() const {
  return peak_velocity_deg_s / (2.0 * std::numbers::pi * frequency_hz);
}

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
