#include "engine/kinematic_backend.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace vorbench {
namespace {

TEST(KinematicBackend, NeckFollowsTheSinusoidAndEyesIntegrateCommands) {
  KinematicBackend head;
  HeadMotion motion = HeadMotion::sinusoid(Plane::kHorizontal, 150.0, 1.0);
  HeadState s = head.start(motion);
  EXPECT_NEAR(s.neck_deg[2], -150.0 / (2 * std::numbers::pi), 1e-12);
  const double dt = 0.002;
  for (int k = 0; k < 125; ++k) s = head.step({10.0, -5.0}, dt);
  // 0.25 s: head at the centre with peak velocity; eyes 2.5 deg on from their counter-rotated
  // start (+23.9 deg) and -1.25 deg.
  EXPECT_NEAR(s.t_s, 0.25, 1e-12);
  EXPECT_NEAR(s.head_velocity_deg_s(Plane::kHorizontal), 150.0, 1e-9);
  EXPECT_NEAR(s.neck_deg[2], 0.0, 1e-9);
  EXPECT_NEAR(s.eye_position_deg(Plane::kHorizontal), 150.0 / (2 * std::numbers::pi) + 2.5, 1e-9);
  EXPECT_NEAR(s.eye_position_deg(Plane::kVertical), -1.25, 1e-9);
  EXPECT_NEAR(s.eye_velocity_deg_s(Plane::kHorizontal), 10.0, 1e-9);
}

TEST(KinematicBackend, EyesStopAtTheirJointLimits) {
  KinematicBackend head;
  head.start(HeadMotion::sinusoid(Plane::kVertical, 30.0, 1.0));
  HeadState s;
  for (int k = 0; k < 100; ++k) s = head.step({0.0, 500.0}, 0.002);
  EXPECT_DOUBLE_EQ(s.eye_position_deg(Plane::kVertical), 30.0);
  EXPECT_DOUBLE_EQ(s.eye_position_deg(Plane::kHorizontal), 0.0);
  EXPECT_DOUBLE_EQ(s.eye_velocity_deg_s(Plane::kVertical), 0.0);
}

}  // namespace
}  // namespace vorbench
