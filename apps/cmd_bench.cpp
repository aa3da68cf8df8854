// `vorbench bench`: the engine benchmark of the full network on one thread (both STDP rules on,
// MF driven by a 1 Hz, 150 deg/s head velocity, IO by the matching error of still eyes). Prints
// per-population firing rates, a time breakdown by component, the process's CPU time and the
// machine's load average beside the wall time (a loaded machine shows as wall well above CPU),
// the counted work (synaptic deliveries, cell sub-steps) and the time per unit, then
// `cpu_realtime_factor: Y` (simulated seconds per CPU second) and, last, `realtime_factor: X`
// (simulated seconds per wall second). When the passes' wall times differ by more than
// --max-spread (20%), it prints the passes and `NO HEADLINE: ...` instead of the two factors and
// exits 1. `--set network.scale=N` benchmarks the network N times the paper's size.
//
// `vorbench bench --against OTHER`: the same benchmark of this binary and of another vorbench
// binary (say a build of the release before), as child processes one after the other in
// alternating order, --rounds times; per round the least CPU and the least wall of each, their
// ratios other / this, and whether the two engines gave the same spike counts and mean weights
// to the last bit. Last lines `cpu_speedup: A-B` and `wall_speedup: C-D` over the rounds whose
// passes agree within --max-spread. On a shared machine only binaries run alternately compare.
//
// `vorbench bench --realtime`: the RT supervisor against the wall clock (the measurement that
// cannot be a test, since it depends on the machine's load): realtime runs of a small network
// with injected work, with and without the supervisor; prints the steps within 0 <= gap <= rtgap
// and the time at each contingency level, and, last, `steps_within_bounds_percent: Z`.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "apps/command.h"
#include "common/param_registry.h"
#include "engine/kinematic_backend.h"
#include "engine/network.h"
#include "engine/vor_loop.h"

namespace vorbench::app {
namespace {

struct BenchOptions {
  double seconds = 30.0;
  double peak_deg_s = 150.0;
  std::uint64_t seed = 1;
  double dt_ms = 0.0;  // 0: the network's default
  int repeat = 5;
  double max_spread_percent = 20.0;  // passes further apart than this: no headline figure
  std::vector<std::string> sets;     // --set KEY=VALUE, applied to the NetworkParams in order
  // --realtime: the RT supervisor benchmark.
  bool realtime = false;
  int trials = 3;
  double learning_load_us = 200.0, propagation_load_us = 100.0;
  // --against: another vorbench binary, benchmarked alternately with this one `rounds` times.
  std::string against;
  int rounds = 3;
};

// CPU time of the whole process (all threads), seconds.
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double wall_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The 1, 5 and 15 minute load averages of /proc/loadavg ("unknown" where there is none).
std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  if (!(in >> a >> b >> c)) return "unknown";
  return a + " " + b + " " + c;
}

void print_load(const std::string& at_start) {
  std::printf("load average (1, 5, 15 min; %u cores): %s at start, %s at end\n",
              std::thread::hardware_concurrency(), at_start.c_str(), load_average().c_str());
}

struct BenchPass {
  long long mf = 0, gc = 0, pc = 0, io = 0, vn = 0;
  double wall_s = 0, cpu_s = 0;
  vorbench::ComponentTimes times;
  double mean_pfpc_nS = 0, mean_mfvn_nS = 0;
  int pc_substeps = 0, io_substeps = 0, vn_substeps = 0;  // fast-path sub-steps per step
};

// One pass of the benchmark over a fresh network. With `profile` the network times each
// component, which reads the clock seven times per step: on this kind of virtual machine that
// alone costs ~20% of the run, so the realtime factor comes from a pass without it.
BenchPass run_engine_pass(const BenchOptions& o, const vorbench::NetworkParams& params,
                          bool profile) {
  vorbench::Network net(params, o.seed);
  net.profile = profile;
  const double loop_ms = 2.0;
  const long long steps = std::llround(o.seconds * 1000.0 / loop_ms);
  BenchPass r;
  const double cpu0 = process_cpu_s();
  const auto start = std::chrono::steady_clock::now();
  for (long long k = 0; k < steps; ++k) {
    const double t_s = k * loop_ms * 1e-3;
    const double h = o.peak_deg_s * std::sin(2.0 * std::numbers::pi * t_s);
    net.set_inputs(h, std::max(0.0, h) / o.peak_deg_s, std::max(0.0, -h) / o.peak_deg_s);
    const auto c = net.advance_to((k + 1) * loop_ms);
    r.mf += c.mf;
    r.gc += c.gc;
    r.pc += c.pc[0] + c.pc[1];
    r.io += c.io[0] + c.io[1];
    r.vn += c.vn[0] + c.vn[1];
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.cpu_s = process_cpu_s() - cpu0;
  r.times = net.component_times();
  r.mean_pfpc_nS = net.pfpc().mean_weight();
  r.mean_mfvn_nS = net.mfvn().mean_weight();
  r.pc_substeps = net.pc().substep_count();
  r.io_substeps = net.io().substep_count();
  r.vn_substeps = net.vn().substep_count();
  return r;
}

void run_engine_bench(const BenchOptions& o) {
  const std::string load_at_start = load_average();
  vorbench::NetworkParams params;
  if (o.dt_ms > 0) params.dt_ms = o.dt_ms;
  {
    // The same registry (and messages) as the run's --set, over the network's parameters alone.
    vorbench::ParamRegistry registry;
    params.register_params(registry);
    for (const auto& s : o.sets) registry.set_assignment(s);
    params.validate();
  }
  // The shortest of `repeat` unprofiled passes: a shared virtual machine's speed varies by ~20%
  // from second to second, and the shortest pass is the one least disturbed.
  std::vector<BenchPass> passes;
  for (int r = 0; r < o.repeat; ++r) passes.push_back(run_engine_pass(o, params, false));
  const BenchPass profiled = run_engine_pass(o, params, true);
  std::size_t best = 0, best_cpu = 0;
  for (std::size_t r = 0; r < passes.size(); ++r) {
    if (passes[r].pc != profiled.pc || passes[r].vn != profiled.vn || passes[r].io != profiled.io)
      throw std::runtime_error("bench: two passes with one seed gave different spike counts");
    if (passes[r].wall_s < passes[best].wall_s) best = r;
    if (passes[r].cpu_s < passes[best_cpu].cpu_s) best_cpu = r;
  }
  const BenchPass& timed = passes[best];
  const long long mf = timed.mf, gc = timed.gc, pc = timed.pc, io = timed.io, vn = timed.vn;
  const double wall_s = timed.wall_s;
  const vorbench::NetworkParams p = params.scaled();  // the sizes in effect at network.scale
  const double T = o.seconds;
  std::printf(
      "network: x%d, %d MF, %d GC (%d per state), %d PC, %d IO, %d VN; dt %.3g ms; %.0f s "
      "simulated; %d thread%s\n",
      p.scale, p.mf.fibres, p.gc.cells, p.gc.active_per_state, 2 * p.cells_per_group,
      2 * p.cells_per_group, 2 * p.cells_per_group, p.dt_ms, T, p.threads,
      p.threads == 1 ? "" : "s (network.threads; cpu counts every thread)");
  std::printf("rates (Hz per cell): MF %.2f  GC %.2f  PC %.2f  IO %.2f  VN %.2f\n",
              mf / T / p.mf.fibres, gc / T / p.gc.cells, pc / T / (2 * p.cells_per_group),
              io / T / (2 * p.cells_per_group), vn / T / (2 * p.cells_per_group));
  std::printf("mean weights: PF-PC %.4f nS  MF-VN %.4f nS\n", timed.mean_pfpc_nS,
              timed.mean_mfvn_nS);
  // Every digit, so that `bench --against` tells whether two engines gave the same results.
  std::printf(
      "exact, for comparing engines: spikes MF %lld GC %lld PC %lld IO %lld VN %lld; mean "
      "weights %a %a nS\n",
      mf, gc, pc, io, vn, timed.mean_pfpc_nS, timed.mean_mfvn_nS);
  const auto& t = profiled.times;
  const double total_ns =
      t.inputs_ns + t.propagation_ns + t.pfpc_ns + t.mfvn_ns + t.pc_ns + t.io_ns + t.vn_ns;
  auto row = [&](const char* name, double ns) {
    std::printf("  %-22s %8.1f ms  %5.1f%%\n", name, ns * 1e-6, 100.0 * ns / total_ns);
  };
  std::printf("time by component (one more pass, profiled; wall %.3f s):\n", profiled.wall_s);
  row("inputs (MF, GC, IO)", t.inputs_ns);
  row("spike propagation", t.propagation_ns);
  row("PF-PC STDP", t.pfpc_ns);
  row("MF-VN STDP", t.mfvn_ns);
  row("PC update", t.pc_ns);
  row("IO update", t.io_ns);
  row("VN update", t.vn_ns);
  std::printf("wall of %d unprofiled passes:", o.repeat);
  for (const auto& pass : passes) std::printf(" %.3f", pass.wall_s);
  std::printf(" s (realtime factor from the shortest)\n");
  std::printf("cpu of the same passes:");
  for (const auto& pass : passes) std::printf(" %.3f", pass.cpu_s);
  std::printf(" s (cpu realtime factor from the least)\n");
  // Wall well above CPU: the process waited for a core (a loaded machine), not a slow engine.
  std::printf("wall / cpu of the shortest pass: %.2f (1: it had a core to itself)\n",
              wall_s / timed.cpu_s);
  print_load(load_at_start);
  // Synaptic deliveries: each GC spike reaches every PC, each MF spike every VN, each CF spike its
  // PC and VN (AMPA, NMDA), each PC spike its VN.
  const double deliveries = static_cast<double>(gc) * 2 * p.cells_per_group +
                            static_cast<double>(mf) * 2 * p.cells_per_group + 3.0 * io + pc;
  // Cell sub-steps: every PC, IO and VN cell takes its layer's fast-path sub-steps in each step
  // (cells near a spike take more; those are not counted).
  const double steps = std::round(T * 1000.0 / p.dt_ms);
  const double cells = 2.0 * p.cells_per_group;
  const double substeps =
      steps * cells * (timed.pc_substeps + timed.io_substeps + timed.vn_substeps);
  std::printf("synaptic deliveries: %.4g (%.2f ns each, all work included)\n", deliveries,
              wall_s * 1e9 / deliveries);
  std::printf(
      "cell sub-steps: %.4g (PC %d, IO %d, VN %d per cell and step; %.2f ns each, all "
      "work included)\n",
      substeps, timed.pc_substeps, timed.io_substeps, timed.vn_substeps, wall_s * 1e9 / substeps);
  // Each kind of work against its own count, from the profiled pass's breakdown (whose clock
  // reads add ~20%): the synaptic part per delivery, the cell updates per sub-step.
  std::printf(
      "per unit (profiled pass): %.2f ns per delivery (propagation, PF-PC and MF-VN STDP), "
      "%.2f ns per cell sub-step (PC, IO and VN updates)\n",
      (t.propagation_ns + t.pfpc_ns + t.mfvn_ns) / deliveries,
      (t.pc_ns + t.io_ns + t.vn_ns) / substeps);
  // The headline only from passes that agree: a pass far slower than the shortest says the
  // machine's speed changed under the benchmark, and the shortest is then no measurement.
  double slowest = 0;
  for (const auto& pass : passes) slowest = std::max(slowest, pass.wall_s);
  const double spread_percent = 100.0 * (slowest / wall_s - 1.0);
  std::printf("spread of the passes' wall: %.1f%% (slowest / shortest - 1; at most %.0f%%)\n",
              spread_percent, o.max_spread_percent);
  if (spread_percent > o.max_spread_percent) {
    std::printf("NO HEADLINE: the passes disagree by %.1f%%, more than %.0f%%\n", spread_percent,
                o.max_spread_percent);
    char why[160];
    std::snprintf(why, sizeof why,
                  "bench: the passes' wall times disagree by %.1f%% (more than --max-spread %g%%)",
                  spread_percent, o.max_spread_percent);
    throw std::runtime_error(std::string(why) +
                             ", so there is no realtime_factor; the machine's speed changed during "
                             "the run (see the load average). Fix: run again on a quieter machine");
  }
  std::printf("cpu_realtime_factor: %.2f\n", T / passes[best_cpu].cpu_s);
  std::printf("realtime_factor: %.2f\n", T / wall_s);
}

// What one `bench` of an engine binary printed: its unprofiled passes' wall and CPU times and
// its exact line ("" from a binary that does not print one).
struct BenchFigures {
  std::vector<double> wall_s, cpu_s;
  std::string exact;
  double least_wall() const { return *std::min_element(wall_s.begin(), wall_s.end()); }
  double least_cpu() const { return *std::min_element(cpu_s.begin(), cpu_s.end()); }
  double spread_percent() const {
    return 100.0 * (*std::max_element(wall_s.begin(), wall_s.end()) / least_wall() - 1.0);
  }
};

// The last lines of a program's output, for a message about it.
std::string output_tail(const std::string& out) {
  std::size_t from = out.size();
  for (int lines = 0; lines < 6 && from > 0; ++lines) from = out.rfind('\n', from - 1);
  return from == std::string::npos || from == 0 ? out : out.substr(from + 1);
}

// The numbers after "...: " up to the unit (" 0.102 0.101 s ..." -> {0.102, 0.101}).
std::vector<double> numbers_after_colon(const std::string& line) {
  std::istringstream in(line.substr(line.find(':') + 1));
  std::vector<double> out;
  for (double x; in >> x;) out.push_back(x);
  return out;
}

BenchFigures parse_bench_output(const std::string& binary, const std::string& out) {
  BenchFigures f;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("wall of ", 0) == 0 && line.find(" unprofiled passes:") != std::string::npos)
      f.wall_s = numbers_after_colon(line);
    else if (line.rfind("cpu of the same passes:", 0) == 0)
      f.cpu_s = numbers_after_colon(line);
    else if (line.rfind("exact, for comparing engines:", 0) == 0)
      f.exact = line.substr(line.find(':') + 2);
  }
  if (f.wall_s.empty() || f.wall_s.size() != f.cpu_s.size())
    throw std::runtime_error(
        "bench --against: the output of " + binary +
        " has no 'wall of N unprofiled passes' and 'cpu of the same passes' lines of one length. "
        "Fix: give --against the path of a vorbench binary. Its output ended:\n" +
        output_tail(out));
  return f;
}

// The options of this call, for the same benchmark in a child process. Its passes are always
// reported (--max-spread is applied here, to both binaries alike).
std::string bench_arguments(const BenchOptions& o) {
  char buf[200];
  std::snprintf(buf, sizeof buf, " bench --seconds %.17g --peak %.17g --seed %llu --repeat %d",
                o.seconds, o.peak_deg_s, static_cast<unsigned long long>(o.seed), o.repeat);
  std::string args = buf;
  args += " --max-spread 1e9";
  if (o.dt_ms > 0) {
    std::snprintf(buf, sizeof buf, " --dt-ms %.17g", o.dt_ms);
    args += buf;
  }
  for (const auto& s : o.sets) args += " --set " + shell_quote(s);
  return args;
}

BenchFigures run_bench_of(const std::string& binary, const BenchOptions& o) {
  int status = 0;
  const std::string out = shell(shell_quote(binary) + bench_arguments(o), &status);
  if (status != 0)
    throw std::runtime_error("bench --against: " + binary + " bench exited with status " +
                             std::to_string(status) + "; its output ended:\n" + output_tail(out));
  return parse_bench_output(binary, out);
}

void run_against(const BenchOptions& o) {
  if (::access(o.against.c_str(), X_OK) != 0)
    throw std::runtime_error("bench --against: " + o.against +
                             " is not an executable file. Fix: give the path of another vorbench "
                             "binary, e.g. a build of the release before");
  const std::string self = self_binary();
  const std::string load_at_start = load_average();
  std::printf("bench --against %s: this binary (%s) and the other alternately, %d round%s of%s\n",
              o.against.c_str(), self.c_str(), o.rounds, o.rounds == 1 ? "" : "s",
              bench_arguments(o).c_str());
  std::printf(
      "speed-up = other / this (above 1: this binary is faster); least CPU and least wall "
      "of each call's %d passes\n",
      o.repeat);
  std::fflush(stdout);
  std::vector<double> cpu_ratio, wall_ratio;
  std::string same = "yes";
  const double start_s = wall_now_s();
  for (int r = 0; r < o.rounds; ++r) {
    // Alternating order: a machine that speeds up or slows down over a round favours neither.
    const bool other_first = r % 2 == 0;
    BenchFigures other, here;
    if (other_first) other = run_bench_of(o.against, o);
    here = run_bench_of(self, o);
    if (!other_first) other = run_bench_of(o.against, o);
    const double spread = std::max(other.spread_percent(), here.spread_percent());
    const bool kept = spread <= o.max_spread_percent;
    std::printf(
        "round %d (%s first): other cpu %.3f s wall %.3f s | this cpu %.3f s wall %.3f s "
        "| cpu %.2fx wall %.2fx%s\n",
        r + 1, other_first ? "other" : "this", other.least_cpu(), other.least_wall(),
        here.least_cpu(), here.least_wall(), other.least_cpu() / here.least_cpu(),
        other.least_wall() / here.least_wall(),
        kept ? "" : "  (left out: the passes spread by more than --max-spread)");
    std::fflush(stdout);
    if (kept) {
      cpu_ratio.push_back(other.least_cpu() / here.least_cpu());
      wall_ratio.push_back(other.least_wall() / here.least_wall());
    }
    if (other.exact.empty() || here.exact.empty())
      same = "unknown (a binary that prints no exact line)";
    else if (other.exact != here.exact)
      same = "NO (other: " + other.exact + "; this: " + here.exact + ")";
    const double elapsed = wall_now_s() - start_s;
    std::fprintf(stderr, "bench --against: round %d/%d, %.0f s elapsed, ETA %.0f s\n", r + 1,
                 o.rounds, elapsed, elapsed / (r + 1) * (o.rounds - r - 1));
  }
  std::printf("same spike counts and mean weights as the other: %s\n", same.c_str());
  print_load(load_at_start);
  if (cpu_ratio.empty())
    throw std::runtime_error(
        "bench --against: in every round the passes of a binary disagreed by more than "
        "--max-spread, so there is no speed-up; the machine's speed changed during the run (see "
        "the load average). Fix: run again on a quieter machine");
  auto range = [](const std::vector<double>& x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f-%.2f", *std::min_element(x.begin(), x.end()),
                  *std::max_element(x.begin(), x.end()));
    return std::string(buf);
  };
  std::printf("cpu_speedup: %s (%zu of %d rounds)\n", range(cpu_ratio).c_str(), cpu_ratio.size(),
              o.rounds);
  std::printf("wall_speedup: %s (%zu of %d rounds)\n", range(wall_ratio).c_str(), wall_ratio.size(),
              o.rounds);
}

struct RealtimePass {
  vorbench::SupervisorLog log;
  double wall_s = 0, cpu_s = 0, simulated_s = 0;
};

// A realtime run on the wall clock (SteadyClock) of the kinematic head, 1 Hz 150 deg/s, whose
// network carries injected busy work per network step.
RealtimePass run_realtime_pass(const BenchOptions& o, bool supervisor_on) {
  vorbench::ExperimentConfig config;
  // A quarter of the network (25 cells per group): the injected work, not the network's own,
  // decides whether real time is kept.
  config.network.cells_per_group = 25;
  {
    vorbench::ParamRegistry registry;
    config.register_params(registry);
    for (const auto& s : o.sets) registry.set_assignment(s);
  }
  config.supervisor.enabled = supervisor_on;
  vorbench::KinematicBackend head;
  vorbench::VorLoop loop(config,
                         vorbench::HeadMotion::sinusoid(vorbench::Plane::kHorizontal, 150.0, 1.0),
                         head, o.seed, true, o.trials);
  loop.network().injected_load = {0.0, o.learning_load_us, o.propagation_load_us, 0.0};
  RealtimePass r;
  const double cpu0 = process_cpu_s(), wall0 = wall_now_s();
  for (int n = 0; n < o.trials; ++n) loop.run_trial(nullptr);
  r.wall_s = wall_now_s() - wall0;
  r.cpu_s = process_cpu_s() - cpu0;
  r.simulated_s = o.trials * loop.steps_per_trial() * config.loop.step_ms * 1e-3;
  r.log = loop.supervisor_log();
  return r;
}

void print_realtime_pass(const char* name, const RealtimePass& r) {
  const auto pct = r.log.percent_at_level();
  std::printf("%s: steps within bounds %.2f%% (%lld of %lld); time at level 0-4:", name,
              100.0 * r.log.fraction_within_bounds(), r.log.steps_within_bounds, r.log.steps);
  for (double p : pct) std::printf(" %.1f%%", p);
  std::printf("; wall %.2f s, cpu %.2f s for %.0f s of RT\n", r.wall_s, r.cpu_s, r.simulated_s);
}

void run_realtime_bench(const BenchOptions& o) {
  const std::string load_at_start = load_average();
  std::printf(
      "realtime: %d trials of 1 s on the wall clock, kinematic head; injected work per "
      "network step: %.0f us learning, %.0f us propagation\n",
      o.trials, o.learning_load_us, o.propagation_load_us);
  const RealtimePass without = run_realtime_pass(o, false);
  const RealtimePass with = run_realtime_pass(o, true);
  print_realtime_pass("supervisor off", without);
  print_realtime_pass("supervisor on ", with);
  print_load(load_at_start);
  std::printf("steps_within_bounds_percent: %.2f\n", 100.0 * with.log.fraction_within_bounds());
}

const vorbench::app::CommandRegistration kBench{
    "50-bench", [](CLI::App& app) {
      auto opts = std::make_shared<BenchOptions>();
      auto* cmd = app.add_subcommand("bench", "Benchmark the engine (prints realtime_factor)");
      cmd->add_option("--seconds", opts->seconds, "simulated seconds")->check(positive_number());
      cmd->add_option("--peak", opts->peak_deg_s, "head velocity amplitude, deg/s");
      cmd->add_option("--seed", opts->seed, "random seed");
      cmd->add_option("--repeat", opts->repeat, "unprofiled passes; the shortest gives the factor")
          ->check(CLI::Range(1, 100));
      cmd->add_option("--max-spread", opts->max_spread_percent,
                      "percent: passes whose wall times differ by more (slowest / shortest - 1) "
                      "give no realtime_factor and a non-zero exit")
          ->check(CLI::NonNegativeNumber);
      cmd->add_option("--dt-ms", opts->dt_ms,
                      "time-driven step of PC, IO and VN, ms (default: the network's)")
          ->check(positive_number());
      cmd->add_option("--set", opts->sets,
                      "KEY=VALUE: a network parameter (repeatable; `vorbench params network.` "
                      "lists them), e.g. --set network.cells_per_group=200; with --realtime "
                      "any run parameter (supervisor.*, loop.*)");
      cmd->add_flag("--realtime", opts->realtime,
                    "benchmark the RT supervisor on the wall clock instead (steps within 0 <= "
                    "gap <= rtgap, time per level)");
      cmd->add_option("--trials", opts->trials, "--realtime: one-second trials")
          ->check(CLI::Range(1, 1000));
      cmd->add_option("--learning-load-us", opts->learning_load_us,
                      "--realtime: injected learning work per network step, us")
          ->check(CLI::NonNegativeNumber);
      cmd->add_option("--propagation-load-us", opts->propagation_load_us,
                      "--realtime: injected propagation work per network step, us")
          ->check(CLI::NonNegativeNumber);
      cmd->add_option("--against", opts->against,
                      "another vorbench binary: both benchmarked alternately (--rounds), with "
                      "their speed-up and whether their results are bit for bit the same");
      cmd->add_option("--rounds", opts->rounds, "--against: rounds of both binaries")
          ->check(CLI::Range(1, 100));
      cmd->callback([opts] {
        if (!opts->against.empty() && opts->realtime)
          throw std::runtime_error(
              "bench: --against compares the engine benchmark, not --realtime. Fix: leave out "
              "one of them");
        if (!opts->against.empty())
          run_against(*opts);
        else if (opts->realtime)
          run_realtime_bench(*opts);
        else
          run_engine_bench(*opts);
      });
    }};

}  // namespace
}  // namespace vorbench::app
