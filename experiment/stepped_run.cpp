#include "experiment/stepped_run.h"

#include <filesystem>
#include <stdexcept>

#include "common/atomic_file.h"

namespace vorbench::experiment {

namespace fs = std::filesystem;

SteppedRun::SteppedRun(const RunOptions& options) : prepared_(prepare_run(options)) {
  if (options.flow_every > 0 || options.video || !options.video_trials.empty() ||
      options.error_source != "encoder" || options.realtime)
    throw std::invalid_argument(
        "a stepped run has no eye-camera options (flow_every, video, error_source flow) and no "
        "realtime. Fix: use `vorbench run` for those");
  backend_ = make_backend(prepared_.scenario.backend,
                          run_backend_options(prepared_, options.backend_options));
  loop_ = make_loop(prepared_, *backend_, backend_->wall_clock());
  pfpc_start_ = loop_->network().pfpc_weight_snapshot();
  mfvn_start_ = loop_->network().mfvn_weight_snapshot();
}

SteppedRun::~SteppedRun() {
  if (backend_) backend_->stop();  // the joints stop on every exit path
}

const TrialSummary& SteppedRun::run_trial() {
  rows_.push_back(loop_->run_trial(&trace_));
  if (rows_.size() == 1) trace_first_ = trace_;
  return rows_.back();
}

std::string SteppedRun::trials_csv() const {
  return experiment::trials_csv(rows_, nullptr,
                                prepared_.scenario.motion().kind != MotionKind::kSinusoid, true);
}

void SteppedRun::save_state(const std::string& path, const std::string& run_dir) {
  StateNotes notes;
  if (!run_dir.empty()) notes.emplace_back("run_dir", fs::absolute(run_dir).lexically_normal());
  notes.emplace_back("scenario", prepared_.scenario.name);
  loop_->save_state(path, notes);
}

void SteppedRun::write(const std::string& dir, bool force, bool save_state) {
  const Scenario& sc = prepared_.scenario;
  if (static_cast<int>(rows_.size()) != sc.trials)
    throw std::invalid_argument(
        "the run has done " + std::to_string(rows_.size()) + " trials, its scenario " +
        std::to_string(sc.trials) + ": its run directory would not be what `vorbench run` " +
        "writes. Fix: run exactly the scenario's trials (or set trials= when making it)");
  RunSummary summary = scenario_summary(sc);
  summary.realtime = backend_->wall_clock();
  if (prepared_.state) summary.state = prepared_.provenance;
  RunDirWriter files(dir, summary, force);
  files.write_config(scenario_config_yaml(sc, *prepared_.registry));
  const auto n_pc = static_cast<std::size_t>(loop_->network().pfpc().n_pc());
  const auto n_vn = static_cast<std::size_t>(loop_->network().mfvn().n_vn());
  write_npy_atomically(files.path(run_file::kWeightsPfpcStart), pfpc_start_.data(),
                       pfpc_start_.size() / n_pc, n_pc);
  write_npy_atomically(files.path(run_file::kWeightsMfvnStart), mfvn_start_.data(),
                       mfvn_start_.size() / n_vn, n_vn);
  files.write_trace(run_file::kTraceFirst, trace_first_);
  files.write_trace(run_file::kTraceLast, trace_);
  files.write_trials(rows_, nullptr, sc.motion().kind != MotionKind::kSinusoid, true);
  files.write_spikes(run_file::kSpikesFirst, loop_->raster_first());
  files.write_spikes(run_file::kSpikesLast, loop_->raster_last());
  loop_->network().write_weight_snapshots(files.path(run_file::kWeightsPfpcEnd),
                                          files.path(run_file::kWeightsMfvnEnd));
  StateProvenance provenance = prepared_.provenance;
  if (save_state) {
    this->save_state(files.path(run_file::kStateEnd), dir);
    provenance.saved = run_file::kStateEnd;
  }
  if (prepared_.state || save_state) summary.state = provenance;
  add_results(&summary, prepared_, *loop_, rows_);
  double wall_s = 0;
  for (const TrialSummary& r : rows_) wall_s += r.wall_s;
  summary.wall_s = wall_s;
  summary.realtime_factor = sc.trials * loop_->steps_per_trial() * prepared_.config->loop.step_ms *
                            1e-3 / std::max(wall_s, 1e-9);
  summary.error_source = "encoder";
  files.finish(summary);
}

}  // namespace vorbench::experiment
