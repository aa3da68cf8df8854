// Optical flow on the eye camera during a run: which trials are measured, the per-trial slip,
// the video of the course of learning, and the six-scenario movie of a batch.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "engine/head_backend.h"
#include "vision/movie.h"
#include "vision/retinal_slip.h"
#include "vision/video.h"

namespace vorbench::vision {

struct RunVisionOptions {
  int flow_every = 0;                    // measure trial 1, every K-th and the last (0: never)
  bool video = false;                    // film video_trials (default_video_trials when empty)
  std::vector<int> video_trials;         // 1-based, each in 1..trials
  std::string error_source = "encoder";  // encoder | flow (the IO is taught the measured slip)
  std::string flow_method = "lk";        // lk | dis | farneback
  // Teaching from the flow, a frame whose SlipMeasurement::confidence is below this teaches
  // nothing. On the model's textures (`flowcheck --sensor --texture`): 0.90-1.00 on the noise
  // kinds, 0.00-0.01 on the faint and uniform ones.
  double min_confidence = 0.5;
  double camera_fps = 30.0;
  Plane plane = Plane::kHorizontal;
  int trials = 1;
  double step_s = 0.002;  // the loop's step
  double trial_s = 1.0;   // one trial's length (the video's slip axis)
};

// The trials the video of a run shows, 1-based, in order and without repeats: trial 1, 10%, 25%,
// 50% of the run (rounded, at least 1) and the last: 1, 30, 75, 150, 300 of 300; 1, 2 of 2.
std::vector<int> default_video_trials(int trials);
// `requested` sorted and de-duplicated, or default_video_trials when it is empty. Throws
// std::invalid_argument naming the trial and the fix when one is outside 1..trials.
std::vector<int> select_video_trials(int trials, const std::vector<int>& requested);

// Optical flow on the eye camera during a run: which trials are measured, the per-trial slip,
// and the video of the course of learning.
class RunVision {
 public:
  RunVision(const RunVisionOptions& o, HeadBackend& backend)
      : o_(o),
        backend_(backend),
        plane_(o.plane),
        trials_(o.trials),
        step_s_(o.step_s),
        meter_(slip_options(o)),
        slips_(o.trials, NAN),
        filmed_(o.video ? select_video_trials(o.trials, o.video_trials) : std::vector<int>{}) {
    if (o.error_source != "encoder" && o.error_source != "flow")
      throw std::invalid_argument("--error-source must be 'encoder' or 'flow', not '" +
                                  o.error_source + "'");
    if (o.flow_every < 0) throw std::invalid_argument("--flow-every must be >= 0");
    if (!(o.min_confidence >= 0.0 && o.min_confidence <= 1.0))
      throw std::invalid_argument("--flow-min-confidence must be in [0, 1]");
    teach_from_flow_ = o.error_source == "flow";
  }

  bool active() const { return o_.flow_every > 0 || o_.video || teach_from_flow_; }
  bool measured(int trial) const {
    if (teach_from_flow_) return true;
    return o_.flow_every > 0 &&
           (trial == 0 || (trial + 1) % o_.flow_every == 0 || trial == trials_ - 1);
  }
  // trial: 0-based, as the loop counts.
  bool filmed(int trial) const { return film_index(trial) >= 0; }
  const std::vector<int>& filmed_trials() const { return filmed_; }  // 1-based

  // The loop's slip hook: the slip the IO is taught (the measured one with --error-source flow,
  // held between camera frames; NaN before the first measurement and for a frame whose flow
  // found nothing to track), filming and measuring the trials asked for.
  // `quick_phase`: the loop marks this step as a quick phase (or its settling). A frame pair
  // that spans a marked step teaches nothing (saccadic suppression: its flow is the saccade's).
  double on_step(long long k, int trial, const HeadState& st, double encoder_slip,
                 bool quick_phase = false);
  void finish() { finish_trial(-1); }
  // How old the slip on_step returns is when it returns it, when it teaches: the flow of frame
  // n is the mean slip between frames n-1 and n (half a period old at frame n), held for one
  // period (half a period more on average): one frame period in all, as `vorbench flowcheck
  // --sensor` measures (docs/results.md). 0 when the encoders teach.
  double slip_latency_ms() const { return teach_from_flow_ ? 1e3 / o_.camera_fps : 0.0; }
  // Teaching from the flow: the camera frames measured, and those that taught nothing because
  // the flow could not see (no valid flow, or confidence below min_confidence) or because the
  // frame pair spanned a quick phase.
  struct TeachingCounts {
    long long frames = 0, blind = 0, quick_phase = 0;
  };
  const TeachingCounts& teaching_counts() const { return counts_; }
  // Said beside the run's result when over 10 % of the frames could not teach (blind); empty
  // otherwise, and when the encoders teach.
  std::string teaching_warning() const;
  const std::vector<double>& slips() const { return slips_; }

  // video.mp4: the filmed trials one after another, each frame the trial's column
  // (third-person view, eye camera with flow and readout), the measured beside the true slip
  // over the trial so far (draw_slip_panel), and the MAE and gain curves of `curves` up to that
  // trial; snapshot.png: the first filmed trial beside the last
  // at peak head velocity (Fig. 8). Returns the video's path ("" without --video).
  std::string write_movie(const std::string& dir, const LearningCurves& curves) const;

 private:
  struct FilmedFrame {
    cv::Mat column;                // compose_trial_column
    double slip_deg_s = NAN;       // this frame's flow (NaN: nothing to track)
    double true_slip_deg_s = NAN;  // the joints' slip at this frame
    double t_s = 0.0;              // within the trial
  };
  int film_index(int trial) const;
  static SlipOptions slip_options(const RunVisionOptions& o) {
    SlipOptions s;
    s.method = parse_flow_method(o.flow_method);
    return s;
  }
  void finish_trial(int next);
  const RunVisionOptions o_;
  HeadBackend& backend_;
  Plane plane_;
  int trials_;
  double step_s_;
  bool teach_from_flow_ = false;
  TrialSlipMeter meter_;
  std::vector<double> slips_;
  int trial_ = -1;
  long long trial_first_step_ = 0;
  long long last_frame_ = -1;
  double held_ = NAN;
  bool marked_since_frame_ = false;  // a quick phase since the last frame
  TeachingCounts counts_;
  CameraFrame eye_, scene_;
  std::vector<int> filmed_;                       // 1-based trials
  std::vector<std::vector<FilmedFrame>> frames_;  // per filmed trial
  std::vector<double> filmed_mean_slip_;          // per filmed trial: mean |slip| over its frames
};

// batch_video.mp4 and batch_snapshot.png in OUT from the runs' own videos (title, video path);
// returns the movie's path. Throws when none can be read.
std::string write_batch_movie(const std::vector<std::pair<std::string, std::string>>& videos,
                              const std::string& out);

}  // namespace vorbench::vision
