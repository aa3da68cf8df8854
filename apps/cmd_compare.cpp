// `vorbench compare RUN_A RUN_B [--out DIR]` and `vorbench compare --batch DIR_A DIR_B`: how far
// apart two runs of a scenario are (experiment/compare.h), with compare.md, compare.json,
// compare_trials.csv and overlay figures (results/plot_compare.py). Exit status 0 when every
// verdict passes, 1 when one fails or the input is bad.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "apps/command.h"
#include "experiment/compare.h"
#include "experiment/run.h"

namespace vorbench::app {
using namespace vorbench::experiment;  // the commands compose the experiment library
namespace {

namespace fs = std::filesystem;

struct CliCompareOptions {
  std::vector<std::string> dirs;
  std::string out;
  bool batch = false, no_plots = false;
  std::string trials;  // --trials FROM-TO
  CompareOptions options;
};

// --trials FROM-TO (or FROM-: to the last common trial).
void parse_trial_range(const std::string& text, CompareOptions* o) {
  if (text.empty()) return;
  const auto dash = text.find('-');
  int from = 0, to = 0;
  char tail = 0;
  const bool ok =
      dash != std::string::npos &&
      std::sscanf(text.substr(0, dash).c_str(), "%d%c", &from, &tail) == 1 && from >= 1 &&
      (dash + 1 == text.size() ||
       (std::sscanf(text.substr(dash + 1).c_str(), "%d%c", &to, &tail) == 1 && to >= from));
  if (!ok)
    throw std::invalid_argument("--trials " + text +
                                ": not a trial range. Fix: FROM-TO with 1 <= FROM <= TO, e.g. "
                                "--trials 201-300, or FROM- for the rest");
  o->first_trial = from;
  o->last_trial = to;
}

std::string default_out(const std::string& a, const std::string& b) {
  std::string name = fs::path(a).lexically_normal().filename().string();
  if (name.empty()) name = fs::path(a).lexically_normal().parent_path().filename().string();
  return (fs::path(b) / ("compare_vs_" + name)).string();
}

bool figures(const std::string& out, std::string* message) {
  return run_results_script(VORBENCH_SOURCE_DIR, "plot_compare.py", {out}, message);
}

void print_comparison(const Comparison& c, const std::string& out) {
  int pass = 0, fail = 0, na = 0;
  for (const Verdict& v : c.verdicts)
    (v.status == "pass" ? pass : v.status == "FAIL" ? fail : na) += 1;
  auto value = [](const char* format, double v) {
    if (!std::isfinite(v)) return std::string("n/a");
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return std::string(buf);
  };
  std::printf(
      "%-6s %zu trials%s  dMAE %s +- %s deg/s  dgain(last) %s  dphase(last) %s deg  "
      "eye lag %s ms  PF-PC %s +- %s nS  -> %d pass, %d fail, %d n/a  %s/compare.md\n",
      c.a.summary.scenario.c_str(), c.trials.size(), c.partial ? " (partial)" : "",
      value("%+.4f", c.mae.mean).c_str(), value("%.4f", c.mae.std).c_str(),
      value("%+.4f", c.gain.last).c_str(), value("%+.2f", c.phase.last).c_str(),
      value("%.2f", c.trace.eye_lag_ms).c_str(), value("%+.4f", c.pfpc.end.mean).c_str(),
      value("%.4f", c.pfpc.end.std).c_str(), pass, fail, na, out.c_str());
  for (const auto& n : c.notes) std::fprintf(stderr, "  note: %s\n", n.c_str());
}

const CommandRegistration kCompare{
    "40-compare", [](CLI::App& app) {
      auto o = std::make_shared<CliCompareOptions>();
      auto* cmd = app.add_subcommand(
          "compare",
          "Compare two run directories of one scenario (or, with --batch, two batch folders)");
      cmd->add_option("runs", o->dirs, "RUN_A RUN_B (with --batch: DIR_A DIR_B)")
          ->required()
          ->expected(2);
      cmd->add_option("--out", o->out,
                      "where compare.md and the figures go (default: RUN_B/compare_vs_<A>)");
      cmd->add_flag("--batch", o->batch, "compare two batch folders scenario by scenario");
      cmd->add_flag("--force", o->options.force,
                    "compare runs of different scenarios or schema versions anyway");
      cmd->add_flag("--no-plots", o->no_plots, "skip the figures");
      cmd->add_option("--trials", o->trials,
                      "FROM-TO: the per-trial verdicts over these trials only (e.g. 201-300: "
                      "what two real-time runs learned, not their course)");
      CompareTolerances& t = o->options.tolerances;
      cmd->add_option("--tol-mae", t.mae_deg_s, "MAE: mean |diff| per trial, deg/s")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->add_option("--tol-gain", t.gain, "gain: mean |diff| per trial")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->add_option("--tol-phase", t.phase_deg, "phase: mean |diff| per trial, deg")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->add_option("--tol-cf", t.cf_rate_hz, "CF rate: mean |diff| per trial, Hz")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->add_option("--tol-pfpc", t.weight_pfpc_nS, "PF-PC end weights: RMS diff, nS")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->add_option("--tol-mfvn", t.weight_mfvn_nS, "MF-VN end weights: RMS diff, nS")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->add_option("--tol-trace", t.trace_rms_deg_s,
                      "last-trial eye velocity: RMS diff after alignment, deg/s")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->add_option("--tol-slip", t.slip_flow_deg_s,
                      "optical-flow slip: mean |diff| per trial, deg/s")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->add_option("--tol-delay", t.delay_ms, "last-trial eye delay of B behind A, ms")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->callback([o] {
        const std::string& a = o->dirs[0];
        const std::string& b = o->dirs[1];
        const std::string out = o->out.empty() ? default_out(a, b) : o->out;
        parse_trial_range(o->trials, &o->options);
        bool failed = false;
        if (!o->batch) {
          const Comparison c = compare_run_dirs(a, b, o->options);
          write_comparison(c, out);
          print_comparison(c, out);
          failed = !c.all_pass();
          std::string message;
          if (!o->no_plots && !figures(out, &message)) {
            std::fprintf(stderr, "compare figures failed: %s\n", message.c_str());
            failed = true;
          }
        } else {
          const BatchComparison batch = compare_batches(a, b, out, o->options);
          for (std::size_t i = 0; i < batch.results.size(); ++i) {
            const std::string dir = (fs::path(out) / batch.scenarios[i]).string();
            print_comparison(batch.results[i], dir);
            failed |= !batch.results[i].all_pass();
            std::string message;
            if (!o->no_plots && !figures(dir, &message)) {
              std::fprintf(stderr, "[%s] compare figures failed: %s\n", batch.scenarios[i].c_str(),
                           message.c_str());
              failed = true;
            }
          }
          for (const auto& f : batch.failed) std::fprintf(stderr, "not compared: %s\n", f.c_str());
          for (const auto& s : batch.only_a)
            std::fprintf(stderr, "only in %s: %s\n", a.c_str(), s.c_str());
          for (const auto& s : batch.only_b)
            std::fprintf(stderr, "only in %s: %s\n", b.c_str(), s.c_str());
          std::printf("batch compare: %zu scenarios compared%s -> %s/compare.md\n",
                      batch.results.size(), batch.partial() ? " (partial)" : "", out.c_str());
          failed |= !batch.failed.empty() || batch.results.empty();
        }
        if (failed) exit_code() = 1;
      });
    }};

}  // namespace
}  // namespace vorbench::app
