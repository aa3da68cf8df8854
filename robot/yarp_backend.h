// The `yarp` head backend: drives an iCub head (a real robot, a YARP simulator, or
// `vorbench serve`) over YARP's own protocol, with no YARP library.
//
// It resolves `<robot>/head/rpc:i`, `command:i`, `state:o` and `<robot>/head/inertials/measures:o`
// (and, when asked, `<robot>/cam/left|right`) through the name server; checks the control-board
// protocol ([get] [prot] must be 1.9 or a later 1.x); at start() brings the head to the motion's
// initial pose in position mode, then puts all six joints in velocity mode and streams `[vmos]`
// commands on command:i: the eyes get the loop's commands, the neck follows the scenario's
// sinusoid (its velocity plus a position correction), the vergence is held. Output ports are
// read by connection reversal (no port of our own is registered).
//
// Time: the neck follows the motion in wall time from the first step() on (a physical joint
// cannot wait for the loop); step() returns dt after the previous step was due, or at once while
// a loop that fell behind catches up; HeadState::t_s is the sum of the steps' dt.
//
// Safety: commands are clamped to the joint limits (with a margin) and to velocity limits; a
// watchdog commands zero velocity when no fresh command went out for watchdog_timeout_ms or the
// state stream stalled for as long, and says so on stderr; stop() zeroes the joints and restores
// the control modes found at connection. The move to the start pose is stopped ([set] [stos])
// on every way out of it but arriving: stop() from another thread, Ctrl-C, the homing timeout,
// a refusal or a lost link. When the controller dies, the boards' velocity timeout (100 ms on
// `vorbench serve`) stops the joints. When the link drops or the robot restarts mid-run the
// eyes are stopped and the backend reconnects (for reconnect_timeout_s) or step() throws a
// std::runtime_error that says what was lost.
//
// Recording: with YarpBackendOptions::record_dir the robot's side of the session is written in
// yarpdatadumper's folder layout as it happens (see record_dir).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "engine/head_backend.h"
#include "robot/icub_head.h"

namespace vorbench::robot {

// Where the loop's joint and head velocities come from (YarpBackendOptions::velocity_source).
// Each trial the backend compares stateExt:o's velocities and the IMU's gyro with the encoders'
// derivative (state:o positions over their envelope time stamps): a source that disagrees, or
// stays constant while the encoders move, is reported and, in kAuto, not used.
//   kAuto:     joint velocities from stateExt:o while it agrees, else the encoders; the gyro
//              field from the IMU while it agrees, else the encoders' neck velocities. Until a
//              source has been checked once (the first trial) the encoders stand in.
//   kEncoders: everything from the encoders (the others are still checked and reported).
//   kStateExt: joints and gyro field from stateExt:o; a failed check stops the run.
//   kGyro:     neck velocities and gyro field from the IMU, eyes from the encoders; a failed
//              check stops the run.
enum class VelocitySource { kAuto, kEncoders, kStateExt, kGyro };
// "auto", "encoders", "stateext", "gyro"; throws std::invalid_argument naming the choices.
VelocitySource parse_velocity_source(const std::string& text);
const char* velocity_source_name(VelocitySource source);

// One trial's cross-check of the sensed velocities (about the motion's neck joint).
struct VelocityCheck {
  int trial = 0;                   // 1-based
  int samples = 0;                 // state:o messages compared
  double encoder_rms_deg_s = 0.0;  // RMS of the encoders' derivative
  bool have_state_ext = false;
  double state_ext_rms_deg_s = 0.0;        // RMS of stateExt:o's velocity
  double state_ext_error_rms_deg_s = 0.0;  // RMS of stateExt:o - encoders
  bool state_ext_ok = false;
  bool have_gyro = false;
  double gyro_rms_deg_s = 0.0;
  double gyro_error_rms_deg_s = 0.0;  // RMS of gyro - encoders
  bool gyro_ok = false;
  // Did the head follow the motion: the neck's amplitude from the encoders and the motion's,
  // and the RMS of (measured - commanded) position.
  double measured_amplitude_deg = 0.0;
  double motion_amplitude_deg = 0.0;
  double tracking_rms_deg = 0.0;
  bool followed = true;
  std::string note;  // why a source or the head failed, empty when all is well
};

struct YarpBackendOptions {
  std::string server;                      // "HOST:PORT"; empty: yarp.conf, else 127.0.0.1:10000
  std::string robot_prefix = "/icub";      // "/icubSim" for the simulator
  std::string local_prefix = "/vorbench";  // our side's names in the connection headers
  bool cameras = false;                    // read <robot>/cam/left|right
  double camera_fov_y_deg = 50.0;          // intrinsics of the received frames (not on the wire)

  double connect_timeout_s = 2.0;
  double rpc_timeout_s = 2.0;
  double watchdog_timeout_ms = 100.0;
  double stall_timeout_s = 1.0;      // state silent this long: the link is taken as lost
  double reconnect_timeout_s = 5.0;  // then reconnecting is tried this long
  double homing_speed_deg_s = 20.0;
  double homing_timeout_s = 15.0;
  double homing_tolerance_deg = 0.5;

  double eye_velocity_limit_deg_s = 1000.0;  // the robots' software cap
  double neck_velocity_limit_deg_s = 400.0;
  double joint_limit_margin_deg = 1.0;    // commands driving further into a limit are zeroed
  double neck_position_gain_per_s = 5.0;  // neck: v = h(t) + gain * (p(t) - measured)
  std::array<JointLimits, kHeadAxes> joint_limits = kHeadJointLimits;

  // When set, the session is recorded in yarpdatadumper's layout (robot/datadumper.h) in this
  // folder: <robot>/head/state:o and the IMU as received (tx + rx stamps), and the velocity
  // commands sent to command:i as `<local>/head/command:o`, so that yarpdataplayer can replay
  // it and `vorbench import` turns it into a run directory.
  std::string record_dir;

  // Ctrl-C / SIGTERM during a run: step() stops the joints, restores the control modes and
  // throws a std::runtime_error saying so (installed only where the signal has no handler yet).
  bool handle_interrupts = true;

  // The IMU gyro's (x, y, z) mapped onto rates about the neck pitch, roll, yaw axes:
  // rate[i] = gyro_sign[i] * gyro[gyro_axis[i]]. The default is the iCub head IMU's frame
  // (robot/icub_head.h), which `vorbench serve` publishes too.
  std::array<int, 3> gyro_axis = kGyroAxisForJoint;
  std::array<double, 3> gyro_sign = kGyroSignForJoint;

  // The sensed velocities (VelocitySource) and how they are checked each trial. A source
  // agrees when RMS(source - encoders) <= velocity_tolerance x RMS(encoders) + the floor (the
  // encoders' own differentiation noise: 0.01 deg steps over 10 ms are 1 deg/s); it is constant
  // when its RMS is under 5 % of the encoders'. No verdict while the encoders' RMS is under the
  // floor (the head still).
  VelocitySource velocity_source = VelocitySource::kAuto;
  double velocity_tolerance = 0.3;
  double velocity_floor_deg_s = 2.0;
  // The head must follow the motion: each trial the neck's measured amplitude must be within
  // follow_amplitude_tolerance (relative) of the motion's, and its tracking RMS at most
  // follow_tracking_tolerance x the amplitude + 0.5 deg; otherwise step() stops the joints and
  // throws, naming what was measured. Checked only when the motion's amplitude is >= 0.5 deg.
  double follow_amplitude_tolerance = 0.3;
  double follow_tracking_tolerance = 0.3;
};

// The newest velocities each source gave (deg/s; joints in control-board order, gyro mapped to
// pitch, roll, yaw rates).
struct SensedVelocities {
  std::array<double, kHeadAxes> encoders_deg_s{};
  bool have_state_ext = false;
  std::array<double, kHeadAxes> state_ext_deg_s{};
  bool have_gyro = false;
  std::array<double, 3> gyro_deg_s{};
};

class YarpBackendImpl;

class YarpBackend final : public vorbench::HeadBackend {
 public:
  // Connects to the robot's ports and checks the protocol; throws with a clear message when
  // the name server or a port cannot be reached.
  explicit YarpBackend(YarpBackendOptions options);
  ~YarpBackend() override;

  std::string name() const override { return "yarp"; }
  bool wall_clock() const override { return true; }
  vorbench::HeadState start(const vorbench::HeadMotion& motion) override;
  vorbench::HeadState step(const vorbench::EyeVelocityCommand& command, double dt_s) override;
  void stop() override;
  bool capture(vorbench::Camera camera, vorbench::CameraFrame* frame) override;

  // How often the watchdog stopped the joints, and how often the link was re-established.
  int watchdog_trips() const;
  int reconnects() const;
  // The watchdog's last message (empty when it never fired).
  std::string last_watchdog_message() const;
  // What each source measures now, and the checks of the trials so far.
  SensedVelocities sensed() const;
  std::vector<VelocityCheck> velocity_checks() const;

 private:
  std::unique_ptr<YarpBackendImpl> impl_;
};

std::unique_ptr<vorbench::HeadBackend> make_yarp_backend(const YarpBackendOptions& options);

}  // namespace vorbench::robot
