// The kinematic head: an ideal head with no physics. The neck follows the scenario's motion
// exactly; the eyes follow their velocity commands exactly (integrated over each step) within the
// iCub's joint limits. The reference against which physics and robot backends are judged.
#pragma once

#include "engine/head_backend.h"

namespace vorbench {

struct KinematicBackendParams {
  // iCub v2 head limits (docs/model.md#the-icub-head), deg.
  double eyes_tilt_min_deg = -30.0, eyes_tilt_max_deg = 30.0;
  double eyes_version_min_deg = -30.0, eyes_version_max_deg = 30.0;
  double eye_velocity_max_deg_s = 1000.0;  // the robots' software cap
};

class KinematicBackend final : public HeadBackend {
 public:
  explicit KinematicBackend(KinematicBackendParams params = {});

  std::string name() const override { return "kinematic"; }
  bool wall_clock() const override { return false; }
  HeadState start(const HeadMotion& motion) override;
  HeadState step(const EyeVelocityCommand& command, double dt_s) override;
  void stop() override;
  void state_fields(StateFields* out) override;  // clock and eyes (not the motion: the run's own)

 private:
  HeadState state_at(double t_s) const;

  KinematicBackendParams params_;
  HeadMotion motion_;
  double t_s_ = 0.0;
  double tilt_deg_ = 0.0, version_deg_ = 0.0;
  double tilt_vel_deg_s_ = 0.0, version_vel_deg_s_ = 0.0;
};

}  // namespace vorbench
