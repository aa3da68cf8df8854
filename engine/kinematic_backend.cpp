#include "engine/kinematic_backend.h"

#include <algorithm>

#include "engine/state_fields.h"

namespace vorbench {
namespace {

// Integrates one eye joint for dt under a velocity command, stopping at the joint limits; the
// velocity reported is the one the joint actually had (zero against a limit).
void integrate_joint(double command_deg_s, double max_speed_deg_s, double min_deg, double max_deg,
                     double dt_s, double* position_deg, double* velocity_deg_s) {
  const double v = std::clamp(command_deg_s, -max_speed_deg_s, max_speed_deg_s);
  const double target = std::clamp(*position_deg + v * dt_s, min_deg, max_deg);
  *velocity_deg_s = dt_s > 0 ? (target - *position_deg) / dt_s : 0.0;
  *position_deg = target;
}

}  // namespace

KinematicBackend::KinematicBackend(KinematicBackendParams params) : params_(params) {}

HeadState KinematicBackend::state_at(double t_s) const {
  HeadState s;
  s.t_s = t_s;
  const int axis = motion_.plane == Plane::kHorizontal ? 2 : 0;
  s.neck_deg[axis] = motion_.position_deg(t_s);
  s.neck_vel_deg_s[axis] = motion_.velocity_deg_s(t_s);
  s.gyro_deg_s[axis] = s.neck_vel_deg_s[axis];
  s.eyes_deg[0] = tilt_deg_;
  s.eyes_deg[1] = version_deg_;
  s.eyes_vel_deg_s[0] = tilt_vel_deg_s_;
  s.eyes_vel_deg_s[1] = version_vel_deg_s_;
  return s;
}

HeadState KinematicBackend::start(const HeadMotion& motion) {
  motion_ = motion;
  t_s_ = 0.0;
  // Gaze straight ahead: the eyes start counter-rotated against the head's starting angle.
  tilt_deg_ = version_deg_ = 0.0;
  (motion.plane == Plane::kHorizontal ? version_deg_ : tilt_deg_) = -motion.position_deg(0.0);
  tilt_vel_deg_s_ = version_vel_deg_s_ = 0.0;
  return state_at(t_s_);
}

HeadState KinematicBackend::step(const EyeVelocityCommand& command, double dt_s) {
  integrate_joint(command.tilt_deg_s, params_.eye_velocity_max_deg_s, params_.eyes_tilt_min_deg,
                  params_.eyes_tilt_max_deg, dt_s, &tilt_deg_, &tilt_vel_deg_s_);
  integrate_joint(command.version_deg_s, params_.eye_velocity_max_deg_s,
                  params_.eyes_version_min_deg, params_.eyes_version_max_deg, dt_s, &version_deg_,
                  &version_vel_deg_s_);
  t_s_ += dt_s;
  return state_at(t_s_);
}

void KinematicBackend::stop() { tilt_vel_deg_s_ = version_vel_deg_s_ = 0.0; }

void KinematicBackend::state_fields(StateFields* out) {
  out->value("t_s", &t_s_);
  out->value("tilt_deg", &tilt_deg_);
  out->value("version_deg", &version_deg_);
  out->value("tilt_vel_deg_s", &tilt_vel_deg_s_);
  out->value("version_vel_deg_s", &version_vel_deg_s_);
}

}  // namespace vorbench
