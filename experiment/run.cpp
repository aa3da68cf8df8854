#include "experiment/run.h"

#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

#include "common/atomic_file.h"
#include "common/number_format.h"
#include "engine/state_io.h"
#include "experiment/robot_profile.h"
#include "experiment/run_dir.h"
#include "experiment/scenario.h"
#if VORBENCH_WITH_VISION
#include "vision/run_vision.h"
#endif

namespace vorbench::experiment {

namespace {

// --peak-scale: every velocity of the scenario's motion (and so its positions) times k.
void scale_motion(Scenario* sc, double k) {
  sc->peak_velocity_deg_s *= k;
  HeadMotion& m = sc->motion_block;
  for (auto& s : m.sines) s.peak_velocity_deg_s *= k;
  for (auto& g : m.segments) g.velocity_deg_s *= k;
  m.noise.rms_velocity_deg_s *= k;
  m.noise_peak_deg_s *= k;
  for (auto& r : m.samples) r.velocity_deg_s *= k;
  for (auto& p : m.sample_position_deg) p *= k;
}

}  // namespace

namespace fs = std::filesystem;

ParamRegistry make_registry(ExperimentConfig* config) {
  ParamRegistry registry;
  config->register_params(registry);
  return registry;
}

RunSummary scenario_summary(const Scenario& sc) {
  RunSummary s;
  s.scenario = sc.name;
  s.plane = plane_name(sc.plane);
  s.peak_velocity_deg_s = sc.summary_peak_velocity_deg_s();
  s.frequency_hz = sc.summary_frequency_hz();
  s.motion = motion_json(sc.motion());
  s.trials = sc.trials;
  s.seed = std::to_string(sc.seed);
  s.backend = sc.backend;
  return s;
}

namespace {

#if !VORBENCH_WITH_VISION
// Without vision/ no option that needs the eye cameras' images can be honoured.
class RunVision {
 public:
  explicit RunVision(const RunOptions& o) {
    if (o.flow_every > 0 || o.video || !o.video_trials.empty() || o.error_source == "flow")
      throw std::invalid_argument(
          "--flow-every, --video and --error-source flow need the vision module, which this "
          "build leaves out. Fix: build with vision/ (OpenCV)");
  }
  bool active() const { return false; }
  double on_step(long long, int, const HeadState&, double slip, bool) { return slip; }
  double slip_latency_ms() const { return 0.0; }
  std::string teaching_warning() const { return ""; }
  void finish() {}
  const std::vector<double>& slips() const { return none_; }
  std::string write_movie(const std::string&, const std::vector<TrialSummary>&) const { return ""; }

 private:
  std::vector<double> none_;
};
#endif

#if VORBENCH_WITH_VISION
std::string write_movie(const vision::RunVision& vision, const std::string& out,
                        const std::vector<TrialSummary>& rows) {
  vision::LearningCurves curves;
  for (const TrialSummary& r : rows) {
    curves.mae_deg_s.push_back(r.mae_deg_s);
    curves.gain.push_back(r.gain);
  }
  return vision.write_movie(out, curves);
}
#else
std::string write_movie(const RunVision& vision, const std::string& out,
                        const std::vector<TrialSummary>& rows) {
  return vision.write_movie(out, rows);
}
#endif

// The state file a --load-state (or load_state:) names, absolute: the file itself, or a run
// directory's state_end.bin.
std::string resolve_state_file(const std::string& given) {
  const fs::path p = fs::absolute(given).lexically_normal();
  if (!fs::is_directory(p)) return p.string();
  const fs::path file = p / run_file::kStateEnd;
  if (!fs::exists(file))
    throw StateFileError(p.string(), "is a folder without " + std::string(run_file::kStateEnd) +
                                         " (its run did not save its state). Fix: give a run "
                                         "directory of a run made with --save-state, or a state "
                                         "file");
  return file.string();
}

}  // namespace

bool run_results_script(const std::string& source_dir, const std::string& script_name,
                        const std::vector<std::string>& args, std::string* message) {
  const std::string script = (fs::path(source_dir) / "results" / script_name).string();
  if (!fs::exists(script)) {
    *message = "plotting script " + script + " not found";
    return false;
  }
  // Debian's interpreter, which has python3-matplotlib (another python3 may come first on PATH).
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  auto quoted = [](const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  std::string cmd = python;
  for (const std::string* part : {&script}) cmd.append(1, ' ').append(quoted(*part));
  for (const auto& a : args) cmd.append(1, ' ').append(quoted(a));
  cmd.append(" 2>&1");
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) {
    *message = "cannot run " + python;
    return false;
  }
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  const int status = ::pclose(pipe);
  *message = out;
  return status == 0;
}

bool make_figures(const std::string& source_dir, const std::string& dir, bool batch,
                  std::string* message) {
  if (run_results_script(source_dir, batch ? "plot_batch.py" : "plot_run.py", {dir}, message))
    return true;
  *message = "figures for " + dir + " failed: " + *message;
  return false;
}

bool make_report(const std::string& source_dir, const std::string& dir, std::string* message) {
  if (run_results_script(source_dir, "report.py", {dir}, message)) return true;
  *message = "results page for " + dir + " failed: " + *message;
  return false;
}

std::atomic<int>& stop_signal() {
  static std::atomic<int> signal{0};
  static_assert(std::atomic<int>::is_always_lock_free);
  return signal;
}

std::string realtime_behind_warning(const std::array<double, 5>& percent_at_level) {
  const double behind = percent_at_level[2] + percent_at_level[3] + percent_at_level[4];
  if (!(behind > 50.0)) return "";
  char text[400];
  std::snprintf(text, sizeof text,
                "the network was behind the robot's clock for %.1f %% of the run (contingency "
                "levels 2-4: learning off; levels 0-1 %.1f %%), so these trials do not show what "
                "the model learns. Fix: give the run a core of its own (the machine was loaded), "
                "see realtime.png",
                behind, percent_at_level[0] + percent_at_level[1]);
  return text;
}

std::string signal_name(int signal) {
  if (signal == SIGINT) return "SIGINT";
  if (signal == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signal);
}

Scenario resolve_scenario(const RunOptions& o, ExperimentConfig* config,
                          const ParamRegistry& registry) {
  Scenario sc = load_scenario(o.scenario, o.scenarios_dir, registry);
  for (const auto& s : o.sets) apply_set(sc, s, registry);
  if (o.trials) apply_set(sc, "trials=" + std::to_string(*o.trials), registry, "--trials");
  if (o.seed) apply_set(sc, "seed=" + std::to_string(*o.seed), registry, "--seed");
  if (!o.backend.empty()) apply_set(sc, "backend=" + o.backend, registry, "--backend");
  if (!o.load_state.empty()) apply_set(sc, "load_state=" + o.load_state, registry, "--load-state");
  if (!o.model.empty()) apply_set(sc, "model=" + o.model, registry, "--model");
  apply_overrides(sc, registry);
  config->validate();
  check_backend(sc, backend_names());  // before the run directory is touched
  if (!(o.peak_scale > 0 && o.peak_scale <= 1)) {
    throw std::invalid_argument("--peak-scale " + format_number(o.peak_scale) +
                                ": must be in (0, 1]. Fix: e.g. --peak-scale 0.2 for a dry run");
  }
  if (o.peak_scale != 1.0) scale_motion(&sc, o.peak_scale);
  if (!sc.model.empty()) {
    const std::string at = sc.model_file.empty() ? sc.file : sc.model_file;
    if (sc.backend != "sim")
      throw ScenarioError(at, sc.model_line, "model",
                          "a head model is for the sim backend; this run's backend is '" +
                              sc.backend + "'. Fix: add --backend sim, or leave the model out");
    sc.model = fs::absolute(sc.model).lexically_normal().string();
    if (!fs::is_regular_file(sc.model))
      throw ScenarioError(at, sc.model_line, "model",
                          "the head model '" + sc.model +
                              "' does not exist. Fix: build one with `vorbench model build "
                              "--urdf URDF --out DIR` and give DIR/NAME.xml");
  }
  return sc;
}

PreparedRun prepare_run(const RunOptions& o) {
  PreparedRun p;
  p.config = std::make_unique<ExperimentConfig>();
  p.registry = std::make_unique<ParamRegistry>(make_registry(p.config.get()));
  Scenario& sc = p.scenario;
  sc = resolve_scenario(o, p.config.get(), *p.registry);
  // On a robot, the motion is checked against the robot's profile before anything moves.
  if (sc.backend == "yarp") {
    const std::string profile_file =
        o.robot_profile.empty() ? (fs::path(o.source_dir) / "robots" / "icub.yaml").string()
                                : o.robot_profile;
    const RobotProfile profile = load_robot_profile(profile_file);
    check_motion_against_profile(profile, sc.motion(), sc.file.empty() ? sc.name : sc.file);
    p.robot_profile_file = profile_file;
  }
  // A saved state is read and checked against this run's structure before the run directory
  // is touched: a refused state leaves nothing behind.
  if (!sc.load_state.empty()) {
    if (o.flow_every > 0 || o.video || !o.video_trials.empty() || o.error_source == "flow")
      throw std::invalid_argument(
          "--load-state does not go with --flow-every, --video or --error-source flow yet "
          "(they count trials from 1). Fix: leave those options out of the continued run");
    sc.load_state = resolve_state_file(sc.load_state);
    p.state = read_state_file(sc.load_state);
    check_structure(sc.load_state, p.state->header, structural_parameters(*p.config));
    const std::string done = p.state->header.note("trials_done");
    if (done.empty() || done.find_first_not_of("0123456789") != std::string::npos ||
        done.size() > 9)
      throw StateFileError(sc.load_state, "records no trial count. Fix: save the state again");
    p.provenance.loaded_from = sc.load_state;
    p.provenance.source_run = p.state->header.note("run_dir");
    p.provenance.first_trial = std::stoi(done) + 1;
  }
  return p;
}

std::vector<std::pair<std::string, std::string>> run_overrides(const PreparedRun& run) {
  ExperimentConfig defaults;
  return changed_parameters(*run.registry, make_registry(&defaults));
}

BackendOptions run_backend_options(const PreparedRun& run, BackendOptions options) {
  if (!run.robot_profile_file.empty()) options["robot_profile"] = run.robot_profile_file;
  if (!run.scenario.model.empty()) options["sim_model"] = run.scenario.model;
  return options;
}

std::unique_ptr<VorLoop> make_loop(const PreparedRun& run, HeadBackend& backend, bool realtime) {
  const Scenario& sc = run.scenario;
  auto loop = std::make_unique<VorLoop>(*run.config, sc.motion(), backend, sc.seed, realtime,
                                        run.provenance.first_trial - 1 + sc.trials);
  if (run.state) loop->load_state(sc.load_state, *run.state);
  return loop;
}

void add_results(RunSummary* summary, const PreparedRun& run, const VorLoop& loop,
                 const std::vector<TrialSummary>& rows) {
  summary->error_full_scale_deg_s = loop.error_full_scale_deg_s();
  summary->decoder_deg_s_per_spike = loop.decoder_alpha_deg_s_per_spike();
  summary->first = trial_metrics(rows.front());
  summary->last = trial_metrics(rows.back());
  summary->contingency_percent.emplace();  // null unless realtime
  summary->overrides = run_overrides(run);
}

RunResult run_scenario(const RunOptions& o, const ProgressFn& progress) {
  RunResult result;
  std::vector<TrialSummary> rows;  // outside the try: kept when the run fails
  result.scenario = o.scenario;
  std::unique_ptr<HeadBackend> backend;
  std::optional<RunDirWriter> files;
  RunSummary summary;  // filled in as the run goes
  // trials.csv's motion columns (slip ratio, per-component gain and phase): every motion but
  // the sinusoid, whose trials.csv stays as it always was.
  bool motion_columns = false;
  try {
    PreparedRun prepared = prepare_run(o);
    const ExperimentConfig& config = *prepared.config;
    const ParamRegistry& registry = *prepared.registry;
    const Scenario& sc = prepared.scenario;
    const std::optional<StateFile>& state = prepared.state;
    StateProvenance& provenance = prepared.provenance;
    motion_columns = sc.motion().kind != MotionKind::kSinusoid;
#if VORBENCH_WITH_VISION
    if (!o.video_trials.empty()) vision::select_video_trials(sc.trials, o.video_trials);  // throws
#endif
    result.scenario = sc.name;
    const std::string out =
        o.out_dir.empty() ? (fs::path(o.source_dir) / "results" / sc.name).string() : o.out_dir;

    summary = scenario_summary(sc);
    summary.realtime = o.realtime;
    if (state) summary.state = provenance;
    files.emplace(out, summary, o.force);
    result.out_dir = out;
    files->write_config(scenario_config_yaml(sc, registry));

    // A robot's side of the run is recorded in yarpdatadumper's layout (replayable with YARP's
    // tools, importable with `vorbench import`).
    BackendOptions backend_options = run_backend_options(prepared, o.backend_options);
    if (sc.backend == "yarp" && !backend_options.count("record_dir"))
      backend_options["record_dir"] = files->path(run_file::kYarpSession);
    backend = make_backend(sc.backend, backend_options);
    const bool realtime = o.realtime || backend->wall_clock();
    summary.realtime = realtime;
    const std::unique_ptr<VorLoop> made = make_loop(prepared, *backend, realtime);
    VorLoop& loop = *made;
    if (o.error_source == "flow" && config.loop.visual_gain != 1.0 && !loop.surround_moves())
      throw std::invalid_argument(
          "--error-source flow with loop.visual_gain=" + format_number(config.loop.visual_gain) +
          ": the " + sc.backend +
          " backend cannot move a visual surround, so the cameras would not see the paradigm's "
          "world. Fix: --backend sim, or --error-source encoders");
#if VORBENCH_WITH_VISION
    vision::RunVisionOptions vo;
    vo.flow_every = o.flow_every;
    vo.video = o.video || !o.video_trials.empty();
    vo.video_trials = o.video_trials;
    vo.error_source = o.error_source;
    vo.flow_method = o.flow_method;
    vo.min_confidence = o.flow_min_confidence;
    vo.camera_fps = o.camera_fps;
    vo.plane = sc.plane;
    vo.trials = sc.trials;
    vo.trial_s = sc.motion().trial_s();
    vo.step_s = config.loop.step_ms * 1e-3;
    vision::RunVision vision(vo, *backend);
#else
    RunVision vision(o);
#endif
    loop.set_slip_latency_ms(vision.slip_latency_ms());
    if (vision.active())
      loop.slip_hook = [&vision, &loop](long long k, int trial, const HeadState& st, double slip) {
        return vision.on_step(k, trial, st, slip, loop.quick_phase_marked());
      };
    const std::vector<double>* slips = vision.active() ? &vision.slips() : nullptr;
    loop.network().write_weight_snapshots(files->path(run_file::kWeightsPfpcStart),
                                          files->path(run_file::kWeightsMfvnStart));

    TrialTrace trace;
    const auto t0 = std::chrono::steady_clock::now();
    for (int n = 0; n < sc.trials; ++n) {
      if (const int signal = stop_signal().load()) {
        result.interrupted_by = signal;
        throw std::runtime_error("interrupted by " + signal_name(signal) + " after " +
                                 std::to_string(n) + " of " + std::to_string(sc.trials) +
                                 " trials");
      }
      rows.push_back(loop.run_trial(&trace));
      if (n == 0) files->write_trace(run_file::kTraceFirst, trace);
      if (n == sc.trials - 1) files->write_trace(run_file::kTraceLast, trace);
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      // Partial results survive an interrupted run.
      if ((n + 1) % 25 == 0 || n + 1 == sc.trials)
        files->write_trials(rows, slips, motion_columns, true);
      if (progress) progress(sc.name, n + 1, sc.trials, wall);
      if (o.on_trial)
        o.on_trial({sc.name, n + 1, sc.trials, rows.back(), trace,
                    realtime ? &loop.supervisor_log() : nullptr});
    }
    loop.stop();
    vision.finish();
    if (slips) {
      files->write_trials(rows, slips, motion_columns, true);
      result.slip_flow_first = vision.slips().front();
      result.slip_flow_last = vision.slips().back();
    }
    result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double simulated_s = sc.trials * loop.steps_per_trial() * config.loop.step_ms * 1e-3;
    result.realtime_factor = simulated_s / result.wall_s;
    result.first = rows.front();
    result.last = rows.back();

    files->write_spikes(run_file::kSpikesFirst, loop.raster_first());
    files->write_spikes(run_file::kSpikesLast, loop.raster_last());
    loop.network().write_weight_snapshots(files->path(run_file::kWeightsPfpcEnd),
                                          files->path(run_file::kWeightsMfvnEnd));
    if (o.save_state) {
      loop.save_state(
          files->path(run_file::kStateEnd),
          {{"run_dir", fs::absolute(out).lexically_normal().string()}, {"scenario", sc.name}});
      provenance.saved = run_file::kStateEnd;
    }
    if (state || o.save_state) summary.state = provenance;

    add_results(&summary, prepared, loop, rows);
    summary.realtime_factor = result.realtime_factor;
    summary.wall_s = result.wall_s;
    if (realtime) {
      files->write_realtime(loop.supervisor_log());
      const auto pct = loop.supervisor_log().percent_at_level();
      summary.contingency_percent->assign(pct.begin(), pct.end());
      summary.steps_within_rt_bounds = loop.supervisor_log().fraction_within_bounds();
      summary.rtgap_ms = loop.effective_supervisor().rtgap_ms;
      result.warning = realtime_behind_warning(pct);
    }
    if (const std::string w = vision.teaching_warning(); !w.empty())
      result.warning += (result.warning.empty() ? "" : "; ") + w;
    if (slips) summary.slip_flow_deg_s = SlipFlow{result.slip_flow_first, result.slip_flow_last};
    summary.error_source = o.error_source;
    files->finish(summary);

    result.ok = true;
    try {
      result.video_path = write_movie(vision, out, rows);
    } catch (const std::exception& e) {
      result.ok = false;  // the run's other outputs are kept
      result.error = std::string("video: ") + e.what();
    }
    if (o.plots) {
      std::string message;
      if (!make_figures(o.source_dir, out, false, &message)) {
        result.ok = false;
        result.error += (result.error.empty() ? "" : "; ") + message;
      }
    }
  } catch (const std::exception& e) {
    if (backend) backend->stop();
    result.ok = false;
    result.error = e.what();
    // Keep what the run did: the trials so far and a summary saying why it ended (only in a
    // directory this run claimed).
    if (files) {
      try {
        if (!rows.empty()) files->write_trials(rows, nullptr, motion_columns, true);
        RunSummary failed = summary;
        failed.trials_done = static_cast<int>(rows.size());
        if (result.interrupted_by)
          failed.interrupted_by = signal_name(result.interrupted_by);
        else
          failed.error = result.error;
        files->finish(failed);
      } catch (const std::exception&) {
      }
    }
  }
  if (std::string message; files && !make_report(o.source_dir, files->dir(), &message)) {
    result.ok = false;
    result.error += (result.error.empty() ? "" : "; ") + message;
  }
  return result;
}

}  // namespace vorbench::experiment
