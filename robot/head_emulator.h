// A YARP-speaking iCub head: the control-board ports of `<robot>/head` (rpc:i, command:i,
// state:o, stateExt:o), the head IMU `<robot>/head/inertials/measures:o`, and, when the backend
// has eye cameras, `<robot>/cam/left` and `<robot>/cam/right`, registered with a YARP name
// server. The eyes are the caller's HeadBackend (kinematic, or the MuJoCo head), stepped at the
// control rate with the eye velocities the board's control modes produce; so that it behaves
// like a robot rather than an ideal model, commands arrive after a latency with seeded jitter,
// velocity commands expire after a timeout (as the boards' firmware does), and encoders are
// quantised.
//
// The neck (joints 0..2) and the vergence are integrated here from their commands (velocity or
// position mode) within the joint limits; the backend is started with a still head, its eyes
// driven by joints 3 (tilt) and 4 (version). The IMU reports the neck's angular velocity:
// gyro (x, y, z) = rates about the neck pitch, roll and yaw axes (deg/s), orientation (roll,
// pitch, yaw) = the neck angles (deg).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "engine/head_backend.h"
#include "robot/icub_head.h"
#include "robot/name_client.h"
#include "robot/port_server.h"

namespace vorbench::robot {

// The emulated boards' velocity timeout (HeadEmulatorOptions::velocity_timeout_ms).
constexpr double kDefaultVelocityTimeoutMs = 100.0;
// Largest message the head's ports accept: they receive commands and RPCs of under 1 KB (the
// ports that send images only receive `r` and admin messages).
constexpr std::size_t kHeadMaxMessageBytes = 1u << 20;

struct HeadEmulatorOptions {
  std::string robot_prefix = "/icub";  // ports <robot>/head/..., <robot>/cam/...
  std::string listen_host = "127.0.0.1";
  HostPort name_server;            // where to register the ports
  double control_rate_hz = 100.0;  // backend steps and state:o / IMU messages
  double camera_rate_hz = 30.0;
  double command_latency_ms = 0.0;      // from receiving a command to acting on it
  double command_jitter_ms = 0.0;       // uniform +- on top of the latency
  std::uint64_t seed = 1;               // for the jitter
  double encoder_resolution_deg = 0.0;  // 0: no quantisation
  // Safety: a velocity command older than this stops its joint, as the boards' firmware does,
  // so that a controller that dies or loses the link leaves the head still. A joint at the
  // neck's 400 deg/s cap coasts at most 40 deg, one at a VOR test's 20-50 deg/s 2-5 deg; the
  // yarp backend sends a command every loop step (2-10 ms) and its own watchdog zeroes the
  // joints after 100 ms without one, so a healthy run never meets this timeout.
  double velocity_timeout_ms = kDefaultVelocityTimeoutMs;
  double eye_velocity_max_deg_s = 1000.0;
  double neck_velocity_max_deg_s = 400.0;
  double default_reference_speed_deg_s = 10.0;  // position moves before [set] [vel]
  bool cameras = true;                          // offer camera ports when the backend captures
  // Fault injection, to reproduce what real set-ups do (docs/robot.md, "Faults the emulator
  // reproduces"):
  // - fake_state_ext: stateExt:o reports joint (and motor) velocities and accelerations of 0.0
  //   marked [ok] while the joints move, as YARP's fakeMotionControl does;
  // - fake_gyro: the IMU's gyro is a ramp (+1 deg/s per message on each axis, wrapping at 1000),
  //   unrelated to any motion, as YARP's fakeIMU's is;
  // - neck_frozen: the neck ignores its commands and stays where it is while the board answers
  //   as usual (an E-stop pressed, amplifiers off).
  bool fake_state_ext = false;
  bool fake_gyro = false;
  bool neck_frozen = false;
  // Connections per port and how long a peer may take over a message (port_server.h).
  ConnectionLimits connection_limits;
};

class HeadEmulator {
 public:
  HeadEmulator(vorbench::HeadBackend& backend, HeadEmulatorOptions options);
  ~HeadEmulator();
  HeadEmulator(const HeadEmulator&) = delete;
  HeadEmulator& operator=(const HeadEmulator&) = delete;

  // Opens and registers the ports and starts the control thread. Throws (naming the name
  // server) when the ports cannot be registered.
  void start();
  // Unregisters the ports, closes every connection, stops the threads. Safe to call twice.
  void stop();

  std::vector<Contact> ports() const;
  std::uint64_t state_messages() const { return state_sequence_; }
  // Joint positions now (deg, before quantisation), in control-board order.
  std::array<double, kHeadAxes> joint_positions() const;
  std::array<std::int32_t, kHeadAxes> control_modes() const;
  // Joint velocities of the last control step (deg/s), as stateExt:o reports them.
  std::array<double, kHeadAxes> joint_velocities() const;
  // Fault injection: while paused, state:o, stateExt:o and the IMU send nothing (a stalled
  // robot), the control loop keeps running.
  void pause_streams(bool paused) { streams_paused_ = paused; }
  // Fault injection: the neck stops following its commands (HeadEmulatorOptions::neck_frozen).
  void freeze_neck(bool frozen) {
    std::lock_guard<std::mutex> lock(mutex_);
    options_.neck_frozen = frozen;
  }

 private:
  using Clock = std::chrono::steady_clock;
  struct Pending {
    Clock::time_point due;
    std::function<void()> apply;
  };

  List on_rpc(const List& request);
  List on_command(const List& request);
  void schedule(std::function<void()> apply);
  void control_loop();
  void tick(double dt_s, Clock::time_point now);
  void publish(double time_s);
  void publish_cameras(double time_s);
  double quantised(double deg) const;
  List stamp_tail();

  vorbench::HeadBackend& backend_;
  HeadEmulatorOptions options_;
  std::vector<std::unique_ptr<PortServer>> ports_;
  PortServer* state_port_ = nullptr;
  PortServer* state_ext_port_ = nullptr;
  PortServer* imu_port_ = nullptr;
  PortServer* cam_left_port_ = nullptr;
  PortServer* cam_right_port_ = nullptr;

  mutable std::mutex mutex_;  // guards everything below and the backend
  std::array<std::int32_t, kHeadAxes> modes_{};
  std::array<double, kHeadAxes> position_deg_{};
  std::array<double, kHeadAxes> velocity_deg_s_{};
  std::array<double, kHeadAxes> acceleration_deg_s2_{};
  std::array<double, kHeadAxes> target_deg_{};
  // The target of the last position request, set when it is received (target_deg_ is set
  // after the command latency): [get] [don] is false from the request on.
  std::array<double, kHeadAxes> requested_deg_{};
  std::array<double, kHeadAxes> reference_acceleration_deg_s2_{};
  std::array<double, kHeadAxes> reference_speed_deg_s_{};
  std::array<double, kHeadAxes> velocity_command_deg_s_{};
  std::array<Clock::time_point, kHeadAxes> velocity_command_time_{};
  std::deque<Pending> pending_;
  Clock::time_point last_due_{};
  std::mt19937_64 rng_;
  double backend_time_s_ = 0.0;
  double last_camera_time_s_ = -1.0;
  std::int32_t stamp_sequence_ = 0;
  double stamp_time_s_ = 0.0;

  std::atomic<std::uint64_t> state_sequence_{0};
  std::atomic<bool> stopping_{false};
  std::atomic<bool> streams_paused_{false};
  std::thread control_thread_;
  bool started_ = false;
  bool has_cameras_ = false;
};

}  // namespace vorbench::robot
