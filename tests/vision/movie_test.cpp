#include "vision/movie.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "tests/vision/expect_error.h"
#include "tests/vision/synthetic_scene.h"
#include "vision/run_vision.h"

namespace vorbench::vision {
namespace {

namespace fs = std::filesystem;

const testing::SyntheticSequence& yaw_sequence() {
  static const testing::NoisePlaneScene kScene(5);
  static const testing::SyntheticSequence kSequence = [] {
    HeadMotion motion;
    motion.sines.front().peak_velocity_deg_s = 150.0;
    return testing::render_head_motion(
        kScene, testing::PinholeCamera{}, testing::head_axis(Plane::kHorizontal),
        testing::kNeckPivot, [motion](double t) { return motion.position_deg(t); },
        [](double) { return 0.0; }, 30.0, 0.5);
  }();
  return kSequence;
}

TEST(TrialSlipMeter, MeanAbsoluteSlipFollowsTheTruthAndResetsPerTrial) {
  const testing::SyntheticSequence& s = yaw_sequence();
  TrialSlipMeter meter;
  EXPECT_TRUE(std::isnan(meter.mean_abs_slip_deg_s(Plane::kHorizontal)));
  double truth_sum = 0.0;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const auto m = meter.add(s.frames[i]);
    EXPECT_EQ(m.has_value(), i > 0);
    if (i > 0) truth_sum += std::abs(s.truth[i].horizontal_deg_s);
  }
  const int n = static_cast<int>(s.frames.size()) - 1;
  EXPECT_EQ(meter.valid_measurements(), n);
  EXPECT_EQ(meter.invalid_measurements(), 0);
  EXPECT_NEAR(meter.mean_abs_slip_deg_s(Plane::kHorizontal), truth_sum / n, 1.0);
  EXPECT_LT(meter.mean_abs_slip_deg_s(Plane::kVertical), 1.0);
  meter.start_trial();
  EXPECT_EQ(meter.valid_measurements(), 0);
  // A new trial may restart the clock: its first frame is not compared with the old trial's.
  EXPECT_FALSE(meter.add(s.frames[0]).has_value());
}

TEST(FirstLastMovie, PairsTheTrialsFrameByFrameHoldingTheShorterOne) {
  const testing::SyntheticSequence& s = yaw_sequence();
  FirstLastMovie movie;
  EXPECT_TRUE(movie.frames().empty());
  EXPECT_THROW(movie.frame(0), std::logic_error);
  for (int i = 0; i < 3; ++i) movie.add_first({nullptr, &s.frames[i], nullptr, {"", 1, 0, 0, 0}});
  for (int i = 0; i < 5; ++i) movie.add_last({nullptr, &s.frames[i], nullptr, {"", 9, 0, 0, 0}});
  const std::vector<cv::Mat> frames = movie.frames();
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_EQ(frames[0].size(), movie.frame_size());
  EXPECT_EQ(movie.frame_size(), cv::Size(640, 480));
  // Below the readout box, the first trial's eye panel of frame 4 is its frame 2 (held).
  const cv::Rect eye_left(0, 400, 320, 80), eye_right(320, 400, 320, 80);
  EXPECT_EQ(cv::norm(frames[4](eye_left), frames[2](eye_left), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(frames[4](eye_right), frames[2](eye_right), cv::NORM_INF), 0.0);

  FirstLastMovie only_last;
  only_last.add_last({nullptr, &s.frames[0], nullptr, {}});
  const cv::Mat f = only_last.frame(0);
  EXPECT_EQ(cv::countNonZero(f(cv::Rect(0, 100, 320, 380)).reshape(1)), 0);  // black "no trial"
}

TEST(BatchMovie, SixRunsTileIntoOneVideoThatReadsBack) {
  std::vector<std::vector<cv::Mat>> movies(6);
  for (int k = 0; k < 6; ++k) {
    for (int i = 0; i < 10 + k; ++i)
      movies[k].emplace_back(480, 640, CV_8UC3, cv::Scalar(k * 40, i, 0));
  }
  const std::vector<cv::Mat> frames =
      compose_batch_movie(movies, {"h 1", "h 2", "h 3", "v 1", "v 2", "v 3"}, 3, {320, 240});
  ASSERT_EQ(frames.size(), 15u);
  EXPECT_EQ(frames[0].size(), cv::Size(960, 480));
  // The last tile (bottom right) of frame 14 is run 5's frame 14; run 0's is held at its frame 9.
  EXPECT_EQ(frames[14].at<cv::Vec3b>(400, 900), cv::Vec3b(200, 14, 0));
  EXPECT_EQ(frames[14].at<cv::Vec3b>(200, 300), cv::Vec3b(0, 9, 0));

  const fs::path dir = fs::temp_directory_path() / ("vorbench_movie_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "batch.mp4").string();
  EXPECT_EQ(write_video(path, frames, 30.0), "avc1");
  const VideoInfo info = read_video_info(path);
  EXPECT_EQ(info.frames, 15);
  EXPECT_EQ(info.width, 960);
  EXPECT_EQ(info.height, 480);
  testing::expect_error_mentioning<std::invalid_argument>([&] { write_video(path, {}, 30.0); },
                                                          "no frames");
  fs::remove_all(dir);
}

TEST(SlipGroundTruth, OpticalAxisMeetsATiltedPlane) {
  CameraPose pose;
  pose.world_from_camera = testing::rotation_about(Eigen::Vector3d::UnitY(), 30.0);
  const Eigen::Vector3d hit =
      optical_axis_hit(pose, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(hit.z(), 1.0, 1e-12);
  EXPECT_NEAR(hit.x(), std::tan(30.0 * M_PI / 180.0), 1e-12);
  EXPECT_THROW(optical_axis_hit(pose, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d::UnitZ()),
               std::invalid_argument);
  EXPECT_THROW(optical_axis_hit(pose, Eigen::Vector3d(0, 0, 1),
                                Eigen::Vector3d(std::cos(M_PI / 6), 0, -std::sin(M_PI / 6))),
               std::invalid_argument);
}

TEST(Movie, VideoTrialsDefaultToFirstTenTwentyFiveFiftyPercentAndLast) {
  EXPECT_EQ(default_video_trials(300), (std::vector<int>{1, 30, 75, 150, 300}));
  EXPECT_EQ(default_video_trials(20), (std::vector<int>{1, 2, 5, 10, 20}));
  // Small runs: the picks fall together and appear once each.
  EXPECT_EQ(default_video_trials(10), (std::vector<int>{1, 3, 5, 10}));
  EXPECT_EQ(default_video_trials(2), (std::vector<int>{1, 2}));
  EXPECT_EQ(default_video_trials(1), (std::vector<int>{1}));
}

TEST(Movie, VideoTrialsAsRequestedSortedOnceEachAndInRange) {
  EXPECT_EQ(select_video_trials(300, {}), default_video_trials(300));
  EXPECT_EQ(select_video_trials(300, {50, 1, 5, 5, 300}), (std::vector<int>{1, 5, 50, 300}));
  EXPECT_THROW(select_video_trials(300, {0}), std::invalid_argument);
  EXPECT_THROW(select_video_trials(300, {1, 301}), std::invalid_argument);
}

}  // namespace
}  // namespace vorbench::vision
