#include "vision/run_vision.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "common/atomic_file.h"
#include "vision/movie.h"
#include "vision/video.h"
#include "vision/video_codec.h"

namespace vorbench::vision {

namespace fs = std::filesystem;

std::vector<int> default_video_trials(int trials) {
  std::vector<int> picks = {1};
  for (double fraction : {0.10, 0.25, 0.50})
    picks.push_back(std::max(1, static_cast<int>(std::lround(fraction * trials))));
  picks.push_back(std::max(1, trials));
  return select_video_trials(trials, picks);
}

std::vector<int> select_video_trials(int trials, const std::vector<int>& requested) {
  if (requested.empty()) return default_video_trials(trials);
  for (int t : requested) {
    if (t < 1 || t > trials) {
      throw std::invalid_argument("--video-trials: trial " + std::to_string(t) +
                                  " is outside this run's 1.." + std::to_string(trials) +
                                  ". Fix: list trials between 1 and " + std::to_string(trials) +
                                  ", e.g. --video-trials 1," + std::to_string(trials));
    }
  }
  std::vector<int> picks = requested;
  std::sort(picks.begin(), picks.end());
  picks.erase(std::unique(picks.begin(), picks.end()), picks.end());
  return picks;
}

int RunVision::film_index(int trial) const {
  const auto it = std::lower_bound(filmed_.begin(), filmed_.end(), trial + 1);
  return it != filmed_.end() && *it == trial + 1 ? static_cast<int>(it - filmed_.begin()) : -1;
}

double RunVision::on_step(long long k, int trial, const HeadState& st, double encoder_slip,
                          bool quick_phase) {
  marked_since_frame_ = marked_since_frame_ || quick_phase;
  if (trial != trial_) {
    finish_trial(trial);
    trial_first_step_ = k;
  }
  if (!measured(trial) && !filmed(trial)) return encoder_slip;
  const long long frame =
      static_cast<long long>(std::floor((k + 1) * step_s_ * o_.camera_fps + 1e-9));
  if (frame == last_frame_) return teach_from_flow_ ? held_ : encoder_slip;
  last_frame_ = frame;
  if (!backend_.capture(Camera::kLeftEye, &eye_))
    throw std::runtime_error("backend '" + backend_.name() +
                             "' has no eye camera: --flow-every, --video and --error-source "
                             "flow need --backend sim (or a robot with cameras)");
  const auto m = meter_.add(eye_);
  // Held until the next frame. A frame whose flow cannot be trusted (nothing to track, or too
  // little texture, support or agreement: the confidence) teaches nothing, and neither does one
  // whose frame pair spans a quick phase (saccadic suppression: its flow is the saccade's).
  const bool sees = m && m->valid() && m->confidence >= o_.min_confidence;
  held_ = sees && !marked_since_frame_ ? m->slip_deg_s(plane_) : NAN;
  if (teach_from_flow_ && m) {
    ++counts_.frames;
    if (!sees) {
      ++counts_.blind;
    } else if (marked_since_frame_) {
      ++counts_.quick_phase;
    }
  }
  marked_since_frame_ = false;
  if (const int index = film_index(trial); index >= 0) {
    const bool has_scene = backend_.capture(Camera::kScene, &scene_);
    TrialView view;
    view.third_person = has_scene ? &scene_ : nullptr;
    view.eye = &eye_;
    view.flow = m ? &m->flow : nullptr;
    const double slip = m && m->valid() ? m->slip_deg_s(plane_) : NAN;
    view.readout = {"",   trial + 1, st.head_velocity_deg_s(plane_), st.eye_velocity_deg_s(plane_),
                    slip, trials_};
    if (frames_.size() < filmed_.size()) frames_.resize(filmed_.size());
    const double t_trial = static_cast<double>(k - trial_first_step_) * step_s_;
    frames_[index].push_back({compose_trial_column(view), slip, encoder_slip, t_trial});
  }
  return teach_from_flow_ ? held_ : encoder_slip;
}

std::string RunVision::teaching_warning() const {
  if (!teach_from_flow_ || counts_.frames == 0 || 10 * counts_.blind <= counts_.frames) return "";
  char text[400];
  std::snprintf(text, sizeof text,
                "the flow could not see on %lld of %lld camera frames (%.0f %%: no valid flow or "
                "confidence below %.2f), which taught nothing; check the eye camera's image "
                "(`vorbench flowcheck --sensor --texture`), or --flow-min-confidence",
                counts_.blind, counts_.frames, 100.0 * counts_.blind / counts_.frames,
                o_.min_confidence);
  return text;
}

namespace {

std::string format_slip(double deg_s) {
  if (!std::isfinite(deg_s)) return "n/a";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f deg/s", std::abs(deg_s) < 0.05 ? 0.0 : deg_s);
  return buffer;
}

}  // namespace

std::string RunVision::write_movie(const std::string& dir, const LearningCurves& curves) const {
  if (!o_.video) return "";
  if (frames_.size() != filmed_.size())
    throw std::runtime_error("no frames were filmed for the video");
  for (size_t i = 0; i < filmed_.size(); ++i)
    if (frames_[i].empty())
      throw std::runtime_error("no frames were filmed of trial " + std::to_string(filmed_[i]));
  if (static_cast<int>(curves.mae_deg_s.size()) < filmed_.back())
    throw std::runtime_error("the learning curves end before the last filmed trial");
  const cv::Size column = frames_.front().front().column.size();
  VideoFileWriter writer((fs::path(dir) / "video.mp4").string(), {3 * column.width, column.height},
                         o_.camera_fps);
  const std::string taught = teach_from_flow_ ? "the olive is taught the flow's slip"
                                              : "the olive is taught the joints' slip";
  for (size_t i = 0; i < filmed_.size(); ++i) {
    const int trial = filmed_[i];
    const double mean_slip = i < filmed_mean_slip_.size() ? filmed_mean_slip_[i] : NAN;
    char mae_gain[64];
    std::snprintf(mae_gain, sizeof mae_gain, "trial MAE %.1f deg/s, gain %.2f",
                  curves.mae_deg_s[trial - 1], curves.gain[trial - 1]);
    SlipSeries series;
    series.trial_s = o_.trial_s;
    for (const FilmedFrame& f : frames_[i]) {
      series.t_s.push_back(f.t_s);
      series.measured.push_back(f.slip_deg_s);
      series.truth.push_back(f.true_slip_deg_s);
    }
    for (std::size_t j = 0; j < frames_[i].size(); ++j) {
      const FilmedFrame& f = frames_[i][j];
      const std::vector<std::string> lines = {
          "trial " + std::to_string(trial) + " of " + std::to_string(trials_),
          "trial mean |slip| " + format_slip(mean_slip),
          mae_gain,
      };
      const std::vector<std::string> slip_lines = {
          "retinal slip now",
          "flow (measured) " + format_slip(f.slip_deg_s),
          "true (joints)   " + format_slip(f.true_slip_deg_s),
          taught,
      };
      writer.write(compose_course_frame(f.column, draw_slip_panel(series, j, slip_lines, column),
                                        draw_learning_panel(curves, trial, lines, column)));
    }
  }
  writer.close();
  // Fig. 8: the first filmed trial beside the last, at peak head velocity (a quarter period).
  const size_t peak = static_cast<size_t>(0.25 * o_.camera_fps);
  const auto& first = frames_.front();
  const auto& last = frames_.back();
  cv::Mat snapshot;
  cv::hconcat(first[std::min(peak, first.size() - 1)].column,
              last[std::min(peak, last.size() - 1)].column, snapshot);
  write_png((fs::path(dir) / "snapshot.png").string(), snapshot);
  return writer.path();
}

void RunVision::finish_trial(int next) {
  if (trial_ >= 0 && measured(trial_)) slips_[trial_] = meter_.mean_abs_slip_deg_s(plane_);
  if (const int index = trial_ >= 0 ? film_index(trial_) : -1; index >= 0) {
    if (filmed_mean_slip_.size() < filmed_.size()) filmed_mean_slip_.resize(filmed_.size(), NAN);
    filmed_mean_slip_[index] = meter_.mean_abs_slip_deg_s(plane_);
  }
  trial_ = next;
  // Teaching from the flow, the camera streams on across trials: every frame pair is measured,
  // and the frames stay on one clock.
  meter_.start_trial(/*keep_stream=*/teach_from_flow_);
  if (!teach_from_flow_) last_frame_ = -1;
}

std::string write_batch_movie(const std::vector<std::pair<std::string, std::string>>& videos,
                              const std::string& out) {
  // Read frame by frame: six runs' videos of several trials each do not fit in memory at once.
  std::vector<std::unique_ptr<VideoDecoder>> captures;
  std::vector<std::string> titles;
  for (const auto& [title, video_path] : videos) {
    captures.push_back(video_codec().open_decoder(video_path));
    if (!captures.back()) throw std::runtime_error("cannot read back " + video_path);
    titles.push_back(title);
  }
  if (captures.empty()) throw std::runtime_error("no run wrote a video");
  // A shorter video holds its last frame until the longest one ends.
  std::vector<cv::Mat> current(captures.size());
  std::vector<bool> ended(captures.size(), false);
  std::optional<VideoFileWriter> writer;
  const std::string path = (fs::path(out) / "batch_video.mp4").string();
  cv::Mat snapshot;
  for (int index = 0;; ++index) {
    bool any = false;
    for (size_t k = 0; k < captures.size(); ++k) {
      cv::Mat f;
      if (!ended[k] && captures[k]->read(&f)) {
        current[k] = f;
        any = true;
      } else {
        ended[k] = true;
      }
    }
    if (!any) break;
    std::vector<std::vector<cv::Mat>> one(captures.size());
    for (size_t k = 0; k < captures.size(); ++k)
      if (!current[k].empty()) one[k].push_back(current[k]);
    // Tiles keep the runs' aspect (a run's video is three 320 x 480 panels wide), 480 wide.
    cv::Size tile = {480, 360};
    for (const auto& m : one)
      if (!m.empty()) tile.height = 2 * std::max(1, (240 * m.front().rows) / m.front().cols);
    const cv::Mat grid = compose_batch_movie(one, titles, 3, tile).front();
    if (!writer) writer.emplace(path, grid.size(), 30.0);
    writer->write(grid);
    if (index <= 7) snapshot = grid;  // a quarter period into the first trial
  }
  if (!writer) throw std::runtime_error("no run's video has a frame");
  writer->close();
  write_png((fs::path(out) / "batch_snapshot.png").string(), snapshot);
  return path;
}

}  // namespace vorbench::vision
