#include "vision/movie.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace vorbench::vision {

TrialSlipMeter::TrialSlipMeter(const SlipOptions& options) : estimator_(options) {}

void TrialSlipMeter::start_trial(bool keep_stream) {
  if (!keep_stream) estimator_.reset();
  sum_abs_deg_s_[0] = sum_abs_deg_s_[1] = 0.0;
  valid_ = invalid_ = 0;
}

std::optional<SlipMeasurement> TrialSlipMeter::add(const CameraFrame& frame) {
  std::optional<SlipMeasurement> m = estimator_.push(frame);
  if (m) {
    if (m->valid()) {
      sum_abs_deg_s_[0] += std::abs(m->horizontal_deg_s);
      sum_abs_deg_s_[1] += std::abs(m->vertical_deg_s);
      ++valid_;
    } else {
      ++invalid_;
    }
  }
  return m;
}

double TrialSlipMeter::mean_abs_slip_deg_s(Plane plane) const {
  if (valid_ == 0) return std::numeric_limits<double>::quiet_NaN();
  return sum_abs_deg_s_[plane == Plane::kHorizontal ? 0 : 1] / valid_;
}

FirstLastMovie::FirstLastMovie(cv::Size panel) : panel_(panel) {
  if (panel.width < 1 || panel.height < 1) {
    throw std::invalid_argument("FirstLastMovie: panel size must be positive");
  }
}

void FirstLastMovie::add_first(const TrialView& view) {
  first_.push_back(compose_trial_column(view, panel_));
}

void FirstLastMovie::add_last(const TrialView& view) {
  last_.push_back(compose_trial_column(view, panel_));
}

cv::Mat FirstLastMovie::column(const std::vector<cv::Mat>& side, std::size_t index) const {
  if (side.empty()) {
    cv::Mat black = cv::Mat::zeros(2 * panel_.height, panel_.width, CV_8UC3);
    draw_text_lines(&black, {"no trial"});
    return black;
  }
  return side[std::min(index, side.size() - 1)];
}

cv::Mat FirstLastMovie::frame(std::size_t index) const {
  if (first_.empty() && last_.empty()) {
    throw std::logic_error("FirstLastMovie: no frame was added");
  }
  cv::Mat out;
  cv::hconcat(column(first_, index), column(last_, index), out);
  return out;
}

std::vector<cv::Mat> FirstLastMovie::frames() const {
  std::vector<cv::Mat> out;
  const std::size_t n = std::max(first_.size(), last_.size());
  for (std::size_t i = 0; i < n; ++i) out.push_back(frame(i));
  return out;
}

std::string write_video(const std::string& path, const std::vector<cv::Mat>& frames, double fps) {
  if (frames.empty()) {
    throw std::invalid_argument("video " + path + ": no frames to write");
  }
  VideoFileWriter writer(path, frames.front().size(), fps);
  for (const cv::Mat& f : frames) writer.write(f);
  writer.close();
  return writer.codec();
}

std::vector<cv::Mat> compose_batch_movie(const std::vector<std::vector<cv::Mat>>& movies,
                                         const std::vector<std::string>& titles, int columns,
                                         cv::Size tile) {
  std::size_t n = 0;
  for (const auto& m : movies) n = std::max(n, m.size());
  std::vector<cv::Mat> out;
  std::vector<cv::Mat> tiles(movies.size());
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < movies.size(); ++k) {
      tiles[k] = movies[k].empty() ? cv::Mat::zeros(tile, CV_8UC3)
                                   : movies[k][std::min(i, movies[k].size() - 1)];
    }
    out.push_back(compose_grid(tiles, titles, columns, tile));
  }
  return out;
}

}  // namespace vorbench::vision
