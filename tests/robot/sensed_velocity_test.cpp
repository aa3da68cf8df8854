// The yarp backend's sensed velocities against the emulated head with the faults of real
// set-ups: a board whose stateExt:o reports 0 deg/s while its encoders move (YARP's
// fakeMotionControl), an IMU whose gyro is a ramp (YARP's fakeIMU), a neck that does not move
// (an E-stop). The reference is the motion's own analytic velocity, which the neck follows.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "engine/kinematic_backend.h"
#include "robot/head_emulator.h"
#include "robot/name_server.h"
#include "robot/yarp_backend.h"

namespace vorbench::robot {
namespace {

struct Faults {
  bool fake_state_ext = false;
  bool fake_gyro = false;
};

HeadEmulatorOptions emulator_options(const NameServer& ns, Faults f) {
  HeadEmulatorOptions o;
  o.name_server = ns.address();
  o.encoder_resolution_deg = 0.01;
  o.command_latency_ms = 4.0;
  o.fake_state_ext = f.fake_state_ext;
  o.fake_gyro = f.fake_gyro;
  return o;
}

YarpBackendOptions backend_options(const NameServer& ns, VelocitySource source) {
  YarpBackendOptions o;
  o.server = ns.address().to_string();
  o.homing_speed_deg_s = 100.0;
  o.handle_interrupts = false;
  o.velocity_source = source;
  return o;
}

HeadMotion h30() {
  HeadMotion motion;
  motion.plane = Plane::kHorizontal;
  motion.sines.front().peak_velocity_deg_s = 30.0;
  motion.sines.front().frequency_hz = 1.0;
  return motion;
}

// RMS of (what the loop sees - the motion's velocity) over the second trial, with the eyes
// counter-rotating; the checks are those of the first two trials.
struct Measured {
  double head_error_rms_deg_s = 0;
  double gyro_error_rms_deg_s = 0;
  std::vector<VelocityCheck> checks;
};

Measured run_two_trials(YarpBackend& backend) {
  const HeadMotion motion = h30();
  backend.start(motion);
  Measured m;
  double head_sq = 0, gyro_sq = 0;
  int n = 0;
  const double dt = 0.01;
  HeadState s;
  for (int k = 0; k < 205; ++k) {
    EyeVelocityCommand c;
    c.version_deg_s = -motion.velocity_deg_s(s.t_s + dt);
    s = backend.step(c, dt);
    if (s.t_s < 1.05 || s.t_s > 2.0) continue;
    // The neck lags its command by the board's latency and one state period: compare with
    // the motion 15 ms earlier.
    const double truth = motion.velocity_deg_s(s.t_s - 0.015);
    head_sq += std::pow(s.head_velocity_deg_s(Plane::kHorizontal) - truth, 2);
    gyro_sq += std::pow(s.gyro_velocity_deg_s(Plane::kHorizontal) - truth, 2);
    ++n;
  }
  m.checks = backend.velocity_checks();
  backend.stop();
  m.head_error_rms_deg_s = std::sqrt(head_sq / n);
  m.gyro_error_rms_deg_s = std::sqrt(gyro_sq / n);
  return m;
}

// The loop steps every 2 ms, the board sends every 20 ms here: the head state carries the stamp
// of the sample that stands for the gyro, so that the loop can tell the steps with a new sample
// from the repeats (engine/sensed_motion.h). Whichever source stands for it (the IMU, or the
// encoders when the IMU and stateExt:o are faked), new stamps come at the board's period.
TEST(SensedVelocity, TheHeadStateStampsItsGyroSampleAtTheBoardsPeriod) {
  for (const Faults faults : {Faults{}, Faults{.fake_state_ext = true, .fake_gyro = true}}) {
    NameServer ns("127.0.0.1", 0);
    KinematicBackend head;
    HeadEmulatorOptions eo = emulator_options(ns, faults);
    eo.control_rate_hz = 50.0;
    HeadEmulator emulator(head, eo);
    emulator.start();
    YarpBackend backend(backend_options(ns, VelocitySource::kAuto));
    const HeadMotion motion = h30();
    backend.start(motion);
    double last = -1, first_new = -1, newest = -1;
    int steps = 0, fresh = 0;
    HeadState s;
    for (int k = 0; k < 1000; ++k) {
      EyeVelocityCommand c;
      c.version_deg_s = -motion.velocity_deg_s(s.t_s + 0.002);
      s = backend.step(c, 0.002);
      if (s.t_s < 1.0) continue;  // after the first trial's check has chosen the sources
      ++steps;
      if (s.gyro_sample_t_s != last) {
        if (last >= 0) {
          ++fresh;
          if (first_new < 0) first_new = last;
          newest = s.gyro_sample_t_s;
        }
        last = s.gyro_sample_t_s;
      }
    }
    backend.stop();
    ASSERT_GT(fresh, 10) << "fake faults: " << faults.fake_state_ext;
    // 1 s of 2 ms steps: about 500 steps and 50 new samples, 20 ms apart by their stamps.
    EXPECT_NEAR((newest - first_new) / fresh, 0.020, 0.002) << faults.fake_state_ext;
    EXPECT_LT(fresh, steps / 5) << faults.fake_state_ext;
  }
}

TEST(SensedVelocity, AHealthyBoardsStateExtAndGyroAgreeAndAreUsed) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulator emulator(head, emulator_options(ns, {}));
  emulator.start();
  YarpBackend backend(backend_options(ns, VelocitySource::kAuto));
  const Measured m = run_two_trials(backend);
  ASSERT_GE(m.checks.size(), 2u);
  for (const VelocityCheck& c : m.checks) {
    EXPECT_TRUE(c.state_ext_ok) << c.note;
    EXPECT_TRUE(c.gyro_ok) << c.note;
    EXPECT_TRUE(c.followed) << c.note;
    EXPECT_NEAR(c.encoder_rms_deg_s, 30.0 / std::sqrt(2.0), 2.0);
    EXPECT_NEAR(c.measured_amplitude_deg, 30.0 / (2 * M_PI), 0.3);
  }
  // 30 deg/s peak: a few deg/s of lag, quantisation and scheduling on a loaded machine, not
  // the 21 deg/s RMS of a still head.
  EXPECT_LT(m.head_error_rms_deg_s, 8.0);
  EXPECT_LT(m.gyro_error_rms_deg_s, 8.0);
}

TEST(SensedVelocity, AFakeBoardsZeroStateExtIsRejectedAndTheEncodersMeasureTheHead) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulator emulator(head, emulator_options(ns, {.fake_state_ext = true}));
  emulator.start();
  YarpBackend backend(backend_options(ns, VelocitySource::kAuto));
  const Measured m = run_two_trials(backend);
  ASSERT_GE(m.checks.size(), 2u);
  EXPECT_FALSE(m.checks[0].state_ext_ok);
  EXPECT_NEAR(m.checks[0].state_ext_rms_deg_s, 0.0, 1e-9);
  EXPECT_NE(m.checks[0].note.find("stateExt:o is constant while the encoders move"),
            std::string::npos)
      << m.checks[0].note;
  EXPECT_TRUE(m.checks[0].gyro_ok);
  EXPECT_LT(m.head_error_rms_deg_s, 8.0);  // not 21 deg/s: the head is seen moving
}

TEST(SensedVelocity, AFakeGyroIsRejectedAndTheEncodersStandIn) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulator emulator(head, emulator_options(ns, {.fake_state_ext = true, .fake_gyro = true}));
  emulator.start();
  YarpBackend backend(backend_options(ns, VelocitySource::kAuto));
  const Measured m = run_two_trials(backend);
  ASSERT_GE(m.checks.size(), 2u);
  EXPECT_FALSE(m.checks[0].gyro_ok);
  EXPECT_GT(m.checks[0].gyro_error_rms_deg_s, 50.0);
  EXPECT_LT(m.gyro_error_rms_deg_s, 8.0);  // the loop's gyro input is the encoders' derivative
  EXPECT_LT(m.head_error_rms_deg_s, 8.0);
}

TEST(SensedVelocity, AChosenSourceThatDisagreesStopsTheRunWithTheFix) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulator emulator(head, emulator_options(ns, {.fake_state_ext = true}));
  emulator.start();
  YarpBackend backend(backend_options(ns, VelocitySource::kStateExt));
  try {
    run_two_trials(backend);
    FAIL() << "a stateExt:o of zeros was used without complaint";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--velocity-source stateext"), std::string::npos) << what;
    EXPECT_NE(what.find("Fix: --velocity-source auto"), std::string::npos) << what;
    EXPECT_NE(what.find("joints were stopped"), std::string::npos) << what;
  }
  // Stopped: the control modes found at connection (position) are back.
  for (std::int32_t mode : emulator.control_modes()) EXPECT_EQ(mode, kModePosition);
}

TEST(SensedVelocity, AHeadThatDoesNotFollowStopsTheRunNamingWhatWasMeasured) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulator emulator(head, emulator_options(ns, {}));
  emulator.start();
  YarpBackend backend(backend_options(ns, VelocitySource::kAuto));
  const HeadMotion motion = h30();
  backend.start(motion);
  emulator.freeze_neck(true);  // the E-stop, pressed after homing
  const auto q0 = emulator.joint_positions();
  try {
    for (int k = 0; k < 300; ++k) backend.step({}, 0.01);
    FAIL() << "a still neck went unnoticed";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    std::printf("%s\n", what.c_str());  // the message docs/robot.md shows
    EXPECT_NE(what.find("the head did not follow the motion in trial 1"), std::string::npos)
        << what;
    EXPECT_NE(what.find("neck_yaw swung 0.00 deg"), std::string::npos) << what;
    EXPECT_NE(what.find("asks 4.7"), std::string::npos) << what;
  }
  EXPECT_NEAR(emulator.joint_positions()[kNeckYaw], q0[kNeckYaw], 1e-9);
  for (std::int32_t mode : emulator.control_modes()) EXPECT_EQ(mode, kModePosition);
}

}  // namespace
}  // namespace vorbench::robot
