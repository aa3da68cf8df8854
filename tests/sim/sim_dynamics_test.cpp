// Servo behaviour of the simulated head against the commanded trajectories.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "sim/sim_backend.h"

namespace vorbench::sim {
namespace {

TEST(SimDynamics, NeckTracksTheScenarioSinusoid) {
  SimBackend backend{SimBackendOptions{}};
  struct Case {
    Plane plane;
    double peak_deg_s;
  };
  for (const Case c : {Case{Plane::kHorizontal, 150.0}, Case{Plane::kVertical, 90.0},
                       Case{Plane::kVertical, 150.0}}) {
    const HeadMotion motion = HeadMotion::sinusoid(c.plane, c.peak_deg_s, 1.0);
    HeadState s = backend.start(motion);
    const int axis = c.plane == Plane::kHorizontal ? 2 : 0;
    EXPECT_NEAR(s.neck_deg[axis], motion.position_deg(0.0), 1e-9);
    double max_error_deg = 0.0, max_other_deg = 0.0;
    for (int i = 0; i < 2000; ++i) {
      s = backend.step({}, 0.001);
      // The 150 deg/s vertical motion (23.9 deg) rests on neck_pitch's 22 deg limit.
      const double expected = c.plane == Plane::kVertical
                                  ? std::clamp(motion.position_deg(s.t_s), -30.0, 22.0)
                                  : motion.position_deg(s.t_s);
      max_error_deg = std::max(max_error_deg, std::fabs(s.neck_deg[axis] - expected));
      for (int k = 0; k < 3; ++k) {
        if (k != axis) max_other_deg = std::max(max_other_deg, std::fabs(s.neck_deg[k]));
      }
    }
    const double limit_deg = c.peak_deg_s > 100 && c.plane == Plane::kVertical ? 1.0 : 0.5;
    EXPECT_LT(max_error_deg, limit_deg) << plane_name(c.plane) << " " << c.peak_deg_s;
    EXPECT_LT(max_other_deg, 0.2) << plane_name(c.plane) << " " << c.peak_deg_s;
  }
}

TEST(SimDynamics, EyesTrackVelocityCommands) {
  SimBackend backend{SimBackendOptions{}};
  HeadState s = backend.start(HeadMotion::sinusoid(Plane::kHorizontal, 0.0, 1.0));
  // Piecewise-constant commands (deg/s): version, tilt; the integral is the expected position.
  const EyeVelocityCommand phases[] = {{50, 0}, {-80, 30}, {0, -60}, {120, 10}};
  double version_deg = 0, tilt_deg = 0;
  for (const auto& cmd : phases) {
    for (int i = 0; i < 100; ++i) {
      s = backend.step(cmd, 0.001);
      version_deg += cmd.version_deg_s * 0.001;
      tilt_deg += cmd.tilt_deg_s * 0.001;
      if (i >= 20) {  // after the servos' ~2.5 ms time constant has died out
        EXPECT_NEAR(s.eyes_vel_deg_s[1], cmd.version_deg_s,
                    0.01 * std::fabs(cmd.version_deg_s) + 0.1);
        EXPECT_NEAR(s.eyes_vel_deg_s[0], cmd.tilt_deg_s, 0.01 * std::fabs(cmd.tilt_deg_s) + 0.1);
      }
    }
    // Each velocity step costs about (time constant x step size) of position.
    EXPECT_NEAR(s.eyes_deg[1], version_deg, 0.6);
    EXPECT_NEAR(s.eyes_deg[0], tilt_deg, 0.6);
    EXPECT_NEAR(s.eyes_deg[2], 0.0, 0.05);  // vergence held
  }
}

TEST(SimDynamics, EyeJointAndVelocityLimitsHold) {
  SimBackendOptions options;
  options.eye_velocity_max_deg_s = 200.0;
  SimBackend backend{options};
  HeadState s = backend.start(HeadMotion::sinusoid(Plane::kHorizontal, 0.0, 1.0));
  double max_speed = 0, max_version = 0, min_tilt = 0;
  for (int i = 0; i < 400; ++i) {
    s = backend.step({900.0, -900.0}, 0.001);
    max_speed = std::max(max_speed, std::fabs(s.eyes_vel_deg_s[1]));
    max_version = std::max(max_version, s.eyes_deg[1]);
    min_tilt = std::min(min_tilt, s.eyes_deg[0]);
  }
  EXPECT_LT(max_speed, 200.0 * 1.01);
  EXPECT_GT(max_speed, 190.0);
  EXPECT_LT(max_version, 30.0 + 0.05);
  EXPECT_NEAR(s.eyes_deg[1], 30.0, 0.1);
  EXPECT_GT(min_tilt, -30.0 - 0.05);
  EXPECT_NEAR(s.eyes_deg[0], -30.0, 0.1);
  // Back off the limit.
  for (int i = 0; i < 50; ++i) s = backend.step({-100.0, 0.0}, 0.001);
  EXPECT_LT(s.eyes_deg[1], 30.0 - 3.0);
}

TEST(SimDynamics, StopHoldsTheNeckAndTheEyes) {
  SimBackend backend{SimBackendOptions{}};
  backend.start(HeadMotion::sinusoid(Plane::kHorizontal, 150.0, 1.0));
  HeadState s;
  for (int i = 0; i < 250; ++i) s = backend.step({-40.0, 0.0}, 0.001);
  backend.stop();
  backend.stop();
  const HeadState at_stop = s;
  for (int i = 0; i < 300; ++i) s = backend.step({100.0, 100.0}, 0.001);
  // The neck was moving at full speed: it brakes within a degree or two, then holds.
  EXPECT_NEAR(s.neck_deg[2], at_stop.neck_deg[2], 2.0);
  EXPECT_NEAR(s.neck_vel_deg_s[2], 0.0, 0.5);
  EXPECT_NEAR(s.eyes_deg[1], at_stop.eyes_deg[1], 0.3);  // commands ignored after stop
}

TEST(SimDynamics, SameInputsSameStates) {
  auto run = [] {
    SimBackend backend{SimBackendOptions{}};
    std::vector<double> trace;
    HeadState s = backend.start(HeadMotion::sinusoid(Plane::kVertical, 90.0, 1.0));
    for (int i = 0; i < 500; ++i) {
      s = backend.step({10.0 * std::sin(i * 0.01), -0.8 * s.head_velocity_deg_s(Plane::kVertical)},
                       0.002);
      trace.insert(trace.end(), {s.t_s, s.neck_deg[0], s.eyes_deg[0], s.eyes_deg[1],
                                 s.eyes_vel_deg_s[0], s.gyro_deg_s[0]});
    }
    return trace;
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

}  // namespace
}  // namespace vorbench::sim
