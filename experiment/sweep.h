// Parameter and seed sweeps (`vorbench sweep`, docs/sweeps.md): a SPEC file names scenarios, a
// grid (product) and/or a zip (lists varied together) of `--set` values, and seeds. It expands
// into a manifest, one line per run, and one run directory per line under SWEEP/runs/. Each run
// is an independent `vorbench sweep task SWEEP INDEX` process (run_scenario of its line, the same
// as `vorbench run`), started N at a time by the local executor or as one Slurm job array; no
// file is written by two runs. A run whose directory is complete is skipped when the sweep is
// started again; failed, interrupted and killed ones are run again.
//
// A SPEC may also name paradigms (experiment/paradigm.h; with scenarios or instead of them): a
// paradigm line runs the paradigm's blocks, each with the line's --set values (before the
// block's own) and its seed, into its directory under runs/ (a run directory per block,
// paradigm.csv, paradigm.md, paradigm.json); the report adds sweep_paradigms.csv, a row per block.
//
// Sweep folder: spec.yaml (a copy of the SPEC as given), manifest.tsv, runs/NAME/ (run
// directories), logs/ (one log per task), slurm/ (array.sbatch, gather.sbatch, submit.sh, jobs:
// the submitted job ids), sweep.csv, sweep.md and sweep_*.png (`vorbench sweep report`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "experiment/run.h"

namespace vorbench::experiment {

// Slurm options of a sweep (SPEC's `slurm:` block; the command line's flags replace them).
struct SlurmOptions {
  std::string partition, time, mem, account;  // empty: the cluster's default
  int max_parallel = 0;                       // the array's %K (0: no limit)
  int cpus_per_task = 1;                      // a run uses one core
  std::vector<std::string> extra;             // more sbatch options, each as one argument
};

struct SweepAxis {
  std::string key;  // a --set key (fixed keys included: trials, peak_velocity_deg_s)
  std::vector<std::string> values;  // as written in SPEC
  bool zipped = false;              // from `zip:` (varies with the other zipped axes)
};

struct SweepSpec {
  std::string file;  // where it was loaded from
  std::string name;
  std::vector<std::string> scenarios;  // names or paths (a path relative to the SPEC's folder)
  std::vector<std::string> paradigms;  // paradigm files, resolved (a name: paradigms/NAME.yaml)
  std::vector<std::string> sets;       // fixed for every run: KEY=VALUE
  std::vector<SweepAxis> axes;         // grid axes in SPEC order, then the zip axes
  std::vector<std::uint64_t> seeds;
  SlurmOptions slurm;
};

// Loads and checks a SPEC: keys, types, every scenario and paradigm and every run's resolved
// configuration (each value of each axis with the scenarios). A paradigm's blocks give their own
// trials, visual gain, dark and learning: a SPEC with paradigms refuses `trials` and any key one
// of its blocks sets itself, and more than one seed for a paradigm that continues a saved state
// (its random streams go on from the state: every seed would run the same). Paradigm names are
// looked up in `paradigms_dir` (empty: the folder paradigms/ beside `scenarios_dir`). Throws
// ScenarioError naming the file, line, key and fix.
SweepSpec load_sweep_spec(const std::string& path, const std::string& scenarios_dir,
                          const std::string& paradigms_dir = "");

struct SweepRun {
  int index = 0;
  std::string scenario;  // as SPEC gives it; a paradigm line: the paradigm's base scenario file
  std::string paradigm;  // a paradigm line: the paradigm file; empty: a scenario run
  std::vector<std::pair<std::string, std::string>> swept;  // key, value of each axis
  std::uint64_t seed = 0;
  std::vector<std::string> sets;  // every --set of the run (fixed, then swept)
  // FNV-1a 64 (hex) of the run's resolved config.yaml; a paradigm line: of its
  // paradigm_config_text (experiment/paradigm.h: every block's resolved configuration)
  std::string config_hash;
  std::string dir;  // the run directory's name under runs/
};

// The runs of SPEC: scenarios x (grid product x zip) x seeds, in that order (seeds innermost),
// then the paradigms likewise, each resolved (resolve_scenario) for its config hash. The
// directory names are NNNN_SCENARIO_KEY=VALUE_..._seedS (a paradigm line: its name for
// SCENARIO; KEY the last part of a dotted key unless two axes share it), characters other than
// letters, digits and . + - = replaced by '_'.
std::vector<SweepRun> expand_sweep(const SweepSpec& spec, const std::string& scenarios_dir);

// manifest.tsv: a header, then one line per run: index, scenario, (a SPEC with paradigms:
// paradigm, empty on scenario lines), seed, the swept values (a column per axis key), sets
// (';'-joined), config_hash, run_dir.
std::string manifest_tsv(const SweepSpec& spec, const std::vector<SweepRun>& runs);

struct SweepManifest {
  std::vector<std::string> keys;  // the swept keys
  bool paradigms = false;         // it has a paradigm column (its SPEC names paradigms)
  std::vector<SweepRun> runs;
};
// Reads SWEEP/manifest.tsv. Throws RunFileError naming the file and line.
SweepManifest read_manifest(const std::string& sweep_dir);

// Expands SPEC into SWEEP: writes spec.yaml, manifest.tsv and the folders. A folder that already
// holds a sweep must hold this one (the same manifest): then it is resumed. Throws RunFileError
// (another sweep there, a folder that is not a sweep's).
SweepManifest prepare_sweep(const SweepSpec& spec, const std::string& scenarios_dir,
                            const std::string& sweep_dir);

// A run's state as the sweep sees it: done (complete), running (RUNNING and its writer alive),
// failed (failed, interrupted, or RUNNING left by a killed writer), pending (not started).
enum class SweepRunState { kDone, kRunning, kFailed, kPending };
const char* sweep_run_state_name(SweepRunState state);
SweepRunState sweep_run_state(const std::string& run_dir);
std::string sweep_run_dir(const std::string& sweep_dir, const SweepRun& run);
// A paradigm's folder: done when paradigm.json says complete and lists every block, each a
// complete run directory; running while its process holds the folder's lock; pending when it
// is absent or empty; failed otherwise (failed, interrupted, killed, half written).
SweepRunState paradigm_folder_state(const std::string& dir);
// The state of a manifest line: sweep_run_state of a run, paradigm_folder_state of a paradigm.
SweepRunState sweep_run_state(const std::string& sweep_dir, const SweepRun& run);

// One task: runs line INDEX of SWEEP's manifest into its run directory (replacing a failed or
// killed run; a complete one is left as it is), or its paradigm into its folder (the same).
// Checks first that the run resolves to the manifest's config hash (a scenario or paradigm
// file changed since the expansion is refused).
RunResult run_sweep_task(const std::string& sweep_dir, int index, const RunOptions& base,
                         const ProgressFn& progress);

// sweep.csv's columns, in order: these, the swept keys, then kSweepCsvMetrics, config_hash,
// run_dir.
inline constexpr const char* kSweepCsvFirst[] = {"index", "scenario", "status", "seed"};
inline constexpr const char* kSweepCsvMetrics[] = {
    "mae_first_deg_s", "mae_last_deg_s", "mae_ratio", "gain_last",
    "phase_last_deg",  "cf_first_hz",    "cf_last_hz"};
inline constexpr int kSweepCsvMetricCount = 7;

// One row of sweep.csv.
struct SweepRow {
  int index = 0;
  std::string scenario;
  std::string paradigm;  // the paradigm's name on a paradigm line (its metrics are empty)
  std::string status;    // sweep_run_state_name: done, running, failed, pending
  std::uint64_t seed = 0;
  std::vector<std::string> swept;             // the swept values, in the order of SweepTable::keys
  double metrics[kSweepCsvMetricCount] = {};  // kSweepCsvMetrics; NaN where the field is empty
  std::string config_hash, run_dir;
};
struct SweepTable {
  std::vector<std::string> keys;  // the swept keys
  bool paradigms = false;         // sweep.csv has the paradigm column
  std::vector<SweepRow> rows;
};

// sweep.csv's text as `vorbench sweep report` writes it, from the manifest and the run
// directories as they are now (write_sweep_csv writes this text). *complete: the complete runs.
std::string sweep_csv(const std::string& sweep_dir, int* complete = nullptr);

// Parses sweep.csv's TEXT (named PATH in errors) against SWEEP's manifest: the header its keys
// give, a row per manifest line with its index and run directory, a state name, numbers. Throws
// RunFileError naming PATH and the line.
SweepTable parse_sweep_csv(const std::string& text, const std::string& path,
                           const SweepManifest& manifest);

// SWEEP/sweep.csv as the last report wrote it; when it is absent (or `fresh`), the table the
// report would write now (sweep_csv), parsed the same way.
SweepTable read_sweep_table(const std::string& sweep_dir, bool fresh = false);

// Writes SWEEP/sweep.csv: one row per manifest line: index, scenario, (paradigm, when the
// manifest has paradigms), status, seed, the swept keys, then (complete runs only; empty otherwise) mae_first_deg_s, mae_last_deg_s, mae_ratio,
// gain_last, phase_last_deg, cf_first_hz, cf_last_hz, config_hash, run_dir. Only what the runs
// computed goes in it (no wall times): the same runs give the same bytes under any executor.
// When the manifest has paradigms, also writes sweep_paradigms.csv (sweep_paradigms_csv).
// Returns the number of complete runs.
int write_sweep_csv(const std::string& sweep_dir);

// sweep_paradigms.csv's columns: these, the swept keys, then kSweepParadigmBlockColumns.
inline constexpr const char* kSweepParadigmFirst[] = {"index", "paradigm", "seed"};
inline constexpr const char* kSweepParadigmBlockColumns[] = {
    "block",          "block_name",          "trials",    "visual_gain", "gain_last",
    "mae_last_deg_s", "trials_to_criterion", "criterion", "run_dir"};
// sweep_paradigms.csv's text: a row per block of every complete paradigm line, in manifest
// order: its index, paradigm name, seed, swept values, then the block's number (1-based), name,
// trials, visual_gain, gain and MAE of its last trial (the block's summary.json),
// trials_to_criterion (the paradigm's paradigm.csv; empty: not reached) and criterion, and the
// block's run directory (relative to runs/). Throws RunFileError for an unreadable block.
std::string sweep_paradigms_csv(const std::string& sweep_dir);

// The Slurm array's index list of `indices` (sorted): ranges a-b joined by ',', then %K when
// max_parallel > 0, e.g. "0-3,7,9-11%2".
std::string slurm_array_spec(const std::vector<int>& indices, int max_parallel);

// Writes SWEEP/slurm/array.sbatch (the array over `indices`, each task `BINARY sweep task SWEEP
// $SLURM_ARRAY_TASK_ID`), gather.sbatch (`BINARY sweep report SWEEP`) and submit.sh (sbatch of
// the array, then of the gather job with --dependency=afterany on it; it prints
// "array JOBID gather JOBID" and appends that line to slurm/jobs). Returns submit.sh's path.
std::string write_slurm_scripts(const std::string& sweep_dir, const SweepSpec& spec,
                                const std::vector<int>& indices, const std::string& binary);

}  // namespace vorbench::experiment
