// Videos and snapshots of the reflex, like the paper's Movie S1 and Fig. 8: the third-person view
// of head and eyes above the eye camera's image with the optical flow drawn as green arrows and a
// readout; beside it the learning curves up to the trial shown (the video of a run), or the
// first trial beside the last (the snapshot).
//
// Images here are OpenCV BGR, 8 bits per channel (CV_8UC3), as cv::VideoWriter and imwrite take.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "engine/head_backend.h"
#include "vision/retinal_slip.h"

namespace vorbench::vision {

// A copy of `frame` as BGR. Throws std::invalid_argument (check_camera_frame) when unusable.
cv::Mat to_bgr(const CameraFrame& frame);

// Draws each vector as a green arrow from its start to start + displacement, with a dot at the
// start so a stabilised image still shows where flow was measured. scale_x, scale_y map the
// vectors' pixels to the image's (panel size / camera size).
void draw_flow_arrows(cv::Mat* bgr, const std::vector<FlowVector>& flow, double scale_x = 1.0,
                      double scale_y = 1.0);

// Lines of white text on a dark box, top-left of the image.
void draw_text_lines(cv::Mat* bgr, const std::vector<std::string>& lines);

// What the readout of one trial shows.
struct TrialReadout {
  std::string title;  // e.g. a scenario name; left out when empty
  int trial = 0;
  double head_velocity_deg_s = 0.0;
  double eye_velocity_deg_s = 0.0;
  double slip_deg_s = 0.0;  // NaN prints as "n/a" (no usable flow)
  int total = 0;            // "trial 75 of 300" when > 0, else "trial 75"
};
// "trial 1" ("trial 1 of 300" with a total), "head 150.0 deg/s", "eye -12.3 deg/s",
// "slip 137.7 deg/s" (after the title). All instantaneous: this frame's values.
std::vector<std::string> readout_lines(const TrialReadout& readout);

// One trial at one instant. Pointers may be null: a missing image becomes a grey panel that says
// so (e.g. the real robot has no third-person camera).
struct TrialView {
  const CameraFrame* third_person = nullptr;
  const CameraFrame* eye = nullptr;
  const std::vector<FlowVector>* flow = nullptr;  // in the eye frame's pixels
  TrialReadout readout;
};

// A column for one trial: third-person image on top, eye image with flow and readout below,
// each resized to `panel` -> size (panel.width, 2 * panel.height).
cv::Mat compose_trial_column(const TrialView& view, cv::Size panel = {320, 240});

// Movie S1's layout: first trial's column on the left, last trial's on the right
// -> size (2 * panel.width, 2 * panel.height); 640x480 by default.
cv::Mat compose_first_last(const TrialView& first, const TrialView& last,
                           cv::Size panel = {320, 240});

// The course of learning, per trial (trial 1 first): trials.csv's mae_deg_s and gain.
struct LearningCurves {
  std::vector<double> mae_deg_s, gain;
};

// Where draw_learning_panel puts things in a panel of `size`: text lines on top, the MAE plot
// below them, the gain plot at the bottom (each plot's rect is its axes' frame).
struct LearningPanelLayout {
  cv::Rect text, mae_plot, gain_plot;
};
LearningPanelLayout learning_panel_layout(cv::Size size);

// The panel beside the eye camera in the video of a run: `lines` of text and the MAE (orange)
// and gain (cyan) curves of trials 1..upto_trial, the x axis spanning 1..curves' length so the
// curves grow over the video; the y axes are scaled to the whole run (MAE 0..its maximum, gain
// 0..max(1.2, its maximum), a grey line at gain 1). A dot marks upto_trial. Throws
// std::invalid_argument when the curves are empty or of different lengths, upto_trial is outside
// 1..their length, or the size is smaller than 160x200.
cv::Mat draw_learning_panel(const LearningCurves& curves, int upto_trial,
                            const std::vector<std::string>& lines, cv::Size size = {320, 480});

// The MAE and gain colours of draw_learning_panel (BGR), for tests and legends.
extern const cv::Scalar kMaeColour, kGainColour;

// The retinal slip of one filmed trial, frame by frame: what the optical flow measured and the
// true slip (head + eye - surround, from the joints) at the same frames.
struct SlipSeries {
  std::vector<double> t_s;       // time within the trial
  std::vector<double> measured;  // deg/s; NaN where the flow found nothing to track
  std::vector<double> truth;     // deg/s
  double trial_s = 1.0;          // the x axis spans 0..trial_s
};
// Where draw_slip_panel puts things: text on top, the two slips over the trial below, their
// difference (measured - true) at the bottom.
struct SlipPanelLayout {
  cv::Rect text, slip_plot, error_plot;
};
SlipPanelLayout slip_panel_layout(cv::Size size);
// The panel beside the eye camera that shows the measured slip (green) and the true slip
// (white) side by side, over the trial up to frame `upto` (0-based, inclusive), on one y axis
// fixed for the trial (+- the larger peak of the two), and their difference (red) on a
// +-max(5 deg/s, its peak) axis. Throws std::invalid_argument when the series differ in length,
// are empty, `upto` is outside them, or the size is smaller than 160x200.
cv::Mat draw_slip_panel(const SlipSeries& series, std::size_t upto,
                        const std::vector<std::string>& lines, cv::Size size = {320, 480});
extern const cv::Scalar kMeasuredSlipColour, kTrueSlipColour, kSlipErrorColour;

// One frame of the video of a run: the trial's column (compose_trial_column) on the left, the
// learning panel on the right. Throws std::invalid_argument when their heights differ or either
// is not 8-bit BGR.
cv::Mat compose_course_frame(const cv::Mat& trial_column, const cv::Mat& learning_panel);
// The same with the slip panel between them: column | slip panel | learning panel.
cv::Mat compose_course_frame(const cv::Mat& trial_column, const cv::Mat& slip_panel,
                             const cv::Mat& learning_panel);

// A grid of equally sized tiles (the six scenarios of a batch: 3 columns x 2 rows), each resized
// to `tile` and titled in its top-left corner. Missing tiles (fewer than rows x columns) stay
// black. Throws std::invalid_argument on an empty list, columns < 1, or a non-BGR tile.
cv::Mat compose_grid(const std::vector<cv::Mat>& tiles, const std::vector<std::string>& titles,
                     int columns, cv::Size tile = {480, 360});

// Writes an MP4 video, H.264 ('avc1', x264 through FFmpeg) when this OpenCV can, else MPEG-4
// Part 2 ('mp4v') with a warning on stderr. Frames go to "<stem>.partial<ext>" beside `path`,
// renamed to `path` by close(), so an interrupted run never leaves a truncated video behind
// under the final name (destroying an unclosed writer deletes the partial file).
class VideoFileWriter {
 public:
  // Throws std::runtime_error naming the path and the fix when its folder does not exist or is
  // not writable, the extension is not .mp4, or no codec opens; std::invalid_argument for a
  // non-positive size or fps, or an odd width or height (H.264 needs even ones).
  VideoFileWriter(const std::string& path, cv::Size size, double fps);
  ~VideoFileWriter();
  VideoFileWriter(const VideoFileWriter&) = delete;
  VideoFileWriter& operator=(const VideoFileWriter&) = delete;

  // Appends a BGR frame of exactly the writer's size; throws std::invalid_argument otherwise.
  void write(const cv::Mat& bgr);
  // Finishes the file and moves it to the final path. Throws std::runtime_error when the rename
  // fails or the file does not read back with the frames written. Idempotent.
  void close();

  const std::string& path() const { return path_; }
  // The codec asked for ("avc1" or "mp4v"); after close(), what the file reads back as.
  const std::string& codec() const { return codec_; }
  int frames_written() const { return frames_; }

 private:
  std::string path_, partial_path_, codec_;
  cv::Size size_;
  int frames_ = 0;
  bool closed_ = false;
  struct Impl;  // the cv::VideoWriter, kept out of this header
  std::unique_ptr<Impl> impl_;
};

// What a video file reads back as through cv::VideoCapture (FFmpeg).
struct VideoInfo {
  std::string fourcc;  // e.g. "avc1" for H.264 in MP4
  int frames = 0;      // counted by decoding, not taken from the container's header
  int width = 0, height = 0;
  double fps = 0.0;
};
// Throws std::runtime_error naming the path when it cannot be opened.
VideoInfo read_video_info(const std::string& path);

// Writes a PNG (a Fig. 8-like snapshot) atomically. Throws std::runtime_error naming the path.
void write_png(const std::string& path, const cv::Mat& bgr);

}  // namespace vorbench::vision
