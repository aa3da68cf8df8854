// A head backend for the vision tests whose eye camera is the exact ray-cast scene
// (synthetic_scene.h): no simulator, so the true camera motion of every frame is known.
#pragma once

#include <string>

#include "engine/head_backend.h"
#include "engine/head_motion.h"
#include "tests/vision/synthetic_scene.h"

namespace vorbench::vision::testing {

// A head backend whose eye camera is the exact ray-cast scene: the head turns about the neck
// pivot with the motion, the eye turns in the head by the integrated eye-velocity command.
class RayCastHead final : public HeadBackend {
 public:
  explicit RayCastHead(const NoisePlaneScene& scene) : scene_(scene) {}
  std::string name() const override { return "ray-cast"; }
  bool wall_clock() const override { return false; }
  HeadState start(const HeadMotion& motion) override {
    motion_ = motion;
    t_s_ = 0.0;
    eye_deg_ = 0.0;
    return state({});
  }
  HeadState step(const EyeVelocityCommand& command, double dt_s) override {
    t_s_ += dt_s;
    eye_deg_ +=
        dt_s * (motion_.plane == Plane::kHorizontal ? command.version_deg_s : command.tilt_deg_s);
    return state(command);
  }
  void stop() override {}
  bool capture(Camera camera, CameraFrame* frame) override {
    if (camera != Camera::kLeftEye) return false;
    *frame = scene_.render(PinholeCamera{}, pose(), t_s_);
    return true;
  }
  CameraPose pose() const {
    const Eigen::Vector3d axis = head_axis(motion_.plane);
    const Eigen::Matrix3d head = rotation_about(axis, motion_.position_deg(t_s_));
    CameraPose p;
    p.position_m = kNeckPivot - head * kNeckPivot;
    p.world_from_camera = head * rotation_about(axis, eye_deg_);
    return p;
  }

 private:
  // Encoders in the engine's convention; here a positive head angle turns the camera right (up).
  HeadState state(const EyeVelocityCommand& command) const {
    HeadState s;
    s.t_s = t_s_;
    const int neck = motion_.plane == Plane::kHorizontal ? 2 : 0;
    s.neck_vel_deg_s[neck] = motion_.velocity_deg_s(t_s_);
    s.eyes_vel_deg_s[0] = command.tilt_deg_s;
    s.eyes_vel_deg_s[1] = command.version_deg_s;
    return s;
  }

  const NoisePlaneScene& scene_;
  HeadMotion motion_;
  double t_s_ = 0.0, eye_deg_ = 0.0;
};

}  // namespace vorbench::vision::testing
