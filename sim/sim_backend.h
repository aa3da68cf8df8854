// The MuJoCo backend of the head-backend interface: the iCub head model built by models/,
// physics at a fixed step (1 ms by default), servos on every joint, an IMU gyro, and eye cameras
// rendered off-screen with OSMesa (no display, no GPU) only when asked.
//
// Joint mapping, MuJoCo (iCub / iKin signs) -> HeadState (engine/head_backend.h):
//   neck_pitch -> neck_deg[0]   same sign (positive: head looks up)
//   neck_roll  -> neck_deg[1]   same sign
//   neck_yaw   -> neck_deg[2]   NEGATED  (iKin: positive yaw turns the head to the left, positive
//                               eye pan turns the eyes to the right; the engine measures head and
//                               eyes of a plane in one sense, here "positive = to the right")
//   eyes_tilt  -> eyes_deg[0]   same sign (positive: eyes look up, like neck_pitch)
//   l_eye_pan, r_eye_pan -> eyes_deg[1] version = (l + r) / 2, eyes_deg[2] vergence = l - r,
//                               i.e. l = version + vergence / 2, r = version - vergence / 2
//                               (iCub signs; vergence > 0 converges)
//   gyro (site imu: x = pitch axis, y = roll axis, z = yaw axis) -> gyro_deg_s {x, y, -z}
// So slip = head velocity + eye velocity in both planes, and the eyes counter-rotate when the eye
// velocity is the negative of the head velocity.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "engine/head_backend.h"

namespace vorbench::sim {

struct SimBackendOptions {
  std::string model_path;       // MJCF; empty: the model the build wrote (default_sim_model_path())
  double physics_dt_s = 0.001;  // 0 < dt <= 4 ms (the servos' explicit-integration bound)
  // Eye image size; 0 keeps the model's (the numerics eye_width_px, eye_height_px the builder
  // writes: the URDF's camera sensors, or 320x240).
  int eye_width_px = 0, eye_height_px = 0;
  // Vertical field of view of both eye cameras; 0 keeps the model's (the builder's default: 50).
  double eye_fovy_deg = 0.0;
  int scene_width_px = 640, scene_height_px = 480;
  double fps = 30.0;  // camera frame rate; frame_period_s() rounds it to whole physics steps

  // Software limits (the iCub's: robots' configs cap at 1000 deg/s; head-*.xml ranges).
  double eye_velocity_max_deg_s = 1000.0;
  double neck_velocity_max_deg_s = 1000.0;
  double eyes_tilt_min_deg = -30.0, eyes_tilt_max_deg = 30.0;
  double eyes_version_min_deg = -30.0, eyes_version_max_deg = 30.0;
  double eye_limit_approach_gain_per_s = 80.0;  // speed cap = gain x distance to the limit
  double vergence_deg = 0.0;                    // held by a proportional loop on the two pan servos
  double vergence_hold_gain_per_s = 20.0;
  // The neck servo adds the inverse-dynamics torque of the desired motion (gravity, Coriolis and
  // joint-space inertia times the desired acceleration), as the robot's torque-level controllers
  // do.
  bool neck_feedforward = true;
};

// Thrown for a missing or invalid model, bad options, or a rendering failure; the message names
// the file or option.
class SimError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where the build put the iCub head MJCF.
std::string default_sim_model_path();

// A camera's pose and motion in the world (MuJoCo's ground truth at the current state).
// Rotation columns are the camera's x (image right), y (image down) and z (optical axis) in world
// coordinates: the OpenCV / iKin eye-frame convention.
struct CameraGroundTruth {
  std::array<double, 3> position_m{};
  std::array<double, 9> rotation_world_from_camera{};  // row-major 3x3
  std::array<double, 3> angular_velocity_world_rad_s{};
  std::array<double, 3> angular_velocity_camera_rad_s{};  // same, in the camera axes above
  std::array<double, 3> linear_velocity_world_m_s{};
};

class SimBackend final : public HeadBackend {
 public:
  explicit SimBackend(const SimBackendOptions& options);
  ~SimBackend() override;
  SimBackend(const SimBackend&) = delete;
  SimBackend& operator=(const SimBackend&) = delete;

  std::string name() const override { return "sim"; }
  bool wall_clock() const override { return false; }
  HeadState start(const HeadMotion& motion) override;
  // dt_s must be a whole number of physics steps (throws std::invalid_argument otherwise).
  HeadState step(const EyeVelocityCommand& command, double dt_s) override;
  void stop() override;
  // The textured target box (the model's mocap body "surround") turns about the driven neck
  // joint's axis at velocity_ratio x the head's velocity; 0 keeps it still. A ratio other than 0
  // on a model without that body throws SimError.
  bool set_surround_velocity_ratio(double velocity_ratio) override;
  // Renders the current state (OSMesa; the context is made on first use, 0.1-0.4 s).
  bool capture(Camera camera, CameraFrame* frame) override;

  // Poses the head kinematically (degrees, HeadState convention: neck pitch, roll, yaw, eyes
  // tilt, version, vergence), velocities zero; the state is then consistent for rendering and
  // ground truth. Values outside the joint ranges are rejected with std::invalid_argument.
  void set_joints_deg(const std::array<double, 6>& joints_deg);

  HeadState state() const;
  CameraGroundTruth camera_ground_truth(Camera camera) const;
  double time_s() const;
  double physics_dt_s() const;
  int steps_per_frame() const;  // physics steps per camera frame at options().fps
  double frame_period_s() const;
  const SimBackendOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::unique_ptr<HeadBackend> make_sim_backend(const SimBackendOptions& options);
// From a run's backend options by name (all optional): sim_model (MJCF path), sim_physics_dt_ms,
// sim_fps, sim_fovy_deg, sim_eye_width, sim_eye_height; other names are ignored. Throws
// std::invalid_argument naming an option that is not a number.
std::unique_ptr<HeadBackend> make_sim_backend(const std::map<std::string, std::string>& options);

}  // namespace vorbench::sim
