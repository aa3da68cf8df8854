// VOR paradigms (paradigms/NAME.yaml): blocks of trials run one after another in one learning
// history (each block continues from the state the previous one saved), each block changing the
// visual world (loop.visual_gain: the gain it demands; loop.dark), the learning (plasticity) or
// the head motion. `vorbench paradigm FILE --out DIR` writes a run directory per block
// (DIR/NN_NAME, experiment/run_dir.h, with its state_end.bin), then DIR/paradigm.csv,
// DIR/paradigm.md and DIR/paradigm.png (results/plot_paradigm.py).
//
//   name: gain_down_up     # a file name: [A-Za-z0-9_.-]{1,64}
//   scenario: h90          # base scenario: a name in scenarios/ or a path (relative to this file)
//   state: RUN_DIR         # optional: the first block continues this state (relative to this file)
//   criterion: 0.1         # optional (default 0.1): |gain - visual_gain| <= criterion ...
//   criterion_trials: 5    # optional (default 5): ... for this many consecutive trials
//   blocks:                # at least one; each starts from the base scenario: what a block
//     - trials: 300        #   sets applies to it alone. trials: 1 .. 100000 (required)
//       visual_gain: 0.5   #   optional, default 1 (-3 .. 4)
//       name: gain_down    #   optional, default blockN; names the block's folder
//       dark: false        #   optional: no visual input (the olive receives no slip)
//       learning: true     #   optional: false turns both plasticity rules off
//       frequency_hz: 1    #   optional: the block's head motion (the neck range applies)
//       peak_velocity_deg_s: 90
//
// The folder also gets paradigm.json, written last: the paradigm's name, its status (complete,
// failed, interrupted), its number of blocks and the block folders run; while the paradigm runs
// its process holds the folder's lock (DirLock, experiment/run_dir.h). A sweep line of a
// paradigm (experiment/sweep.h) is complete when paradigm.json says so and every block folder it
// lists is a complete run directory.
//
// Every error names the file, the line, the key and the fix (ScenarioError of
// experiment/scenario.h).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/vor_loop.h"
#include "experiment/run.h"
#include "experiment/scenario.h"

namespace vorbench::experiment {

struct ParadigmBlock {
  std::string name;  // names the block's folder; default "block<N>"
  int trials = 0;
  double visual_gain = 1.0;
  bool dark = false;
  bool learning = true;
  std::optional<double> frequency_hz, peak_velocity_deg_s;  // unset: the base scenario's
  int line = 0;                                             // where the block starts in the file
};

struct Paradigm {
  std::string name;
  std::string file;      // the paradigm file
  std::string scenario;  // the base scenario's file (resolved)
  std::string state;     // the state the first block continues (resolved); empty: a fresh network
  double criterion = 0.1;
  int criterion_trials = 5;
  std::vector<ParadigmBlock> blocks;
};

// Reads and checks a paradigm file (YAML syntax, keys, types, ranges, the base scenario, and the
// head amplitude of every block against the neck's range). Throws ScenarioError.
Paradigm load_paradigm(const std::string& path, const std::string& scenarios_dir,
                       const vorbench::ParamRegistry& registry);

// The --set options that make the base scenario into the block's run.
std::vector<std::string> block_sets(const ParadigmBlock& block, const Scenario& base);

// One block's measures (the criterion on |gain - visual_gain|).
struct BlockMeasures {
  int first_trial = 0;  // the block's first trial number in the learning history
  double gain_first = 0, gain_last = 0;
  // The block's trial (1-based) that begins the first run of criterion_trials consecutive trials
  // within the criterion; unset when there is none.
  std::optional<int> trials_to_criterion;
  double min_abs_error = 0, mean_abs_error = 0;  // |gain - visual_gain| over the block
  double cf_first_hz = 0, cf_last_hz = 0, pfpc_last_nS = 0, mfvn_last_nS = 0;
  // Savings: an exposure is a learning block in the light whose visual_gain differs from the
  // previous block's (before the first block: 1, a normal world); a later exposure to the same visual_gain is compared with the earlier one
  // (1-based block number, 0: none): the ratios second / first of trials to criterion (unset
  // unless both reached it) and of the mean |gain - G| (below 1: faster the second time).
  int exposure_of = 0;
  std::optional<double> savings_ttc_ratio, savings_error_ratio;
};
std::vector<BlockMeasures> measure_blocks(const Paradigm& paradigm,
                                          const std::vector<std::vector<TrialSummary>>& rows);

// The first trial (1-based) of the first run of `run` consecutive gains within `criterion` of
// `target`; unset when there is none.
std::optional<int> trials_to_criterion(const std::vector<double>& gains, double target,
                                       double criterion, int run);

// paradigm.csv and paradigm.md of a paradigm's measured blocks (`dirs`: the block folders'
// names, relative to the paradigm's folder).
std::string paradigm_csv(const Paradigm& paradigm, const std::vector<std::string>& dirs,
                         const std::vector<BlockMeasures>& measures);
std::string paradigm_markdown(const Paradigm& paradigm, const std::vector<std::string>& dirs,
                              const std::vector<BlockMeasures>& measures);

struct ParadigmOptions {
  std::string file;               // the paradigm file
  std::string out_dir;            // required
  std::string scenarios_dir;      // where scenario names are looked up
  std::string source_dir;         // results/ scripts
  std::string backend;            // overrides the scenario's
  std::vector<std::string> sets;  // KEY=VALUE for every block (before the block's own)
  std::string load_state;         // overrides the file's state:
  // Every block's seed (--seed): it seeds the first block's fresh network; the later blocks
  // continue the previous block's state and random streams (as does a first block continuing
  // `state:`), so it is recorded in their config.yaml but draws nothing there. Unset: the base
  // scenario's seed.
  std::optional<std::uint64_t> seed;
  bool plots = true;   // the blocks' figures and paradigm.png
  bool force = false;  // replace an earlier paradigm in out_dir
};

// Progress after every trial: (block 1-based, blocks, block's trials done, block's trials, trials
// done in all, trials in all, wall seconds so far).
using ParadigmProgress = std::function<void(int, int, int, int, int, int, double)>;

struct ParadigmResult {
  Paradigm paradigm;
  std::vector<RunResult> runs;  // one per block run (fewer when a block failed)
  std::vector<BlockMeasures> measures;
  std::string csv_path, md_path, figure_path;  // figure_path empty without plots
  std::string error;                           // empty: every block and output done
  int interrupted_by = 0;
  bool ok() const { return error.empty(); }
};

// The options of every block's run, in order (no on_trial): the base scenario with `options`'
// sets, then the block's own (block_sets), its trials, the seed, the out_dir DIR/NN_NAME; the
// first block continues the paradigm's state (if any), every later one the previous block's
// directory. `base` is the base scenario with `options`' sets applied.
std::vector<RunOptions> paradigm_block_runs(const Paradigm& paradigm,
                                            const ParadigmOptions& options, const Scenario& base);

// The text a sweep hashes for a paradigm run of `options` (out_dir unused): the paradigm's name,
// criterion and criterion_trials, then each block's folder name and resolved config.yaml (as
// its run writes it, but without the load_state line of the blocks that continue the previous
// block: where the sweep folder lies changes nothing), then the FNV-1a 64 of the state file the
// first block continues, if any. Throws (ScenarioError, StateFileError, std::invalid_argument)
// as run_paradigm does before anything is written, and for a state file that does not exist.
std::string paradigm_config_text(const ParadigmOptions& options);

// DIR/paradigm.json as run_paradigm writes it.
struct ParadigmRecord {
  std::string name;
  std::string status;                   // complete, failed, interrupted
  int blocks = 0;                       // the paradigm's blocks
  std::vector<std::string> block_dirs;  // the block folders run (relative to DIR)
  std::string error;
};
inline constexpr const char* kParadigmJson = "paradigm.json";
// Reads DIR/paradigm.json; throws RunFileError naming the file (missing, not this format).
ParadigmRecord read_paradigm_record(const std::string& dir);

// Runs the paradigm. Throws ScenarioError / std::invalid_argument for a bad file or options
// (before anything is written); a failing block ends the paradigm, reported in `error`, with the
// tables of the blocks done.
ParadigmResult run_paradigm(const ParadigmOptions& options, const ParadigmProgress& progress);

}  // namespace vorbench::experiment
