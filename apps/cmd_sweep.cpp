// `vorbench sweep SPEC --out DIR` (local or Slurm executor), `sweep status DIR`, `sweep report
// DIR` and `sweep task DIR INDEX` (one run of the manifest; what both executors start).
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "apps/command.h"
#include "experiment/run.h"
#include "experiment/sweep.h"

namespace vorbench::app {
using namespace vorbench::experiment;
namespace {

namespace fs = std::filesystem;

std::string scenarios_dir() { return (fs::path(VORBENCH_SOURCE_DIR) / "scenarios").string(); }

bool on_path(const std::string& program) {
  int status = 0;
  shell("command -v " + program + " >/dev/null", &status);
  return status == 0;
}

// sweep.csv, then sweep.md and the figures (results/plot_sweep.py).
int report(const std::string& dir) {
  const SweepManifest m = read_manifest(dir);
  const int complete = write_sweep_csv(dir);
  std::printf("sweep report: %d of %zu runs complete -> %s/sweep.csv\n", complete, m.runs.size(),
              dir.c_str());
  std::string message;
  if (!run_results_script(VORBENCH_SOURCE_DIR, "plot_sweep.py", {dir}, &message)) {
    std::fprintf(stderr, "sweep report: sweep.md and figures failed: %s\n", message.c_str());
    return 1;
  }
  std::fputs(message.c_str(), stdout);
  return 0;
}

struct CliSweep {
  std::string spec, out, executor = "local";
  int jobs = 0;
  bool dry_run = false, plots = false;
  std::string partition, time, mem, account;
  int max_parallel = -1;
  std::vector<std::string> sbatch_args;
  std::string dir;
  int index = 0;
};

// N tasks at a time as child processes (`vorbench sweep task DIR I`, output in logs/), with the
// whole sweep's progress and ETA on stderr.
int run_local(const std::string& dir, const SweepManifest& m, const std::vector<int>& todo,
              int jobs, bool plots) {
  const std::string binary = self_binary();
  const std::size_t skipped = m.runs.size() - todo.size();
  std::fprintf(stderr, "sweep: %zu runs, %zu complete (skipped), %zu to run, %d at a time\n",
               m.runs.size(), skipped, todo.size(), jobs);
  std::map<pid_t, int> children;  // pid -> index
  std::size_t next = 0, finished = 0;
  std::vector<int> failed;
  bool stopping = false;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  double last_print = -1e9;
  auto print_progress = [&](bool force) {
    const double t = elapsed();
    if (!force && t - last_print < 10.0) return;
    last_print = t;
    // The rate of the runs finished so far (N at a time): no ETA before the first has finished.
    std::string eta = "ETA after the first run";
    if (finished > 0) {
      char buf[64];
      std::snprintf(
          buf, sizeof buf, "ETA %.0f s",
          t / static_cast<double>(finished) * static_cast<double>(todo.size() - finished));
      eta = buf;
    }
    std::fprintf(stderr,
                 "[sweep] %zu/%zu runs finished (%zu failed), %zu running, %.1f s elapsed, %s\n",
                 finished, todo.size(), failed.size(), children.size(), t, eta.c_str());
  };
  // Until every run has ended, or (stopping) every running one has.
  while ((!stopping && next < todo.size()) || !children.empty()) {
    if (stop_signal().load() && !stopping) {
      stopping = true;  // the children end their runs interrupted; nothing more starts
      for (const auto& c : children) ::kill(c.first, SIGTERM);
    }
    while (!stopping && children.size() < static_cast<std::size_t>(jobs) && next < todo.size()) {
      const int index = todo[next++];
      char name[32];
      std::snprintf(name, sizeof name, "%04d.log", index);
      const std::string log = (fs::path(dir) / "logs" / name).string();
      const std::string index_text = std::to_string(index);
      const pid_t pid = ::fork();
      if (pid == 0) {
        const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
          ::dup2(fd, 1);
          ::dup2(fd, 2);
        }
        if (plots)
          ::execl(binary.c_str(), "vorbench", "sweep", "task", dir.c_str(), index_text.c_str(),
                  "--plots", static_cast<char*>(nullptr));
        else
          ::execl(binary.c_str(), "vorbench", "sweep", "task", dir.c_str(), index_text.c_str(),
                  static_cast<char*>(nullptr));
        ::_exit(127);
      }
      if (pid < 0) {
        failed.push_back(index);
        ++finished;
        continue;
      }
      children[pid] = index;
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0 && children.count(pid)) {
      const int index = children[pid];
      children.erase(pid);
      ++finished;
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        failed.push_back(index);
        std::fprintf(stderr, "[sweep] run %d (%s) failed: see %s/logs/%04d.log\n", index,
                     m.runs[static_cast<std::size_t>(index)].dir.c_str(), dir.c_str(), index);
      }
      print_progress(true);
      continue;
    }
    print_progress(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::printf("sweep: %zu runs run, %zu failed, %zu skipped, %.1f s wall, %d jobs -> %s\n",
              finished, failed.size(), skipped, elapsed(), jobs, dir.c_str());
  if (stopping) {
    std::fprintf(stderr,
                 "sweep interrupted by %s: %zu runs not started; start the sweep again "
                 "to resume it\n",
                 signal_name(stop_signal().load()).c_str(), todo.size() - next);
    return 128 + stop_signal().load();
  }
  const int report_status = report(dir);
  return failed.empty() ? report_status : 1;
}

int run_slurm(const std::string& dir, const SweepSpec& spec, const std::vector<int>& todo,
              bool dry_run) {
  if (todo.empty()) {
    std::printf("sweep: every run is complete; nothing submitted\n");
    return report(dir);
  }
  const std::string submit = write_slurm_scripts(dir, spec, todo, self_binary());
  const std::string array = slurm_array_spec(todo, spec.slurm.max_parallel);
  if (dry_run) {
    std::printf(
        "sweep: %zu runs (--array=%s); scripts written, nothing submitted. Submit with\n"
        "  bash %s\n",
        todo.size(), array.c_str(), submit.c_str());
    return 0;
  }
  if (!on_path("sbatch"))
    throw std::runtime_error(
        "--executor slurm: sbatch is not on PATH, so nothing was submitted (the scripts are in " +
        fs::path(submit).parent_path().string() +
        "). Fix: run on a Slurm submit host, or give --dry-run and submit them there");
  int status = 0;
  const std::string out = shell("bash '" + submit + "'", &status);
  if (status != 0)
    throw std::runtime_error("--executor slurm: " + submit + " failed: " + out +
                             " Fix: check the slurm options (partition, time, mem, account)");
  std::printf("sweep: %zu runs submitted (--array=%s): %s", todo.size(), array.c_str(),
              out.c_str());
  return 0;
}

// What squeue (and sacct, where accounting runs) say of the sweep's submitted jobs.
void print_queue(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "slurm" / "jobs");
  std::string ids;
  for (std::string word, line; std::getline(in, line);) {
    std::istringstream l(line);
    for (std::string what; l >> what >> word;) ids += (ids.empty() ? "" : ",") + word;
  }
  if (ids.empty()) return;
  int status = 0;
  if (on_path("squeue")) {
    const std::string out = shell("squeue -h -r -j " + ids + " -o '%i %T'", &status);
    if (status != 0) {
      std::printf("squeue: failed (is SLURM_CONF set?): %s\n",
                  out.substr(0, out.find('\n')).c_str());
      return;
    }
    std::map<std::string, int> states;
    std::istringstream l(out);
    for (std::string id, state; l >> id >> state;) ++states[state];
    std::printf("squeue (jobs %s):", ids.c_str());
    if (states.empty()) std::printf(" none queued or running");
    for (const auto& [state, n] : states) std::printf(" %s %d", state.c_str(), n);
    std::printf("\n");
  }
  if (on_path("sacct")) {
    const std::string out = shell("sacct -n -X -P -j " + ids + " -o JobID,State", &status);
    if (status != 0) {
      std::printf("sacct: not available here (no accounting)\n");
      return;
    }
    std::map<std::string, int> states;
    std::istringstream l(out);
    for (std::string line; std::getline(l, line);)
      if (const auto bar = line.find('|'); bar != std::string::npos)
        ++states[line.substr(bar + 1, line.find(' ', bar) - bar - 1)];
    std::printf("sacct:");
    for (const auto& [state, n] : states) std::printf(" %s %d", state.c_str(), n);
    std::printf("\n");
  }
}

const CommandRegistration kSweep{
    "15-sweep", [](CLI::App& app) {
      auto o = std::make_shared<CliSweep>();
      auto* sweep = app.add_subcommand(
          "sweep",
          "Parameter and seed sweeps: a SPEC's runs, locally or on Slurm (docs/sweeps.md)");
      sweep->add_option("spec", o->spec, "the sweep file (e.g. sweeps/example.yaml)");
      sweep->add_option("--out", o->out, "the sweep folder (a new one, or one to resume)");
      sweep->add_option("--executor", o->executor, "local (default) or slurm")
          ->check(CLI::IsMember({"local", "slurm"}));
      sweep->add_option("--jobs", o->jobs, "local: runs at a time (default: the number of cores)")
          ->check(whole_number("a whole number of parallel runs >= 1", 1, 4096));
      sweep->add_flag("--dry-run", o->dry_run,
                      "slurm: write the scripts (slurm/submit.sh) without submitting them");
      sweep->add_flag("--plots", o->plots, "make every run's figures (default: none)");
      sweep->add_option("--partition", o->partition, "slurm: the partition (replaces SPEC's)");
      sweep->add_option("--time", o->time, "slurm: each task's time limit, e.g. 00:30:00");
      sweep->add_option("--mem", o->mem, "slurm: each task's memory, e.g. 2G");
      sweep->add_option("--account", o->account, "slurm: the account to charge");
      sweep
          ->add_option("--max-parallel", o->max_parallel,
                       "slurm: tasks at a time (the array's %K; 0: no limit)")
          ->check(whole_number("a whole number of tasks in [0, 100000]", 0, 100000));
      sweep->add_option("--sbatch-arg", o->sbatch_args,
                        "slurm: one more sbatch option, e.g. --sbatch-arg=--qos=low (repeatable)");
      sweep->require_subcommand(0, 1);

      auto* status = sweep->add_subcommand("status",
                                           "Count a sweep's runs: done, running, "
                                           "failed, pending (and what Slurm says)");
      status->add_option("dir", o->dir, "the sweep folder")->required();
      status->callback([o] {
        const SweepManifest m = read_manifest(o->dir);
        std::map<SweepRunState, std::vector<std::string>> by_state;
        for (const auto& run : m.runs) by_state[sweep_run_state(o->dir, run)].push_back(run.dir);
        std::printf("sweep %s: %zu runs:", o->dir.c_str(), m.runs.size());
        for (auto s : {SweepRunState::kDone, SweepRunState::kRunning, SweepRunState::kFailed,
                       SweepRunState::kPending})
          std::printf(" %s %zu", sweep_run_state_name(s), by_state[s].size());
        std::printf("\n");
        for (const auto& d : by_state[SweepRunState::kFailed])
          std::printf("failed: %s\n", d.c_str());
        print_queue(o->dir);
      });

      auto* rep = sweep->add_subcommand(
          "report", "sweep.csv (one row per run), sweep.md (over seeds) and the figures");
      rep->add_option("dir", o->dir, "the sweep folder")->required();
      rep->callback([o] { exit_code() = report(o->dir); });

      auto* task = sweep->add_subcommand("task",
                                         "Run one line of a sweep's manifest (what the "
                                         "executors start; a complete run is left as is)");
      task->add_option("dir", o->dir, "the sweep folder")->required();
      task->add_option("index", o->index, "the manifest line (0-based; Slurm's array index)")
          ->required()
          ->check(whole_number("a manifest index >= 0", 0, 100000000));
      task->add_flag("--plots", o->plots, "make the run's figures");
      task->callback([o] {
        RunOptions base;
        base.source_dir = VORBENCH_SOURCE_DIR;
        base.scenarios_dir = scenarios_dir();
        base.plots = o->plots;
        install_stop_handlers();
        const RunResult r = run_sweep_task(o->dir, o->index, base, run_progress());
        if (r.ok) {
          std::printf("sweep task %d: %s -> %s\n", o->index,
                      r.error.empty() ? "complete" : r.error.c_str(), r.out_dir.c_str());
          return;
        }
        std::fprintf(stderr, "sweep task %d %s: %s\n", o->index,
                     r.interrupted_by ? "INTERRUPTED" : "FAILED", r.error.c_str());
        exit_code() = r.interrupted_by ? 128 + r.interrupted_by : 1;
      });

      sweep->callback([o, sweep] {
        if (!sweep->get_subcommands().empty()) return;
        if (o->spec.empty() || o->out.empty())
          throw std::invalid_argument(
              "sweep: give a SPEC and --out DIR (or `sweep status|report DIR`). Fix: e.g. "
              "vorbench sweep sweeps/example.yaml --out results/sweep-example");
        SweepSpec spec = load_sweep_spec(o->spec, scenarios_dir());
        if (!o->partition.empty()) spec.slurm.partition = o->partition;
        if (!o->time.empty()) spec.slurm.time = o->time;
        if (!o->mem.empty()) spec.slurm.mem = o->mem;
        if (!o->account.empty()) spec.slurm.account = o->account;
        if (o->max_parallel >= 0) spec.slurm.max_parallel = o->max_parallel;
        for (const auto& a : o->sbatch_args) spec.slurm.extra.push_back(a);
        const std::string dir = fs::absolute(o->out).lexically_normal().string();
        const SweepManifest m = prepare_sweep(spec, scenarios_dir(), dir);
        std::vector<int> todo;
        for (const auto& run : m.runs) {
          const SweepRunState s = sweep_run_state(dir, run);
          if (s == SweepRunState::kRunning)
            throw std::runtime_error("sweep: run " + run.dir +
                                     " is being written by another process. Fix: wait for it "
                                     "(vorbench sweep status " +
                                     dir + ")");
          if (s != SweepRunState::kDone) todo.push_back(run.index);
        }
        if (o->executor == "slurm") {
          exit_code() = run_slurm(dir, spec, todo, o->dry_run);
          return;
        }
        const int jobs = o->jobs > 0
                             ? o->jobs
                             : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
        install_stop_handlers();
        exit_code() = run_local(dir, m, todo, jobs, o->plots);
      });
    }};

}  // namespace
}  // namespace vorbench::app
