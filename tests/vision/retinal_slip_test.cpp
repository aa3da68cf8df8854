// Retinal slip against independent ground truth: frames ray-cast from a noise-textured plane at
// 1 m through an exact pinhole camera (320x240, fovy 50, 30 fps) whose motion is known exactly.
#include "vision/retinal_slip.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <tuple>

#include "tests/vision/expect_error.h"
#include "tests/vision/synthetic_scene.h"
#include "vision/flow_check.h"

namespace vorbench::vision {
namespace {

using testing::NoisePlaneScene;
using testing::PinholeCamera;
using testing::SyntheticSequence;

constexpr double kFps = 30.0;
constexpr std::uint64_t kSceneSeed = 20140605;
const NoisePlaneScene& scene() {
  static const NoisePlaneScene kScene(kSceneSeed);
  return kScene;
}

enum class Eyes { kFixedToHead, kCounterRotating };

// Head turning with engine's 1 Hz sinusoid for one period; rendered once per case and cached.
const SyntheticSequence& head_sequence(Plane plane, double peak_deg_s, bool neck_pivot, Eyes eyes) {
  static std::map<std::tuple<Plane, double, bool, Eyes>, SyntheticSequence> cache;
  const auto key = std::make_tuple(plane, peak_deg_s, neck_pivot, eyes);
  auto it = cache.find(key);
  if (it == cache.end()) {
    HeadMotion motion;
    motion.plane = plane;
    motion.sines.front().peak_velocity_deg_s = peak_deg_s;
    auto head = [motion](double t) { return motion.position_deg(t); };
    auto eye = [motion, eyes](double t) {
      return eyes == Eyes::kCounterRotating ? -motion.position_deg(t) : 0.0;
    };
    it = cache
             .emplace(key, testing::render_head_motion(
                               scene(), PinholeCamera{}, testing::head_axis(plane),
                               neck_pivot ? testing::kNeckPivot : Eigen::Vector3d::Zero(), head,
                               eye, kFps, 1.0))
             .first;
  }
  return it->second;
}

struct Measured {
  std::vector<double> truth, measured, cross;
  int invalid = 0;
};

Measured measure_sequence(FlowMethod method, Plane plane, const SyntheticSequence& s) {
  SlipOptions options;
  options.method = method;
  RetinalSlipEstimator estimator(options);
  Measured out;
  for (std::size_t i = 1; i < s.frames.size(); ++i) {
    const SlipMeasurement m = estimator.measure(s.frames[i - 1], s.frames[i]);
    if (!m.valid()) {
      ++out.invalid;
      continue;
    }
    const bool horizontal = plane == Plane::kHorizontal;
    out.truth.push_back(horizontal ? s.truth[i].horizontal_deg_s : s.truth[i].vertical_deg_s);
    out.measured.push_back(m.slip_deg_s(plane));
    out.cross.push_back(horizontal ? m.vertical_deg_s : m.horizontal_deg_s);
  }
  return out;
}

// The accuracy the issue asks of the default method; on this scene every method reaches it.
constexpr double kSlopeTolerance = 0.05;
constexpr double kRmsToleranceDegS = 3.0;

class SlipAccuracy : public ::testing::TestWithParam<std::tuple<FlowMethod, Plane, double, bool>> {
};

TEST_P(SlipAccuracy, MatchesGroundTruthSlopeAndRms) {
  const auto [method, plane, peak, neck_pivot] = GetParam();
  const SyntheticSequence& s = head_sequence(plane, peak, neck_pivot, Eyes::kFixedToHead);
  const Measured m = measure_sequence(method, plane, s);
  EXPECT_EQ(m.invalid, 0);
  const LinearFit fit = fit_against_truth(m.truth, m.measured);
  double cross_sq = 0.0;
  for (double c : m.cross) cross_sq += c * c;
  const double cross_rms = std::sqrt(cross_sq / m.cross.size());
  std::printf("%-9s %-10s %5.0f deg/s pivot=%d: slope %.4f rms %.3f cross_rms %.3f deg/s\n",
              flow_method_name(method), plane_name(plane), peak, neck_pivot ? 1 : 0, fit.slope,
              fit.rms_error, cross_rms);
  EXPECT_NEAR(fit.slope, 1.0, kSlopeTolerance);
  EXPECT_LE(fit.rms_error, kRmsToleranceDegS);
  // A turn in one plane must not read as slip in the other (the truth there is ~0 for yaw; a
  // pitch about the offset pivot has none either).
  EXPECT_LE(cross_rms, kRmsToleranceDegS);
}

INSTANTIATE_TEST_SUITE_P(AllMethods, SlipAccuracy,
                         ::testing::Combine(::testing::ValuesIn(all_flow_methods()),
                                            ::testing::Values(Plane::kHorizontal, Plane::kVertical),
                                            ::testing::Values(30.0, 90.0, 150.0),
                                            ::testing::Bool()),
                         [](const auto& info) {
                           return std::string(flow_method_name(std::get<0>(info.param))) + "_" +
                                  plane_name(std::get<1>(info.param)) + "_" +
                                  std::to_string(static_cast<int>(std::get<2>(info.param))) +
                                  (std::get<3>(info.param) ? "_neck_pivot" : "_pure_rotation");
                         });

// Eyes counter-rotating exactly: the orientation stays fixed and only the eye's translation on
// the neck arc moves the image. The residual slip must stay within that translational slip (the
// truth) + 2 deg/s, and the translational slip itself must be there (~5% of head speed).
class CounterRotation : public ::testing::TestWithParam<std::tuple<FlowMethod, Plane>> {};

TEST_P(CounterRotation, ResidualSlipIsTheTranslationalSlip) {
  const auto [method, plane] = GetParam();
  const SyntheticSequence& s = head_sequence(plane, 150.0, true, Eyes::kCounterRotating);
  const Measured m = measure_sequence(method, plane, s);
  ASSERT_EQ(m.invalid, 0);
  double peak_truth = 0.0, peak_residual = 0.0;
  for (std::size_t i = 0; i < m.truth.size(); ++i) {
    EXPECT_LE(std::abs(m.measured[i]), std::abs(m.truth[i]) + 2.0) << "sample " << i;
    peak_truth = std::max(peak_truth, std::abs(m.truth[i]));
    peak_residual = std::max(peak_residual, std::abs(m.measured[i]));
  }
  std::printf(
      "%-9s %-10s counter-rotating at 150 deg/s: peak translational slip %.2f, peak "
      "measured %.2f deg/s\n",
      flow_method_name(method), plane_name(plane), peak_truth, peak_residual);
  // 150 deg/s turns the eye 0.051 m in front of the yaw axis at ~0.13 m/s: ~7.6 deg/s at 1 m.
  EXPECT_GT(peak_truth, 4.0);
  EXPECT_LT(peak_truth, 15.0);
  // And the measurement follows it, not just stays below it.
  EXPECT_NEAR(peak_residual, peak_truth, 2.0);
}

INSTANTIATE_TEST_SUITE_P(AllMethods, CounterRotation,
                         ::testing::Combine(::testing::ValuesIn(all_flow_methods()),
                                            ::testing::Values(Plane::kHorizontal,
                                                              Plane::kVertical)),
                         [](const auto& info) {
                           return std::string(flow_method_name(std::get<0>(info.param))) + "_" +
                                  plane_name(std::get<1>(info.param));
                         });

CameraFrame still_frame(double t_s) {
  static const CameraFrame kFrame =
      scene().render(PinholeCamera{}, CameraPose{}, 0.0);  // camera at rest
  CameraFrame f = kFrame;
  f.t_s = t_s;
  return f;
}

TEST(RetinalSlip, StreamingPushMatchesPairwiseMeasure) {
  const SyntheticSequence& s = head_sequence(Plane::kHorizontal, 90.0, true, Eyes::kFixedToHead);
  RetinalSlipEstimator pairwise, streaming;
  EXPECT_FALSE(streaming.push(s.frames[0]).has_value());
  for (std::size_t i = 1; i < 6; ++i) {
    const SlipMeasurement a = pairwise.measure(s.frames[i - 1], s.frames[i]);
    const std::optional<SlipMeasurement> b = streaming.push(s.frames[i]);
    ASSERT_TRUE(b.has_value());
    EXPECT_DOUBLE_EQ(a.horizontal_deg_s, b->horizontal_deg_s);
    EXPECT_DOUBLE_EQ(a.vertical_deg_s, b->vertical_deg_s);
    EXPECT_EQ(a.flow.size(), b->flow.size());
    EXPECT_NEAR(b->dt_s, 1.0 / kFps, 1e-12);
  }
  streaming.reset();
  EXPECT_FALSE(streaming.push(s.frames[3]).has_value());
}

TEST(RetinalSlip, FlowVectorsForDrawingLieInTheCentralRegionAndMoveWithTheScene) {
  const SyntheticSequence& s = head_sequence(Plane::kHorizontal, 150.0, false, Eyes::kFixedToHead);
  for (FlowMethod method : all_flow_methods()) {
    SlipOptions options;
    options.method = method;
    RetinalSlipEstimator estimator(options);
    const std::size_t i = 8;  // near peak speed (t = 0.27 s), turning right: scene flows left
    const SlipMeasurement m = estimator.measure(s.frames[i - 1], s.frames[i]);
    ASSERT_GT(m.flow.size(), 50u) << flow_method_name(method);
    int leftward = 0;
    for (const FlowVector& v : m.flow) {
      EXPECT_GE(v.x_px, 0.1 * 320 - 1);
      EXPECT_LE(v.x_px, 0.9 * 320 + 1);
      EXPECT_GE(v.y_px, 0.1 * 240 - 1);
      EXPECT_LE(v.y_px, 0.9 * 240 + 1);
      leftward += v.dx_px < -10.0f ? 1 : 0;
    }
    EXPECT_GT(leftward, static_cast<int>(0.9 * m.flow.size())) << flow_method_name(method);
  }
}

TEST(RetinalSlip, StillCameraReadsZero) {
  for (FlowMethod method : all_flow_methods()) {
    SlipOptions options;
    options.method = method;
    RetinalSlipEstimator estimator(options);
    const SlipMeasurement m = estimator.measure(still_frame(0.0), still_frame(1.0 / kFps));
    ASSERT_TRUE(m.valid());
    EXPECT_NEAR(m.horizontal_deg_s, 0.0, 0.05);
    EXPECT_NEAR(m.vertical_deg_s, 0.0, 0.05);
  }
}

TEST(RetinalSlip, TexturelessImageGivesNoMeasurementNotANumber) {
  CameraFrame blank = still_frame(0.0);
  std::fill(blank.rgb.begin(), blank.rgb.end(), 100);
  CameraFrame later = blank;
  later.t_s = 1.0 / kFps;
  RetinalSlipEstimator estimator;  // LK: no features on a uniform image
  const SlipMeasurement m = estimator.measure(blank, later);
  EXPECT_FALSE(m.valid());
  EXPECT_TRUE(std::isnan(m.horizontal_deg_s));
  EXPECT_TRUE(std::isnan(m.vertical_deg_s));
}

// Confidence: near 1 where the image offers texture and the vectors agree (the ray-cast noise
// plane turning at 90 deg/s), 0 on a uniform image, where LK finds nothing and the dense methods
// return a valid but blind zero.
TEST(RetinalSlip, ConfidenceIsHighOnTextureAndZeroOnAUniformImage) {
  const SyntheticSequence& s = head_sequence(Plane::kHorizontal, 90.0, false, Eyes::kFixedToHead);
  CameraFrame blank = still_frame(0.0);
  std::fill(blank.rgb.begin(), blank.rgb.end(), 100);
  CameraFrame blank_later = blank;
  blank_later.t_s = 1.0 / kFps;
  for (FlowMethod method : all_flow_methods()) {
    SlipOptions options;
    options.method = method;
    RetinalSlipEstimator estimator(options);
    for (std::size_t i : {3u, 8u, 14u}) {
      const SlipMeasurement m = estimator.measure(s.frames[i - 1], s.frames[i]);
      ASSERT_TRUE(m.valid()) << flow_method_name(method);
      EXPECT_GT(m.confidence, 0.85) << flow_method_name(method) << " frame " << i;
      EXPECT_LE(m.confidence, 1.0);
      EXPECT_DOUBLE_EQ(m.texture_fraction, 1.0) << flow_method_name(method);
      EXPECT_GT(m.agreement, 0.9) << flow_method_name(method);
    }
    const SlipMeasurement still = estimator.measure(still_frame(0.0), still_frame(1.0 / kFps));
    EXPECT_GT(still.confidence, 0.85) << flow_method_name(method) << ": at rest";
    const SlipMeasurement blind = estimator.measure(blank, blank_later);
    EXPECT_EQ(blind.confidence, 0.0) << flow_method_name(method);
    EXPECT_EQ(blind.texture_fraction, 0.0) << flow_method_name(method);
  }
}

// A dense flow that reads zero on a moving image explains none of the frame difference: the
// frames of a fast turn far apart in time, handed over as consecutive ones.
TEST(RetinalSlip, ConfidenceFallsWhenTheFramesDoNotMatchTheirFlow) {
  const SyntheticSequence& s = head_sequence(Plane::kHorizontal, 150.0, false, Eyes::kFixedToHead);
  for (FlowMethod method : all_flow_methods()) {
    SlipOptions options;
    options.method = method;
    RetinalSlipEstimator estimator(options);
    // Frames half a period apart of a 150 deg/s turn: a jump of tens of degrees, past what any
    // method tracks (LK keeps few forward-backward agreed vectors, the dense ones explain little).
    CameraFrame later = s.frames[15];
    later.t_s = s.frames[1].t_s + 1.0 / kFps;
    const SlipMeasurement m = estimator.measure(s.frames[1], later);
    EXPECT_LT(m.confidence, 0.5) << flow_method_name(method);
  }
}

TEST(RetinalSlip, TexturedFractionFollowsTheTexturedPartOfTheImage) {
  CameraFrame f = still_frame(0.0);
  // Uniform right half: the central 80 % region spans x 32..287, the texture ends at x 160.
  for (int y = 0; y < f.height; ++y)
    for (int x = f.width / 2; x < f.width; ++x)
      for (int c = 0; c < 3; ++c) f.rgb[(static_cast<std::size_t>(y) * f.width + x) * 3 + c] = 90;
  EXPECT_NEAR(textured_fraction(f, 0.8, 4, 2.0), (160.0 - 32.0) / 256.0, 4.0 / 256.0);
  EXPECT_GT(textured_fraction(still_frame(0.0), 0.8, 4, 2.0), 0.99);
  EXPECT_THROW(textured_fraction(f, 0.0, 4, 2.0), std::invalid_argument);
}

TEST(RetinalSlip, RejectsBadFramesWithClearErrors) {
  RetinalSlipEstimator estimator;
  const CameraFrame a = still_frame(0.0);
  const CameraFrame b = still_frame(0.1);
  testing::expect_error_mentioning<std::invalid_argument>(
      [&] { estimator.measure(CameraFrame{}, b); }, "is empty");
  CameraFrame short_buffer = b;
  short_buffer.rgb.resize(100);
  testing::expect_error_mentioning<std::invalid_argument>(
      [&] { estimator.measure(a, short_buffer); }, "tightly packed RGB");
  CameraFrame no_focal = b;
  no_focal.fx_px = 0.0;
  testing::expect_error_mentioning<std::invalid_argument>([&] { estimator.measure(a, no_focal); },
                                                          "focal lengths");
  const CameraFrame small = scene().render(PinholeCamera{160, 120, 50.0}, CameraPose{}, 0.1);
  testing::expect_error_mentioning<std::invalid_argument>([&] { estimator.measure(a, small); },
                                                          "differ in size");
  testing::expect_error_mentioning<std::invalid_argument>([&] { estimator.measure(b, a); },
                                                          "do not increase");
  testing::expect_error_mentioning<std::invalid_argument>([&] { estimator.measure(a, a); },
                                                          "do not increase");
  RetinalSlipEstimator streaming;
  streaming.push(b);
  testing::expect_error_mentioning<std::invalid_argument>([&] { streaming.push(a); },
                                                          "do not increase");
  testing::expect_error_mentioning<std::invalid_argument>([&] { streaming.push(small); },
                                                          "differ in size");
  testing::expect_error_mentioning<std::invalid_argument>([] { parse_flow_method("sift"); },
                                                          "lk (default), dis, farneback");
  SlipOptions bad;
  bad.central_fraction = 0.0;
  testing::expect_error_mentioning<std::invalid_argument>([&] { RetinalSlipEstimator{bad}; },
                                                          "central_fraction");
}

TEST(RetinalSlip, MethodNamesRoundTrip) {
  for (FlowMethod m : all_flow_methods()) EXPECT_EQ(parse_flow_method(flow_method_name(m)), m);
  EXPECT_EQ(all_flow_methods().front(), FlowMethod::kLucasKanade);
}

}  // namespace
}  // namespace vorbench::vision
