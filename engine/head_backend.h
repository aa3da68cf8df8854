// The head-backend interface: what the VOR control loop needs from a head, simulated or real.
//
// Conventions (every backend maps its own joints onto these):
// - Angles in degrees, angular velocities in deg/s, time in seconds.
// - Head and eye angles of one plane are measured about the same axis in the same sense, so the
//   retinal slip of that plane is head velocity + eye velocity (the eyes counter-rotate when the
//   eye velocity is the negative of the head velocity). Horizontal plane: neck_yaw and
//   eyes_version; vertical plane: neck_pitch and eyes_tilt.
// - Per-eye pan: left = version + vergence/2, right = version - vergence/2.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/head_motion.h"

namespace vorbench {

// One reading of the head's sensors.
struct HeadState {
  double t_s = 0.0;                      // the backend's clock (robot time)
  double neck_deg[3] = {0, 0, 0};        // pitch, roll, yaw
  double neck_vel_deg_s[3] = {0, 0, 0};  // pitch, roll, yaw
  double eyes_deg[3] = {0, 0, 0};        // tilt, version, vergence
  double eyes_vel_deg_s[3] = {0, 0, 0};  // tilt, version, vergence
  double gyro_deg_s[3] = {0, 0, 0};      // head angular velocity about the pitch, roll, yaw axes
  // When the reading in gyro_deg_s was sampled (the sensor's own clock, s). A head whose gyro is
  // slower than the loop (a robot's IMU or encoders at 100 Hz against 2 ms steps) returns the
  // same reading on several steps; the stamp tells the loop which steps bring a new sample.
  // Negative: a new sample on every step (the kinematic and MuJoCo heads).
  double gyro_sample_t_s = -1.0;

  // Head and eye(-in-head) velocity of a plane, in the convention above.
  double head_velocity_deg_s(Plane plane) const;  // from the neck's encoders
  double gyro_velocity_deg_s(Plane plane) const;  // from the gyro (the head's own sensor)
  double eye_velocity_deg_s(Plane plane) const;
  double eye_position_deg(Plane plane) const;
};

// The command the loop sends each step: conjugate eye velocities (vergence is held).
struct EyeVelocityCommand {
  double version_deg_s = 0.0;
  double tilt_deg_s = 0.0;
};

enum class Camera { kLeftEye, kRightEye, kScene };

// A rendered or received camera image: tightly packed RGB, rows top to bottom, with the pinhole
// intrinsics that map it to angles.
struct CameraFrame {
  double t_s = 0.0;
  int width = 0;
  int height = 0;
  double fx_px = 0.0, fy_px = 0.0, cx_px = 0.0, cy_px = 0.0;
  std::vector<std::uint8_t> rgb;
};

class StateFields;  // engine/state_fields.h

class HeadBackend {
 public:
  virtual ~HeadBackend() = default;

  virtual std::string name() const = 0;

  // True when time passes by itself (a real robot): step() then waits for the robot's clock.
  virtual bool wall_clock() const = 0;

  // Prepares a run of this head motion: neck at the motion's position at t = 0, the eyes
  // counter-rotated against it (gaze straight ahead: eye angle = -head angle in the motion's
  // plane, so that counter-rotating stays within the eyes' +-30 deg), clock at 0.
  virtual HeadState start(const HeadMotion& motion) = 0;

  // Applies `command` to the eyes for the next dt_s of backend time, the neck following the
  // motion, and returns the state at the end of that interval.
  virtual HeadState step(const EyeVelocityCommand& command, double dt_s) = 0;

  // Eyes to zero velocity, neck held. Safe to call more than once.
  virtual void stop() = 0;

  // Optional: a visual surround that really moves, at `velocity_ratio` x the head's velocity in
  // the motion's plane (about the neck joint of that plane), so that cameras see what the
  // gain-adaptation paradigms demand (loop.visual_gain G: ratio 1 - G). Called before start().
  // Returns false when this backend has no surround it can move (its slip is then computed by
  // the loop alone; optical flow would not see the surround's motion).
  virtual bool set_surround_velocity_ratio(double /*velocity_ratio*/) { return false; }

  // Optional cameras. Returns false when this backend has no such camera.
  virtual bool capture(Camera /*camera*/, CameraFrame* /*frame*/) { return false; }

  // Optional: the backend's dynamic state (its clock, the eyes) as fields of a run's state file
  // (engine/state_fields.h, engine/state_io.h), so that a loaded run continues bit for bit. A
  // backend that lists none starts its head afresh (start()) in a loaded run.
  virtual void state_fields(StateFields* /*out*/) {}
};

}  // namespace vorbench
