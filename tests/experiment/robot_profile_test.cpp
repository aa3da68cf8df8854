// robots/icub.yaml against the iCub head facts the rest of the project uses (the joint table of
// docs/model.md, the head IMU frame derived from the neck's DH chain), and the scenarios checked
// against it.
#include "experiment/robot_profile.h"

#include <gtest/gtest.h>

#include "common/param_registry.h"
#include "experiment/scenario.h"

namespace vorbench::experiment {
namespace {

const std::string kSource = VORBENCH_SOURCE_DIR;

TEST(RobotProfile, TheIcubProfileHoldsTheHeadsJointsImuAndCameras) {
  const RobotProfile p = load_robot_profile(kSource + "/robots/icub.yaml");
  EXPECT_EQ(p.prefix, "/icub");
  EXPECT_EQ(p.control_period_ms, 10);
  // The real robot's ranges (icub-main's head board), in board order.
  const double limits[6][2] = {{-30, 22}, {-20, 20}, {-45, 45}, {-30, 30}, {-30, 30}, {0, 45}};
  for (int j = 0; j < 6; ++j) {
    EXPECT_EQ(p.joints[j].name, kProfileJointNames[j]);
    EXPECT_EQ(p.joints[j].min_deg, limits[j][0]) << j;
    EXPECT_EQ(p.joints[j].max_deg, limits[j][1]) << j;
  }
  // The legacy head IMU: gyro x = -roll, y = pitch, z = yaw.
  EXPECT_EQ(p.gyro_axis, (std::array<int, 3>{1, 0, 2}));
  EXPECT_EQ(p.gyro_sign, (std::array<double, 3>{1, -1, 1}));
  EXPECT_EQ(p.camera_width_px, 320);
  EXPECT_EQ(p.camera_fov_y_deg, 50);
}

TEST(RobotProfile, EveryShippedScenarioFitsTheIcubAndAFasterOneIsRefused) {
  const RobotProfile p = load_robot_profile(kSource + "/robots/icub.yaml");
  for (const char* name : {"h30", "h90", "h150", "v30", "v60", "v90"}) {
    const vorbench::ParamRegistry no_overrides;  // the shipped scenarios override nothing
    const Scenario sc = load_scenario(name, kSource + "/scenarios", no_overrides);
    EXPECT_NO_THROW(check_motion_against_profile(p, sc.motion(), name)) << name;
  }
  // 160 deg/s at 1 Hz: 25.5 deg of amplitude fits neck_yaw, the velocity does not fit the cap.
  const HeadMotion fast = HeadMotion::sinusoid(Plane::kHorizontal, 160.0, 1.0);
  try {
    check_motion_against_profile(p, fast, "fast");
    FAIL() << "160 deg/s accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("safety.neck_peak_velocity_deg_s"), std::string::npos);
  }
  // 90 deg/s vertical at 0.5 Hz: 28.6 deg, past neck_pitch's 22 - 1 deg.
  const HeadMotion wide = HeadMotion::sinusoid(Plane::kVertical, 90.0, 0.5);
  try {
    check_motion_against_profile(p, wide, "wide");
    FAIL() << "28.6 deg of neck pitch accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("joints[0].limits_deg"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vorbench::experiment
