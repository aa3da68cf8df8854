// A run held in memory and driven one trial at a time (the Python package's Experiment,
// python/vorbench): the configuration of `vorbench run` (prepare_run, experiment/run.h), the same
// backend and loop, so that the same scenario, options and seed give the same trials bit for bit;
// write() turns it into a run directory with the one writer (experiment/run_dir.h).
//
// Not thread-safe: one thread at a time calls it (the Python binding holds the object while a
// trial runs without the interpreter lock).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "engine/head_backend.h"
#include "engine/vor_loop.h"
#include "experiment/run.h"

namespace vorbench::experiment {

class SteppedRun {
 public:
  // Takes of `options` what prepare_run takes (scenario, scenarios_dir, sets, trials, seed,
  // backend, backend_options, load_state); the eye-camera options are not available here.
  explicit SteppedRun(const RunOptions& options);
  ~SteppedRun();
  SteppedRun(const SteppedRun&) = delete;
  SteppedRun& operator=(const SteppedRun&) = delete;

  // The next trial. Past the scenario's trials the loop goes on (its last-trial spikes stay those
  // of the scenario's last trial).
  const TrialSummary& run_trial();

  const Scenario& scenario() const { return prepared_.scenario; }
  const ExperimentConfig& config() const { return *prepared_.config; }
  const ParamRegistry& registry() const { return *prepared_.registry; }
  VorLoop& loop() { return *loop_; }
  const std::vector<TrialSummary>& rows() const { return rows_; }
  int first_trial() const { return prepared_.provenance.first_trial; }
  // The last trial's every step, and the first trial's (empty before the first trial).
  const TrialTrace& trace_last() const { return trace_; }
  const TrialTrace& trace_first() const { return trace_first_; }
  // The weights before the first trial (float32, GC x PC and MF x VN, row-major), as
  // weights_*_start.npy holds them.
  const std::vector<float>& pfpc_start() const { return pfpc_start_; }
  const std::vector<float>& mfvn_start() const { return mfvn_start_; }
  // trials.csv of the trials so far, as `vorbench run` writes it.
  std::string trials_csv() const;
  // The loop's state (engine/state_io.h) with `vorbench run --save-state`'s notes.
  void save_state(const std::string& path, const std::string& run_dir = "");

  // Writes the run directory DIR (RunDirWriter: refused when it holds a run unless `force`) as
  // `vorbench run` with the same options writes it, without figures, realtime files or wall
  // times of its own (wall_s is the trials' sum). Throws std::invalid_argument unless exactly the
  // scenario's trials were run (then trace_last and spikes_last are those of its last trial).
  void write(const std::string& dir, bool force = false, bool save_state = false);

 private:
  PreparedRun prepared_;
  std::unique_ptr<HeadBackend> backend_;
  std::unique_ptr<VorLoop> loop_;
  std::vector<TrialSummary> rows_;
  TrialTrace trace_, trace_first_;
  std::vector<float> pfpc_start_, mfvn_start_;
};

}  // namespace vorbench::experiment
