// What a run needs from vision, gathered per trial: the slip summary for trials.csv and the
// frames of the first-versus-last movie (Movie S1) and its snapshots (Fig. 8).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "vision/retinal_slip.h"
#include "vision/video.h"

namespace vorbench::vision {

// Slip over the frames of one trial, summed up as trials.csv's slip_flow_deg_s (mean |slip|).
class TrialSlipMeter {
 public:
  explicit TrialSlipMeter(const SlipOptions& options = {});

  // Forgets the previous trial's totals, and its frames unless `keep_stream` (the first frame of
  // the trial is then measured against the last of the previous one).
  void start_trial(bool keep_stream = false);
  // The trial's next eye frame; returns the slip since the previous one (none for the first
  // frame of a trial). Errors as RetinalSlipEstimator::push.
  std::optional<SlipMeasurement> add(const CameraFrame& frame);

  // Mean |slip| of `plane` over this trial's valid measurements (NaN when there is none).
  double mean_abs_slip_deg_s(Plane plane) const;
  int valid_measurements() const { return valid_; }
  int invalid_measurements() const { return invalid_; }

 private:
  RetinalSlipEstimator estimator_;
  double sum_abs_deg_s_[2] = {0.0, 0.0};  // horizontal, vertical
  int valid_ = 0, invalid_ = 0;
};

// The movie of one run: first trial on the left, last on the right (compose_first_last), frame
// by frame. Views are composed as they are added, so the caller's frames need not outlive them.
class FirstLastMovie {
 public:
  explicit FirstLastMovie(cv::Size panel = {320, 240});

  void add_first(const TrialView& view);
  void add_last(const TrialView& view);
  std::size_t first_frames() const { return first_.size(); }
  std::size_t last_frames() const { return last_.size(); }

  // As many frames as the longer trial; the shorter side holds its last image, and a side with
  // no frame at all shows a black "no trial" column. Empty when nothing was added.
  std::vector<cv::Mat> frames() const;
  // Frame `index` of frames() (clamped to the last), e.g. at peak head velocity for a snapshot.
  // Throws std::logic_error when nothing was added.
  cv::Mat frame(std::size_t index) const;
  cv::Size frame_size() const { return {2 * panel_.width, 2 * panel_.height}; }

 private:
  cv::Mat column(const std::vector<cv::Mat>& side, std::size_t index) const;
  cv::Size panel_;
  std::vector<cv::Mat> first_, last_;  // composed columns
};

// Writes `frames` (all one size) as an MP4 at fps through VideoFileWriter; returns the codec
// the file reads back as ("avc1" for H.264). Throws as VideoFileWriter, and
// std::invalid_argument for an empty list.
std::string write_video(const std::string& path, const std::vector<cv::Mat>& frames, double fps);

// The batch movie: each run's frames tiled (compose_grid, `columns` per row) with its title;
// as many frames as the longest run, shorter runs holding their last frame.
std::vector<cv::Mat> compose_batch_movie(const std::vector<std::vector<cv::Mat>>& movies,
                                         const std::vector<std::string>& titles, int columns = 3,
                                         cv::Size tile = {480, 360});

}  // namespace vorbench::vision
