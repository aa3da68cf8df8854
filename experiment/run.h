// Running scenarios: one run (`vorbench run`) writes a run directory; a batch (`vorbench batch`)
// runs several scenarios in parallel, one failing scenario not stopping the others.
//
// A run directory (experiment/run_dir.h, written by its RunDirWriter) holds config.yaml (the
// resolved configuration: `vorbench run RUN_DIR/config.yaml` repeats the run), trials.csv,
// trace_first.csv, trace_last.csv, spikes_first.csv, spikes_last.csv,
// weights_{pfpc,mfvn}_{start,end}.npy, summary.json, realtime.csv (realtime runs), state_end.bin
// (--save-state), RUNNING
// while it is being written and the figures made by results/plot_run.py.
#pragma once

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/state_io.h"
#include "engine/vor_loop.h"
#include "experiment/backend_registry.h"
#include "experiment/run_dir.h"
#include "experiment/scenario.h"

namespace vorbench::experiment {

// What a run reports after each trial to RunOptions::on_trial (e.g. the live view,
// experiment/live_view.h). The references live only for the call.
struct TrialEvent {
  const std::string& scenario;
  int done, total;                  // trials done (1-based count) of total
  const TrialSummary& summary;      // the trial just done
  const TrialTrace& trace;          // its every step
  const SupervisorLog* supervisor;  // the RT supervisor's log so far; null unless realtime
};
using TrialObserver = std::function<void(const TrialEvent&)>;

struct RunOptions {
  std::string scenario;            // a name in scenarios/ or a path
  std::string scenarios_dir;       // default: <source>/scenarios
  std::string backend;             // overrides the scenario's backend when set
  std::string model;               // overrides the scenario's model: (sim head MJCF) when set
  BackendOptions backend_options;  // e.g. yarp_server
  std::optional<int> trials;
  std::optional<std::uint64_t> seed;
  std::string out_dir;  // default: results/<scenario name>
  bool realtime = false;
  std::vector<std::string> sets;  // KEY=VALUE
  bool plots = true;
  bool force = false;      // replace a run already in out_dir (else such a directory is refused)
  std::string source_dir;  // where results/plot_run.py lives
  // Vision (backends with eye cameras): measure the retinal slip by optical flow on trial 1,
  // every flow_every-th trial and the last (0: never); write video.mp4 of the course of learning
  // (video_trials one after another, 1-based; default 1, 10%, 25%, 50% and the last; a list
  // implies video) and snapshot.png (the first filmed trial beside the last); teach the IO from
  // the measured slip instead of the encoders.
  int flow_every = 0;
  bool video = false;
  std::vector<int> video_trials;
  std::string error_source = "encoder";  // encoder | flow
  std::string flow_method = "lk";        // lk | dis | farneback
  double flow_min_confidence = 0.5;      // RunVisionOptions::min_confidence
  double camera_fps = 30.0;
  // The learned state (engine/state_io.h): save_state writes state_end.bin into the run directory
  // after the last trial; load_state (a state file, or a run directory holding state_end.bin)
  // continues from it: its trials, time and random streams go on (the scenario's seed is unused),
  // this run's parameters and head motion apply. The run's config.yaml records the file
  // (load_state:), so that it reproduces the run.
  bool save_state = false;
  std::string load_state;
  // The yarp backend: the robot profile the scenario's motion is checked against before anything
  // moves (empty: <source>/robots/icub.yaml), and a scale (0, 1] on the head motion's velocities
  // (and so its amplitude), for a low-amplitude dry run on a robot.
  std::string robot_profile;
  double peak_scale = 1.0;
  // Called after every trial, in the run's thread (a batch calls it from several threads).
  TrialObserver on_trial;
};

struct RunResult {
  std::string scenario;
  std::string out_dir;
  bool ok = false;
  std::string error;
  TrialSummary first, last;
  double wall_s = 0, realtime_factor = 0;
  double slip_flow_first = NAN, slip_flow_last = NAN;  // mean |slip| by optical flow, deg/s
  std::string video_path;                              // empty without --video
  // Said beside the result: e.g. a real-time run that spent most of its time behind the robot's
  // clock (contingency levels 2-4, learning off), whose trials do not show what the model learns.
  std::string warning;
  int interrupted_by = 0;  // the signal that interrupted the run (0: none; see stop_signal())
};

// The signal (SIGINT, SIGTERM) that asks the runs of this process to stop, 0 while none did. A
// signal handler only stores into it (lock-free, async-signal-safe); run_scenario checks it before
// every trial and ends the run as interrupted (trials.csv up to the last trial done, summary.json
// with "status": "interrupted", RUNNING removed); a batch starts no further scenario.
std::atomic<int>& stop_signal();
// The warning of a real-time run that spent most of its time (over 50 %) at contingency levels
// 2-4 (the network behind the robot's clock, learning off); empty otherwise.
std::string realtime_behind_warning(const std::array<double, 5>& percent_at_level);

// "SIGINT", "SIGTERM", or "signal N".
std::string signal_name(int signal);

// Called after every trial: (scenario name, trials done, trials total, wall seconds so far).
using ProgressFn = std::function<void(const std::string&, int, int, double)>;

// The scenario a run of `options` plays, resolved: the file, its overrides, the options' --set,
// trials, seed, backend and load_state applied (in that order) to it and to `config` (behind
// `registry`), checked (config.validate(), the backend's name). Throws ScenarioError /
// std::invalid_argument. run_scenario starts with it; a sweep hashes its config.yaml.
Scenario resolve_scenario(const RunOptions& options, ExperimentConfig* config,
                          const ParamRegistry& registry);

// Runs one scenario and writes its directory. Never throws: failures are in RunResult.
RunResult run_scenario(const RunOptions& options, const ProgressFn& progress);

// A run's configuration, resolved and checked before anything is written: the scenario with the
// options' sets, trials, seed, backend and load_state applied (in that order, as `vorbench run`
// applies them), the parameters validated, the backend's name checked against the registered
// ones and a saved state read and checked against this run's structure. run_scenario and
// SteppedRun (experiment/stepped_run.h) start from it. Throws (ScenarioError, ParamError,
// StateFileError, std::invalid_argument) naming the file, line or key and the fix.
struct PreparedRun {
  std::unique_ptr<ExperimentConfig> config;  // on the heap: the registry points into it
  std::unique_ptr<ParamRegistry> registry;
  Scenario scenario;
  std::optional<StateFile> state;  // the state it continues from (load_state), if any
  StateProvenance provenance;      // where that state came from; first_trial 1 without one
  std::string robot_profile_file;  // yarp runs: the robot profile the motion was checked against
};
PreparedRun prepare_run(const RunOptions& options);

// The parameters of a run that differ from the defaults (summary.json's "overrides").
std::vector<std::pair<std::string, std::string>> run_overrides(const PreparedRun& run);

// The run's loop on `backend`, recording the spikes of its first and its last trial (of the
// scenario's trials, counted on from a loaded state), the loaded state restored.
std::unique_ptr<VorLoop> make_loop(const PreparedRun& run, HeadBackend& backend, bool realtime);

// The backend options of the run: `options` plus what the scenario decided (the robot profile
// its motion was checked against, the sim head model).
BackendOptions run_backend_options(const PreparedRun& run, BackendOptions options);

// What a finished run adds to its summary: the normalisations of the loop, the first and the last
// of `rows` (not empty), contingency_percent null (a realtime run fills it) and the overrides.
void add_results(RunSummary* summary, const PreparedRun& run, const VorLoop& loop,
                 const std::vector<TrialSummary>& rows);

// The summary a run of `scenario` starts with (what RUNNING says): its head motion and provenance.
RunSummary scenario_summary(const Scenario& scenario);

// The registry over an ExperimentConfig (every model parameter by dotted key).
ParamRegistry make_registry(ExperimentConfig* config);

// Makes the figures of a run directory (or a batch folder with `batch`) with matplotlib.
// Returns false (with the message) when the plotting script fails; the data files stay.
bool make_figures(const std::string& source_dir, const std::string& dir, bool batch,
                  std::string* message);

// Writes DIR/index.html, the results page of a run directory or a batch folder (and of each run
// in it): verdict per criterion, figures, videos, links to the files (results/report.py, no
// matplotlib needed). Returns false (with the message) when it fails.
bool make_report(const std::string& source_dir, const std::string& dir, std::string* message);

// Runs results/<script_name> with Debian's /usr/bin/python3 and `args`; `message` receives its
// output (stdout and stderr). Returns false when it cannot run or exits non-zero.
bool run_results_script(const std::string& source_dir, const std::string& script_name,
                        const std::vector<std::string>& args, std::string* message);

}  // namespace vorbench::experiment
