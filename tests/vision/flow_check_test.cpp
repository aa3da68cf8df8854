// The flow check fed by the exact ray-cast scene instead of the simulator.
#include "vision/flow_check.h"

#include <gtest/gtest.h>

#include <sstream>

#include "engine/kinematic_backend.h"
#include "tests/vision/expect_error.h"
#include "tests/vision/ray_cast_head.h"
#include "tests/vision/synthetic_scene.h"

namespace vorbench::vision {
namespace {

TEST(FlowCheck, SweepReportsEveryMethodAndSpeedAndEndsWithTheSlopeMin) {
  const testing::NoisePlaneScene scene(11);
  FlowCheckOptions options;
  options.peak_velocities_deg_s = {30.0, 150.0};
  options.planes = {Plane::kHorizontal};  // both planes: SlipAccuracy in retinal_slip_test
  int source_calls = 0;
  const FlowCheckSource counted = [&](const FlowCheckCase& c) {
    ++source_calls;
    EXPECT_EQ(c.width, 320);
    EXPECT_EQ(c.height, 240);
    EXPECT_DOUBLE_EQ(c.fps, 30.0);
    return testing::flow_check_source(scene, testing::kNeckPivot)(c);
  };
  const FlowCheckReport report = run_flow_check(counted, options);
  EXPECT_EQ(source_calls, 2);  // frames rendered once per case, shared by the methods
  ASSERT_EQ(report.rows.size(), 2u * all_flow_methods().size());
  double lk_min = 10.0;
  for (const FlowCheckRow& row : report.rows) {
    EXPECT_NEAR(row.fit.slope, 1.0, 0.05)
        << flow_method_name(row.method) << " " << plane_name(row.plane) << " "
        << row.peak_velocity_deg_s;
    EXPECT_LE(row.fit.rms_error, 3.0);
    EXPECT_EQ(row.fit.samples, 30u);
    EXPECT_EQ(row.invalid_frames, 0);
    EXPECT_GT(row.ms_per_frame, 0.0);
    if (row.method == FlowMethod::kLucasKanade) lk_min = std::min(lk_min, row.fit.slope);
  }
  EXPECT_DOUBLE_EQ(report.slope_min(FlowMethod::kLucasKanade), lk_min);

  std::ostringstream printed;
  print_flow_check(report, options, printed);
  const std::string text = printed.str();
  const std::string last_line = text.substr(text.rfind('\n', text.size() - 2) + 1);
  ASSERT_EQ(last_line.rfind("flow_slope_min: ", 0), 0u) << text;
  EXPECT_NEAR(std::stod(last_line.substr(16)), lk_min, 0.0005);
  EXPECT_NE(text.find("flow_slope_min_farneback: "), std::string::npos);
  EXPECT_NE(text.find("ms_per_frame"), std::string::npos);
}

TEST(FlowCheck, ShortOrFailingSourcesAreReported) {
  FlowCheckOptions options;
  options.peak_velocities_deg_s = {30.0};
  options.planes = {Plane::kVertical};
  testing::expect_error_mentioning<std::runtime_error>(
      [&] {
        run_flow_check([](const FlowCheckCase&) { return std::vector<FlowCheckFrame>(2); },
                       options);
      },
      "returned 2 frames for the vertical case");
  testing::expect_error_mentioning<std::runtime_error>(
      [&] {
        run_flow_check(
            [](const FlowCheckCase&) -> std::vector<FlowCheckFrame> {
              throw std::runtime_error("camera unavailable");
            },
            options);
      },
      "camera unavailable");
}

TEST(FlowCheck, HeadBackendSourceTakesTruthFromTheCameraPose) {
  const testing::NoisePlaneScene scene(13);
  testing::RayCastHead head(scene);
  const FlowCheckSource source = head_backend_flow_source(
      head, Camera::kLeftEye, [&head] { return head.pose(); }, 1.0 / 30.0,
      Eigen::Vector3d(0, 0, scene.distance_m()), Eigen::Vector3d::UnitZ());
  FlowCheckCase c;
  c.motion.plane = Plane::kVertical;
  c.motion.sines.front().peak_velocity_deg_s = 150.0;
  const std::vector<FlowCheckFrame> frames = source(c);
  ASSERT_EQ(frames.size(), 31u);
  // The same motion rendered directly: same truth (rotation plus the eye's translation).
  const std::vector<FlowCheckFrame> reference =
      testing::flow_check_source(scene, testing::kNeckPivot)(c);
  ASSERT_EQ(reference.size(), frames.size());
  for (std::size_t i = 1; i < frames.size(); ++i) {
    EXPECT_NEAR(frames[i].truth.vertical_deg_s, reference[i].truth.vertical_deg_s, 1e-9);
    EXPECT_NEAR(frames[i].truth.horizontal_deg_s, reference[i].truth.horizontal_deg_s, 1e-9);
    EXPECT_NEAR(frames[i].frame.t_s, i / 30.0, 1e-12);
    EXPECT_EQ(frames[i].frame.rgb, reference[i].frame.rgb);
  }
  FlowCheckOptions options;
  options.peak_velocities_deg_s = {150.0};
  options.planes = {Plane::kVertical};
  options.methods = {FlowMethod::kLucasKanade};
  const FlowCheckReport report = run_flow_check(source, options);
  ASSERT_EQ(report.rows.size(), 1u);
  EXPECT_NEAR(report.rows[0].fit.slope, 1.0, 0.05);
  EXPECT_LE(report.rows[0].fit.rms_error, 3.0);
  // Same sense as the encoders, a few percent more for the eye's translation (0.092 m above the
  // pitch axis, target at 1 m: ~9%).
  EXPECT_GT(report.rows[0].truth_per_encoder_slip, 1.0);
  EXPECT_LT(report.rows[0].truth_per_encoder_slip, 1.15);
}

TEST(FlowCheck, HeadBackendSourceNeedsACameraOfTheCaseSize) {
  KinematicBackend no_cameras;
  const FlowCheckSource source = head_backend_flow_source(
      no_cameras, Camera::kLeftEye, [] { return CameraPose{}; }, 1.0 / 30.0,
      Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::UnitZ());
  testing::expect_error_mentioning<std::runtime_error>([&] { source(FlowCheckCase{}); },
                                                       "has no such camera");
  const testing::NoisePlaneScene scene(13);
  testing::RayCastHead head(scene);
  FlowCheckCase big;
  big.width = 640;
  big.height = 480;
  testing::expect_error_mentioning<std::runtime_error>(
      [&] {
        head_backend_flow_source(
            head, Camera::kLeftEye, [&head] { return head.pose(); }, 1.0 / 30.0,
            Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::UnitZ())(big);
      },
      "renders 320x240, the check asked for 640x480");
}

}  // namespace
}  // namespace vorbench::vision
