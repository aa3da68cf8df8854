// `vorbench paradigm FILE` (VOR adaptation paradigms, experiment/paradigm.h) and
// `vorbench sweep-frequency` (the reflex's frequency response, experiment/frequency_sweep.h).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>

#include "apps/command.h"
#include "experiment/frequency_sweep.h"
#include "experiment/paradigm.h"

namespace vorbench::app {
using namespace vorbench::experiment;  // the commands compose the experiment library
namespace {

namespace fs = std::filesystem;

// A progress line with its ETA, at most one a second (and the last). The rate is taken after the
// first trial, which includes the set-up.
class EtaLine {
 public:
  void print(const std::string& what, int done, int total, double wall_s) {
    if (done == 1) first_s_ = wall_s;
    if (done != total && wall_s - last_s_ < 1.0 && done > 1) return;
    last_s_ = wall_s;
    if (done < 2 || done == total) {
      std::fprintf(stderr, "%s  trial %d/%d  %.1f s elapsed\n", what.c_str(), done, total, wall_s);
      return;
    }
    const double eta = (wall_s - first_s_) / (done - 1) * (total - done);
    std::fprintf(stderr, "%s  trial %d/%d  %.1f s elapsed  ETA %.1f s\n", what.c_str(), done, total,
                 wall_s, eta);
  }

 private:
  double first_s_ = 0, last_s_ = -1e9;
};

struct CliParadigm {
  std::string file, out, backend, load_state;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> sets;
  bool no_plots = false, force = false;
};

struct CliSweep {
  std::string scenario = "h90", out, backend;
  std::vector<std::string> states;
  std::vector<double> frequencies;
  double peak = 30, settle_s = 60;
  int trials = 3;
  bool compare_untrained = false, no_plots = false, force = false;
  std::vector<std::string> sets;
};

const CommandRegistration kParadigm{
    "15-paradigm", [](CLI::App& app) {
      auto o = std::make_shared<CliParadigm>();
      auto* cmd = app.add_subcommand(
          "paradigm", "Run a VOR paradigm file (blocks of trials: visual gain, dark, learning)");
      cmd->add_option("file", o->file, "a paradigm file, e.g. paradigms/gain_down_up.yaml")
          ->required();
      cmd->add_option("--out", o->out, "output folder (a run directory per block, paradigm.*)")
          ->required();
      cmd->add_option("--backend", o->backend, "kinematic | sim | yarp (default: the scenario's)");
      cmd->add_option("--set", o->sets, "override a key in every block: KEY=VALUE (repeatable)");
      cmd->add_option("--load-state", o->load_state,
                      "the first block continues this state (overrides the file's state:)");
      cmd->add_option("--seed", o->seed,
                      "every block's seed (the first block's fresh network; the later blocks "
                      "continue its random streams)")
          ->check(whole_number("an unsigned 64-bit seed in [0, 18446744073709551615]", 0,
                               std::numeric_limits<std::uint64_t>::max()));
      cmd->add_flag("--no-plots", o->no_plots, "skip the figures");
      cmd->add_flag("--force", o->force, "replace the results already in the output folder");
      cmd->callback([o] {
        ParadigmOptions p;
        p.seed = o->seed;
        p.file = o->file;
        p.out_dir = o->out;
        p.scenarios_dir = (fs::path(VORBENCH_SOURCE_DIR) / "scenarios").string();
        p.source_dir = VORBENCH_SOURCE_DIR;
        p.backend = o->backend;
        p.sets = o->sets;
        p.load_state = o->load_state;
        p.plots = !o->no_plots;
        p.force = o->force;
        EtaLine eta;
        const ParadigmResult r = run_paradigm(p, [&eta](int block, int blocks, int done, int trials,
                                                        int all_done, int all, double wall_s) {
          (void)all_done;
          (void)all;
          eta.print("[block " + std::to_string(block) + "/" + std::to_string(blocks) + ": " +
                        std::to_string(done) + "/" + std::to_string(trials) + "]",
                    all_done, all, wall_s);
        });
        for (std::size_t i = 0; i < r.measures.size(); ++i) {
          const ParadigmBlock& b = r.paradigm.blocks[i];
          const BlockMeasures& m = r.measures[i];
          std::printf("block %zu %-12s G %.3g  gain %.3f -> %.3f  to criterion: %s\n", i + 1,
                      b.name.c_str(), b.visual_gain, m.gain_first, m.gain_last,
                      m.trials_to_criterion ? std::to_string(*m.trials_to_criterion).c_str()
                                            : "not reached");
        }
        std::printf("paradigm %s -> %s\n", r.paradigm.name.c_str(), r.md_path.c_str());
        if (!r.ok()) {
          std::fprintf(stderr, "paradigm: %s\n", r.error.c_str());
          exit_code() = r.interrupted_by ? 128 + r.interrupted_by : 1;
        }
      });

      auto s = std::make_shared<CliSweep>();
      auto* sweep = app.add_subcommand(
          "sweep-frequency",
          "The VOR's frequency response (Bode): gain and phase per frequency, in the dark, "
          "learning off");
      sweep->add_option("--state", s->states,
                        "a saved state (state_end.bin or a run directory) to measure; repeatable "
                        "(a curve each); none: the untrained network");
      sweep->add_flag("--compare-untrained", s->compare_untrained,
                      "also measure the untrained network (on the same figure)");
      sweep->add_option("--scenario", s->scenario, "base scenario (default h90)");
      sweep
          ->add_option("--frequencies", s->frequencies,
                       "Hz, in (0, 5] (default 0.1,0.2,0.5,1,1.5,2,3,5)")
          ->delimiter(',')
          ->check(positive_number());
      sweep
          ->add_option("--peak-velocity-deg-s", s->peak,
                       "head peak velocity (default 30; lowered where the neck's range needs)")
          ->check(positive_number());
      sweep->add_option("--trials-per-frequency", s->trials, "measured trials (default 3)")
          ->check(whole_number("a whole number of trials in [1, 1000]", 1, 1000));
      sweep
          ->add_option("--settle-s", s->settle_s,
                       "unmeasured motion before the trials, at each frequency (default 60 s)")
          ->check(non_negative_number());
      sweep->add_option("--backend", s->backend,
                        "kinematic | sim | yarp (default: the scenario's)");
      sweep->add_option("--set", s->sets, "override a key in every run: KEY=VALUE (repeatable)");
      sweep->add_option("--out", s->out, "output folder (bode.csv, bode.md, bode.png)")->required();
      sweep->add_flag("--no-plots", s->no_plots, "skip the figure");
      sweep->add_flag("--force", s->force, "replace the results already in the output folder");
      sweep->callback([s] {
        SweepOptions o;
        o.scenario = s->scenario;
        o.states = s->states;
        o.compare_untrained = s->compare_untrained;
        if (!s->frequencies.empty()) o.frequencies_hz = s->frequencies;
        o.peak_velocity_deg_s = s->peak;
        o.trials_per_frequency = s->trials;
        o.settle_s = s->settle_s;
        o.out_dir = s->out;
        o.scenarios_dir = (fs::path(VORBENCH_SOURCE_DIR) / "scenarios").string();
        o.source_dir = VORBENCH_SOURCE_DIR;
        o.backend = s->backend;
        o.sets = s->sets;
        o.plots = !s->no_plots;
        o.force = s->force;
        EtaLine eta;
        const SweepResult r =
            run_frequency_sweep(o, [&eta](int run, int runs, int done, int total, double wall_s) {
              eta.print("[frequency run " + std::to_string(run) + "/" + std::to_string(runs) + "]",
                        done, total, wall_s);
            });
        for (const BodePoint& b : r.points)
          std::printf("%-12s %5.2f Hz  peak %6.1f deg/s%s  gain %.3f  phase %.1f deg\n",
                      b.condition.c_str(), b.frequency_hz, b.peak_velocity_deg_s,
                      b.peak_lowered ? "*" : " ", b.gain, b.phase_deg);
        std::printf("sweep -> %s\n", r.md_path.c_str());
        if (!r.ok()) {
          std::fprintf(stderr, "sweep-frequency: %s\n", r.error.c_str());
          exit_code() = r.interrupted_by ? 128 + r.interrupted_by : 1;
        }
      });
    }};

}  // namespace
}  // namespace vorbench::app
