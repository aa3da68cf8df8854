// Video composition and writing: layouts checked pixel by pixel against their inputs, and a
// written video decoded again with OpenCV/FFmpeg.
#include "vision/video.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include "tests/vision/expect_error.h"
#include "tests/vision/synthetic_scene.h"
#include "vision/video_codec.h"

namespace vorbench::vision {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test under the system temp dir, removed afterwards.
class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("vorbench_video_test_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

CameraFrame solid_frame(int width, int height, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  CameraFrame f;
  f.width = width;
  f.height = height;
  f.fx_px = f.fy_px = 257.0;
  f.cx_px = 0.5 * (width - 1);
  f.cy_px = 0.5 * (height - 1);
  f.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  for (std::size_t i = 0; i < f.rgb.size(); i += 3) {
    f.rgb[i] = r;
    f.rgb[i + 1] = g;
    f.rgb[i + 2] = b;
  }
  return f;
}

int count_green(const cv::Mat& bgr) {
  int n = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      n += (p[1] > 150 && p[0] < 100 && p[2] < 100) ? 1 : 0;
    }
  }
  return n;
}

TEST(Video, ToBgrSwapsChannels) {
  const cv::Mat bgr = to_bgr(solid_frame(4, 2, 10, 20, 30));
  ASSERT_EQ(bgr.size(), cv::Size(4, 2));
  EXPECT_EQ(bgr.at<cv::Vec3b>(1, 3), cv::Vec3b(30, 20, 10));
  EXPECT_THROW(to_bgr(CameraFrame{}), std::invalid_argument);
}

TEST(Video, FirstLastLayoutPutsEachImageInItsQuadrant) {
  // Distinct colours per source (red/blue third-person, dark grey eyes) and a scene camera of a
  // different size than the panel, which must be resized into it.
  const CameraFrame scene_first = solid_frame(640, 480, 200, 0, 0);
  const CameraFrame scene_last = solid_frame(640, 480, 0, 0, 200);
  const CameraFrame eye = solid_frame(320, 240, 40, 40, 40);
  const std::vector<FlowVector> flow = {{100, 100, 20, 0}, {200, 150, -15, 5}};
  TrialView first{&scene_first, &eye, &flow, {"first trial", 1, 150.0, -3.0, 147.0}};
  TrialView last{&scene_last, &eye, nullptr, {"last trial", 300, 150.0, -149.0, 1.0}};
  const cv::Mat frame = compose_first_last(first, last);
  ASSERT_EQ(frame.size(), cv::Size(640, 480));
  ASSERT_EQ(frame.type(), CV_8UC3);
  // Sample away from the readout box (top-left of each panel).
  EXPECT_EQ(frame.at<cv::Vec3b>(200, 300), cv::Vec3b(0, 0, 200));   // top-left: first, red
  EXPECT_EQ(frame.at<cv::Vec3b>(200, 620), cv::Vec3b(200, 0, 0));   // top-right: last, blue
  EXPECT_EQ(frame.at<cv::Vec3b>(460, 300), cv::Vec3b(40, 40, 40));  // bottom-left: eye
  // The flow arrows are drawn on the first trial's eye panel only.
  EXPECT_GT(count_green(frame(cv::Rect(0, 240, 320, 240))), 20);
  EXPECT_EQ(count_green(frame(cv::Rect(320, 240, 320, 240))), 0);
  EXPECT_EQ(count_green(frame(cv::Rect(0, 0, 640, 240))), 0);
  // The first arrow runs from (100, 100) to (120, 100) of the eye image: green along it.
  EXPECT_GT(frame.at<cv::Vec3b>(240 + 100, 110)[1], 150);
  // The readout darkens its box and writes white text into it.
  const cv::Mat box = frame(cv::Rect(0, 240, 100, 60));
  double max_value = 0.0;
  cv::minMaxLoc(box.reshape(1), nullptr, &max_value);
  EXPECT_GT(max_value, 200.0);
}

TEST(Video, ReadoutLinesNameEveryQuantity) {
  const std::vector<std::string> lines =
      readout_lines({"first trial", 7, 150.0, -12.34, std::nan("")});
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "first trial");
  EXPECT_EQ(lines[1], "trial 7");
  EXPECT_EQ(lines[2], "head 150.0 deg/s");
  EXPECT_EQ(lines[3], "eye -12.3 deg/s");
  EXPECT_EQ(lines[4], "slip n/a");
}

TEST(Video, ReadoutLinesGiveTheTrialOfTheRun) {
  const auto lines = readout_lines({"", 75, 150.0, -140.0, 10.0, 300});
  ASSERT_EQ(lines.size(), 4u);  // no title line
  EXPECT_EQ(lines[0], "trial 75 of 300");
}

int count_colour(const cv::Mat& bgr, const cv::Scalar& colour) {
  int n = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      bool same = true;
      for (int c = 0; c < 3; ++c) same = same && std::abs(p[c] - colour[c]) < 40;
      n += same ? 1 : 0;
    }
  return n;
}

int count_white(const cv::Mat& bgr) { return count_colour(bgr, cv::Scalar(255, 255, 255)); }

// A learning run of 300 trials: MAE falling from 140 to 10 deg/s, gain rising from 0 to 0.95.
LearningCurves falling_curves(int n = 300) {
  LearningCurves c;
  for (int i = 0; i < n; ++i) {
    const double f = std::exp(-i / 60.0);
    c.mae_deg_s.push_back(10.0 + 130.0 * f);
    c.gain.push_back(0.95 * (1.0 - f));
  }
  return c;
}

TEST(Video, CourseFrameHasTheTrialColumnBesideThePlotPanelWithTheTrialText) {
  const CameraFrame scene = solid_frame(640, 480, 200, 0, 0);
  const CameraFrame eye = solid_frame(320, 240, 40, 40, 40);
  const std::vector<FlowVector> flow = {{100, 100, 20, 0}};
  const TrialView view{&scene, &eye, &flow, {"", 75, 150.0, -140.0, 10.0, 300}};
  const cv::Mat column = compose_trial_column(view);
  const LearningCurves curves = falling_curves();
  const cv::Mat panel = draw_learning_panel(curves, 75, {"trial 75 of 300", "slip now 10.0 deg/s"});
  ASSERT_EQ(panel.size(), cv::Size(320, 480));
  const cv::Mat frame = compose_course_frame(column, panel);
  ASSERT_EQ(frame.size(), cv::Size(640, 480));
  // Left: the trial's column as composed (third-person above, the eye with flow below).
  EXPECT_EQ(cv::norm(frame(cv::Rect(0, 0, 320, 480)), column, cv::NORM_INF), 0.0);
  EXPECT_EQ(frame.at<cv::Vec3b>(200, 300), cv::Vec3b(0, 0, 200));
  EXPECT_GT(count_green(frame(cv::Rect(0, 240, 320, 240))), 5);
  // Right: the text on top, then the MAE and gain plots, the curves only up to trial 75.
  const cv::Mat right = frame(cv::Rect(320, 0, 320, 480));
  const LearningPanelLayout l = learning_panel_layout(right.size());
  EXPECT_GT(count_white(right(l.text)), 50);
  EXPECT_EQ(count_white(right(cv::Rect(0, l.text.height, 320, 480 - l.text.height))), 0);
  for (const auto& [rect, colour] :
       {std::pair{l.mae_plot, kMaeColour}, std::pair{l.gain_plot, kGainColour}}) {
    const int quarter = rect.width / 4 + 6;  // trial 75 of 300, and the dot's radius
    EXPECT_GT(count_colour(right(cv::Rect(rect.x, rect.y, quarter, rect.height)), colour), 20);
    EXPECT_EQ(
        count_colour(right(cv::Rect(rect.x + quarter, rect.y, rect.width - quarter, rect.height)),
                     colour),
        0);
  }
  // The MAE curve starts at the top left (its maximum), the gain curve at the bottom left (0).
  EXPECT_GT(count_colour(right(cv::Rect(l.mae_plot.x, l.mae_plot.y, 6, 6)), kMaeColour), 0);
  EXPECT_GT(count_colour(right(cv::Rect(l.gain_plot.x, l.gain_plot.br().y - 6, 6, 6)), kGainColour),
            0);
  // The last trial draws the curves across the whole width.
  const cv::Mat full = draw_learning_panel(curves, 300, {"trial 300 of 300"});
  EXPECT_GT(
      count_colour(full(cv::Rect(l.mae_plot.br().x - 10, l.mae_plot.y, 10, l.mae_plot.height)),
                   kMaeColour),
      0);
}

TEST(Video, LearningPanelRefusesBadCurves) {
  const LearningCurves curves = falling_curves(10);
  EXPECT_THROW(draw_learning_panel(curves, 0, {}), std::invalid_argument);
  EXPECT_THROW(draw_learning_panel(curves, 11, {}), std::invalid_argument);
  EXPECT_THROW(draw_learning_panel({}, 1, {}), std::invalid_argument);
  LearningCurves uneven = curves;
  uneven.gain.pop_back();
  EXPECT_THROW(draw_learning_panel(uneven, 1, {}), std::invalid_argument);
  EXPECT_THROW(compose_course_frame(cv::Mat(480, 320, CV_8UC3), cv::Mat(240, 320, CV_8UC3)),
               std::invalid_argument);
}

SlipSeries sine_slip_series(int frames = 31) {
  SlipSeries s;
  s.trial_s = 1.0;
  for (int i = 0; i < frames; ++i) {
    const double t = i / 30.0;
    s.t_s.push_back(t);
    s.truth.push_back(60.0 * std::sin(2.0 * std::numbers::pi * t));
    // The flow reads 3 deg/s high and sees nothing on frames 10-12.
    s.measured.push_back(i >= 10 && i <= 12 ? NAN : s.truth.back() + 3.0);
  }
  return s;
}

TEST(Video, SlipPanelShowsTheMeasuredBesideTheTrueSlipUpToTheFrame) {
  const SlipSeries s = sine_slip_series();
  const cv::Mat panel = draw_slip_panel(s, 20, {"retinal slip now"});
  ASSERT_EQ(panel.size(), cv::Size(320, 480));
  const SlipPanelLayout l = slip_panel_layout(panel.size());
  const cv::Rect& a = l.slip_plot;
  // The y axis spans +-63 deg/s (the larger peak of the two); x spans the trial.
  auto column = [&](double t) { return a.x + static_cast<int>(std::lround(t * (a.width - 1))); };
  auto row = [&](const cv::Rect& axes, double v, double y_max) {
    return axes.y + axes.height - 1 -
           static_cast<int>(std::lround((0.5 + 0.5 * v / y_max) * (axes.height - 1)));
  };
  const double y_max = 63.0;
  for (int i : {2, 5, 8, 15, 18}) {
    const cv::Rect near(column(s.t_s[i]) - 1, row(a, s.measured[i], y_max) - 2, 3, 5);
    EXPECT_GT(count_colour(panel(near), kMeasuredSlipColour), 0) << "frame " << i;
    const cv::Rect near_true(column(s.t_s[i]) - 1, row(a, s.truth[i], y_max) - 2, 3, 5);
    EXPECT_GT(count_white(panel(near_true)), 0) << "frame " << i;
  }
  // Nothing drawn after frame 20 (beyond the end dot's radius), and the measured curve breaks
  // where the flow saw nothing.
  const int after = column(s.t_s[20]) + 5;
  const cv::Rect later(after, a.y + 1, a.br().x - 1 - after, a.height - 2);
  EXPECT_EQ(count_colour(panel(later), kMeasuredSlipColour), 0);
  EXPECT_EQ(count_white(panel(later)), 0);
  const int gap0 = column(s.t_s[9]) + 2, gap1 = column(s.t_s[13]) - 2;
  EXPECT_EQ(
      count_colour(panel(cv::Rect(gap0, a.y + 1, gap1 - gap0, a.height - 2)), kMeasuredSlipColour),
      0);
  EXPECT_GT(count_white(panel(cv::Rect(gap0, a.y + 1, gap1 - gap0, a.height - 2))), 0);
  // The difference: a flat line 3 deg/s above zero on a +-5 deg/s axis.
  const cv::Rect& e = l.error_plot;
  const int y3 = row(e, 3.0, 5.0);
  const int x5 = e.x + static_cast<int>(std::lround(s.t_s[5] * (e.width - 1)));
  EXPECT_GT(count_colour(panel(cv::Rect(x5 - 1, y3 - 1, 3, 3)), kSlipErrorColour), 0);
  EXPECT_EQ(count_colour(panel(cv::Rect(x5 - 1, row(e, 0.0, 5.0) + 3, 3, 5)), kSlipErrorColour), 0);
  // The text on top.
  EXPECT_GT(count_white(panel(l.text)), 30);
}

TEST(Video, SlipPanelRefusesBadSeries) {
  SlipSeries s = sine_slip_series(5);
  EXPECT_THROW(draw_slip_panel(s, 5, {}), std::invalid_argument);
  EXPECT_THROW(draw_slip_panel(s, 0, {}, {100, 100}), std::invalid_argument);
  s.truth.pop_back();
  EXPECT_THROW(draw_slip_panel(s, 0, {}), std::invalid_argument);
  EXPECT_THROW(draw_slip_panel(SlipSeries{}, 0, {}), std::invalid_argument);
  const cv::Mat column(480, 320, CV_8UC3), panel(480, 320, CV_8UC3);
  EXPECT_EQ(compose_course_frame(column, panel, panel).size(), cv::Size(960, 480));
  EXPECT_THROW(compose_course_frame(column, cv::Mat(240, 320, CV_8UC3), panel),
               std::invalid_argument);
}

TEST(Video, MissingImagesBecomeLabelledPanels) {
  const cv::Mat column = compose_trial_column(TrialView{}, {160, 120});
  ASSERT_EQ(column.size(), cv::Size(160, 240));
  EXPECT_EQ(column.at<cv::Vec3b>(110, 150), cv::Vec3b(64, 64, 64));
}

TEST(Video, SixPanelGridPlacesTilesRowByRow) {
  std::vector<cv::Mat> tiles;
  for (int i = 0; i < 6; ++i) tiles.emplace_back(100, 100, CV_8UC3, cv::Scalar(i * 40, 0, 0));
  const cv::Mat grid = compose_grid(tiles, {"a", "b", "c", "d", "e", "f"}, 3, {200, 150});
  ASSERT_EQ(grid.size(), cv::Size(600, 300));
  for (int i = 0; i < 6; ++i) {
    const int x = (i % 3) * 200 + 150, y = (i / 3) * 150 + 120;
    EXPECT_EQ(grid.at<cv::Vec3b>(y, x)[0], i * 40) << "tile " << i;
  }
  EXPECT_THROW(compose_grid({}, {}, 3), std::invalid_argument);
  EXPECT_THROW(compose_grid(tiles, {}, 0), std::invalid_argument);
}

TEST(Video, WrittenVideoReadsBackWithItsFrameCountAndSizeAsH264) {
  TempDir dir;
  const std::string path = dir.file("video.mp4");
  // Moving content (the ray-cast plane turning), so the encoder has real motion to code.
  const testing::NoisePlaneScene scene(7);
  constexpr int kFrames = 45;
  {
    VideoFileWriter writer(path, {640, 480}, 30.0);
    for (int i = 0; i < kFrames; ++i) {
      CameraPose pose;
      pose.world_from_camera = testing::rotation_about(Eigen::Vector3d::UnitY(), 0.5 * i);
      const CameraFrame eye = scene.render(testing::PinholeCamera{}, pose, i / 30.0);
      const TrialView view{nullptr, &eye, nullptr, {"", i, 0.0, 0.0, 0.0}};
      writer.write(compose_first_last(view, view));
      EXPECT_FALSE(fs::exists(path)) << "the final name appears only when the video is complete";
    }
    writer.close();
    EXPECT_EQ(writer.frames_written(), kFrames);
    EXPECT_EQ(writer.codec(), "avc1") << "H.264 was not available; fell back to " << writer.codec();
  }
  const VideoInfo info = read_video_info(path);
  EXPECT_EQ(info.frames, kFrames);
  EXPECT_EQ(info.width, 640);
  EXPECT_EQ(info.height, 480);
  EXPECT_NEAR(info.fps, 30.0, 0.01);
  EXPECT_EQ(info.fourcc, "avc1");
  EXPECT_FALSE(fs::exists(dir.file("video.partial.mp4")));
}

TEST(Video, UnclosedWriterLeavesNoFile) {
  TempDir dir;
  {
    VideoFileWriter writer(dir.file("video.mp4"), {64, 48}, 30.0);
    writer.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3)));
  }
  EXPECT_TRUE(fs::is_empty(dir.file("")));
}

TEST(Video, BadPathsAndFramesGiveClearErrors) {
  TempDir dir;
  testing::expect_error_mentioning(
      [] {
        VideoFileWriter("/nonexistent-folder/video.mp4", {64, 48}, 30);
      },
      "does not exist");
  testing::expect_error_mentioning(
      [&] {
        VideoFileWriter(dir.file("video.avi"), {64, 48}, 30);
      },
      "must end in .mp4");
  testing::expect_error_mentioning(
      [&] {
        VideoFileWriter(dir.file("video.mp4"), {65, 48}, 30);
      },
      "must be even");
  // A regular file where the folder should be.
  const std::string not_a_folder = dir.file("file");
  write_png(not_a_folder, cv::Mat(2, 2, CV_8UC3, cv::Scalar(0, 0, 0)));
  testing::expect_error_mentioning(
      [&] {
        VideoFileWriter(not_a_folder + "/video.mp4", {64, 48}, 30);
      },
      "does not exist");
  VideoFileWriter writer(dir.file("video.mp4"), {64, 48}, 30.0);
  testing::expect_error_mentioning([&] { writer.write(cv::Mat(48, 32, CV_8UC3)); },
                                   "the video is 64x48");
  testing::expect_error_mentioning([&] { writer.close(); }, "no frames were written");
  testing::expect_error_mentioning([&] { read_video_info(dir.file("missing.mp4")); },
                                   "cannot be opened");
  testing::expect_error_mentioning(
      [] { write_png("/nonexistent-folder/x.png", cv::Mat(2, 2, CV_8UC3)); },
      "/nonexistent-folder/x.png");
}

TEST(Video, PngSnapshotRoundTrips) {
  TempDir dir;
  cv::Mat image(30, 40, CV_8UC3);
  cv::randu(image, 0, 255);
  write_png(dir.file("fig8.png"), image);
  const cv::Mat back = video_codec().read_image(dir.file("fig8.png"));
  ASSERT_EQ(back.size(), image.size());
  EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0);
}

// The codecs are a module of their own: loading one that is not there names it and the fix.
TEST(VideoCodecModule, AMissingModuleIsNamedWithTheFix) {
  try {
    load_video_codec("/nonexistent/libvorbench_video_codec.so");
    FAIL() << "loaded a module that does not exist";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(
        what.find("cannot load the video codec module /nonexistent/libvorbench_video_codec.so"),
        std::string::npos)
        << what;
    EXPECT_NE(what.find("Fix: build vorbench again"), std::string::npos) << what;
  }
}

// A library without the entry point (here the C library) is refused as another version's.
TEST(VideoCodecModule, ALibraryWithoutTheEntryIsRefused) {
  try {
    load_video_codec("libc.so.6");
    FAIL() << "took the C library for the codec module";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("has no vorbench_video_codec_v1"), std::string::npos)
        << e.what();
  }
}

// The module is loaded only by a process that writes or reads a video or a PNG.
TEST(VideoCodecModule, OnlyLoadedOnFirstUse) {
  auto loaded = [] {
    std::ifstream maps("/proc/self/maps");
    std::string line;
    bool videoio = false, module = false;
    while (std::getline(maps, line)) {
      videoio |= line.find("libopencv_videoio") != std::string::npos;
      module |= line.find("libvorbench_video_codec") != std::string::npos;
    }
    return std::make_pair(videoio, module);
  };
  if (loaded().second) GTEST_SKIP() << "another test of this process loaded the module already";
  EXPECT_FALSE(loaded().first) << "OpenCV's video I/O is linked into the program";
  (void)video_codec();
  EXPECT_TRUE(loaded().first);
  EXPECT_TRUE(loaded().second);
}

}  // namespace
}  // namespace vorbench::vision
