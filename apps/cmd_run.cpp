// `vorbench run SCENARIO` and `vorbench batch [SCENARIO...]`: the VOR experiment.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <mutex>
#include <thread>

#include "apps/command.h"
#include "experiment/batch.h"
#include "experiment/live_view.h"
#include "experiment/run.h"
#include "experiment/scenario.h"

namespace vorbench::app {
using namespace vorbench::experiment;  // the commands compose the experiment library
namespace {

namespace fs = std::filesystem;

struct CliRunOptions {
  std::vector<std::string> scenarios;
  std::string backend, model, out, yarp_server, robot, velocity_source, robot_profile;
  double peak_scale = 1.0;
  int trials = 0;
  std::uint64_t seed = 0;
  bool seed_set = false, realtime = false, no_plots = false, force = false;
  std::vector<std::string> sets;
  int jobs = 0;
  int flow_every = 0;
  bool video = false;
  std::vector<int> video_trials;
  std::string error_source = "encoder", flow_method = "lk";
  double flow_min_confidence = 0.5;
  int live_port = -1;  // -1: no live view
  std::string live_host = "127.0.0.1";
  double live_linger_s = 0;
  bool save_state = false;
  std::string load_state;
};

// An empty --out would silently mean the default folder (results/...), where it replaced a
// finished run: refused.
CLI::Validator non_empty_path() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return text.empty() ? "expects a folder, got an empty path. Fix: give a folder, or leave "
                              "--out out for the default (results/...)"
                            : "";
      },
      "", "");
}

void add_run_options(CLI::App* cmd, CliRunOptions* o) {
  cmd->add_option("--backend", o->backend, "kinematic | sim | yarp (default: the scenario's)");
  cmd->add_option("--model", o->model,
                  "the sim backend's head: an MJCF of `vorbench model build` (default: the "
                  "build's own model)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            return text.empty() ? "expects an MJCF file, got an empty path. Fix: give "
                                  "DIR/NAME.xml of `vorbench model build --out DIR`"
                                : "";
          },
          "", ""));
  cmd->add_option("--trials", o->trials, "number of one-period trials (1 .. 100000)")
      ->check(whole_number("a whole number of trials in [1, 100000]", 1, 100000));
  cmd->add_option_function<std::string>(
         "--seed",
         [o](const std::string& s) {
           parse_whole(s, 0, std::numeric_limits<std::uint64_t>::max(), &o->seed);
           o->seed_set = true;
         },
         "random seed (0 .. 18446744073709551615)")
      ->check(whole_number("an unsigned 64-bit seed in [0, 18446744073709551615]", 0,
                           std::numeric_limits<std::uint64_t>::max()));
  cmd->add_flag("--force", o->force,
                "replace the run already in the output directory (its files are removed first)");
  cmd->add_flag("--realtime", o->realtime, "pace to the wall clock with the RT supervisor on");
  cmd->add_option("--set", o->sets, "override a scenario key: KEY=VALUE (repeatable)");
  cmd->add_option("--yarp-server", o->yarp_server, "YARP name server HOST:PORT (yarp backend)");
  cmd->add_option("--robot", o->robot,
                  "YARP robot prefix (yarp backend; default: the robot profile's, /icub)");
  cmd->add_option("--robot-profile", o->robot_profile,
                  "yarp backend: the robot profile (default: robots/icub.yaml); the scenario's "
                  "neck amplitude and velocity are checked against it before anything moves");
  cmd->add_option("--peak-scale", o->peak_scale,
                  "scale (0, 1] on the head motion's velocities, e.g. 0.2 for a low-amplitude "
                  "dry run on a robot");
  cmd->add_option("--velocity-source", o->velocity_source,
                  "yarp backend: where joint and head velocities come from: auto (default: "
                  "stateExt:o and the gyro while they agree with the encoders' derivative), "
                  "encoders, stateext or gyro")
      ->check(CLI::IsMember({"auto", "encoders", "stateext", "gyro"}));
  cmd->add_flag("--no-plots", o->no_plots, "skip the figures");
  cmd->add_flag("--save-state", o->save_state,
                "write the learned state after the last trial to state_end.bin in the run "
                "directory (about 3.5 MB; docs/run-directory.md)");
  cmd->add_option("--load-state", o->load_state,
                  "continue from a saved state: a state_end.bin or a run directory holding one "
                  "(trial numbers go on; structural parameters must match)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            return text.empty() ? "expects a state file or a run directory, got an empty path. "
                                  "Fix: give RUN_DIR or RUN_DIR/state_end.bin"
                                : "";
          },
          "", ""));
  cmd->add_option("--flow-every", o->flow_every,
                  "measure retinal slip by optical flow on trial 1, every K-th and the last "
                  "(needs eye cameras: --backend sim)")
      ->check(non_negative_number());
  cmd->add_flag("--video", o->video,
                "write video.mp4 (the course of learning: trials 1, 10%, 25%, 50% and the last, "
                "with the MAE and gain curves) and snapshot.png (first vs last trial)");
  cmd->add_option("--video-trials", o->video_trials,
                  "the trials --video shows, e.g. 1,5,50,300 (implies --video)")
      ->delimiter(',')
      ->check(whole_number("a trial number in [1, 100000]", 1, 100000));
  cmd->add_option("--error-source", o->error_source,
                  "what teaches the IO: encoder (default) or flow (the measured slip)")
      ->check(CLI::IsMember({"encoder", "flow"}));
  cmd->add_option("--flow-method", o->flow_method, "lk (default), dis or farneback")
      ->check(CLI::IsMember({"lk", "dis", "farneback"}));
  cmd->add_option("--flow-min-confidence", o->flow_min_confidence,
                  "--error-source flow: a camera frame whose flow confidence is below this "
                  "teaches nothing (default 0.5; 0 teaches from every valid frame)")
      ->check(CLI::Range(0.0, 1.0));
}

RunOptions to_run_options(const CliRunOptions& c, const std::string& scenario) {
  RunOptions r;
  r.scenario = scenario;
  r.source_dir = VORBENCH_SOURCE_DIR;
  r.scenarios_dir = (fs::path(VORBENCH_SOURCE_DIR) / "scenarios").string();
  r.backend = c.backend;
  r.model = c.model;
  if (c.trials > 0) r.trials = c.trials;
  if (c.seed_set) r.seed = c.seed;
  r.realtime = c.realtime;
  r.sets = c.sets;
  r.plots = !c.no_plots;
  r.force = c.force;
  r.flow_every = c.flow_every;
  r.video = c.video || !c.video_trials.empty();
  r.video_trials = c.video_trials;
  r.error_source = c.error_source;
  r.flow_method = c.flow_method;
  r.flow_min_confidence = c.flow_min_confidence;
  r.save_state = c.save_state;
  r.load_state = c.load_state;
  if (!c.yarp_server.empty()) r.backend_options["yarp_server"] = c.yarp_server;
  if (!c.robot.empty()) r.backend_options["robot"] = c.robot;
  r.robot_profile = c.robot_profile;
  r.peak_scale = c.peak_scale;
  if (!c.velocity_source.empty()) r.backend_options["velocity_source"] = c.velocity_source;
  return r;
}

// Progress lines (trial n/N, ETA) on stderr, at most one per scenario per second.
class Progress {
 public:
  void operator()(const std::string& name, int done, int total, double wall_s) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& last = last_print_[name];
    if (done != total && wall_s - last < 1.0 && done > 2) return;
    last = wall_s;
    // The first trial includes the set-up (model, renderer, network): the rate is taken from the
    // trials after it, and no ETA is given until there is one.
    auto& first = first_trial_s_[name];
    if (done == 1) first = wall_s;
    if (done < 2 || done == total) {
      std::fprintf(stderr, "[%s] trial %d/%d  %.1f s elapsed%s\n", name.c_str(), done, total,
                   wall_s, done < total ? "  (includes set-up; ETA from the next trials)" : "");
      return;
    }
    const double eta = (wall_s - first) / (done - 1) * (total - done);
    std::fprintf(stderr, "[%s] trial %d/%d  %.1f s elapsed  ETA %.1f s\n", name.c_str(), done,
                 total, wall_s, eta);
  }

 private:
  std::mutex mutex_;
  std::map<std::string, double> last_print_, first_trial_s_;
};

// SIGINT and SIGTERM only store the signal (stop_signal()): the runs end interrupted at their next
// trial, with summary.json saying so. A second signal ends the process at once (RUNNING stays: the
// run reads as incomplete).
extern "C" void on_stop_signal(int signal) {
  if (stop_signal().exchange(signal) != 0) ::_exit(128 + signal);
}

}  // namespace

void install_stop_handlers() {
  struct sigaction action = {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  for (int signal : {SIGINT, SIGTERM}) ::sigaction(signal, &action, nullptr);
}

std::function<void(const std::string&, int, int, double)> run_progress() {
  auto progress = std::make_shared<Progress>();
  return [progress](const std::string& name, int done, int total, double wall_s) {
    (*progress)(name, done, total, wall_s);
  };
}

namespace {

void print_result(const RunResult& r) {
  if (r.interrupted_by) {
    std::fprintf(stderr, "[%s] INTERRUPTED: %s -> %s\n", r.scenario.c_str(), r.error.c_str(),
                 r.out_dir.empty() ? "(no run directory)" : r.out_dir.c_str());
    return;
  }
  if (!r.ok) {
    std::fprintf(stderr, "[%s] FAILED: %s\n", r.scenario.c_str(), r.error.c_str());
    return;
  }
  std::printf(
      "%-6s gain %.3f  phase %.1f deg  MAE %.2f -> %.2f deg/s (%.1f%%)  CF %.2f -> %.2f Hz  "
      "%.1fx real time  -> %s\n",
      r.scenario.c_str(), r.last.gain, r.last.phase_deg, r.first.mae_deg_s, r.last.mae_deg_s,
      r.first.mae_deg_s > 0 ? 100.0 * r.last.mae_deg_s / r.first.mae_deg_s : 0.0,
      r.first.cf_rate_hz, r.last.cf_rate_hz, r.realtime_factor, r.out_dir.c_str());
  if (!r.warning.empty())
    std::fprintf(stderr, "[%s] WARNING: %s\n", r.scenario.c_str(), r.warning.c_str());
}

const CommandRegistration kRun{
    "10-run", [](CLI::App& app) {
      auto o = std::make_shared<CliRunOptions>();
      auto* run = app.add_subcommand("run", "Run one VOR scenario and write its results directory");
      run->add_option("scenario", o->scenarios, "a name in scenarios/ (h30 ... v90) or a path")
          ->required()
          ->expected(1);
      run->add_option("--out", o->out, "output directory (default: results/<scenario>)")
          ->check(non_empty_path());
      add_run_options(run, o.get());
      run->add_option("--live", o->live_port,
                      "serve a live view of the run on http://127.0.0.1:PORT/ (default 8765; "
                      "0: any free port, printed)")
          ->expected(0, 1)
          ->default_str("8765")
          ->check(whole_number("a TCP port in [0, 65535]", 0, 65535));
      run->add_option("--live-host", o->live_host,
                      "address the live view listens on (default 127.0.0.1; anything beyond "
                      "loopback is unsafe: no authentication)");
      run->add_option("--live-linger-s", o->live_linger_s,
                      "keep the live view up this many seconds after the run (default 0)")
          ->check(non_negative_number());
      run->callback([o] {
        RunOptions r = to_run_options(*o, o->scenarios.front());
        r.out_dir = o->out;
        Progress progress;
        install_stop_handlers();
        RunResult result;
        if (o->live_port >= 0) {
          LiveViewOptions live;
          live.port = o->live_port;
          live.host = o->live_host;
          live.linger_s = o->live_linger_s;
          result = run_scenario_live(r, std::ref(progress), live, [](const LiveViewServer& s) {
            std::fprintf(stderr, "live view: %s\n", s.url().c_str());
          });
        } else {
          result = run_scenario(r, std::ref(progress));
        }
        print_result(result);
        if (!result.ok) exit_code() = result.interrupted_by ? 128 + result.interrupted_by : 1;
      });

      auto b = std::make_shared<CliRunOptions>();
      auto* batch = app.add_subcommand(
          "batch", "Run several scenarios (default: all in scenarios/) in parallel");
      batch->add_option("scenarios", b->scenarios, "scenario names or paths");
      batch->add_option("--out", b->out, "batch folder (default: results/)")
          ->check(non_empty_path());
      batch->add_option("--jobs", b->jobs, "parallel runs (default: the number of cores)")
          ->check(whole_number("a whole number of parallel runs >= 1", 1, 4096));
      add_run_options(batch, b.get());
      batch->callback([b] {
        BatchOptions o;
        o.scenarios = b->scenarios;
        o.out_dir = b->out.empty() ? (fs::path(VORBENCH_SOURCE_DIR) / "results").string() : b->out;
        o.jobs = b->jobs > 0 ? b->jobs
                             : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
        o.run = to_run_options(*b, "");
        Progress progress;
        install_stop_handlers();
        const BatchResult batch = run_batch(o, std::ref(progress));
        for (const auto& r : batch.runs) print_result(r);
        if (batch.interrupted_by) {
          std::string list;
          for (const auto& n : batch.not_started) list += (list.empty() ? "" : ", ") + n;
          std::fprintf(stderr, "batch interrupted by %s; not started: %s\n",
                       signal_name(batch.interrupted_by).c_str(),
                       list.empty() ? "none" : list.c_str());
        }
        if (!batch.video_path.empty()) std::printf("batch video: %s\n", batch.video_path.c_str());
        for (const auto& e : batch.errors) std::fprintf(stderr, "%s\n", e.c_str());
        std::printf("batch: %zu scenarios, %d failed, %.1f s wall, %d jobs -> %s\n",
                    batch.runs.size(), batch.failed(), batch.wall_s, o.jobs, o.out_dir.c_str());
        if (batch.failed()) exit_code() = batch.interrupted_by ? 128 + batch.interrupted_by : 1;
      });
    }};

}  // namespace
}  // namespace vorbench::app
