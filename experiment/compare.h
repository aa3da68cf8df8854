// Comparing two run directories of the same scenario (simulation vs robot, realtime vs batch,
// two seeds), as the paper compares its RT and non-RT runs (§III.B): every difference is B - A.
//
// - Per trial: MAE, gain, phase (wrapped to [-180, 180) deg; only where both gains reach
//   kMinGainForPhase) and CF rate; their mean +- std
//   over the compared trials (population std), mean |diff|, max |diff| and the last trial's.
//   The MAE row is the paper's "difference between MAE evolutions" (0.1165 +- 0.3293 deg/s).
// - Weights: the element-wise difference of the end-of-run PF-PC and MF-VN matrices, mean +- std
//   in nS (the paper's -0.0059 +- 0.0523 nS at PF-PC), and the same for the start matrices.
// - Last-trial traces: B resampled onto A's time grid (one trial is one period, so periodically);
//   the time alignment is the circular shift of B's head velocity that best matches A's (cross
//   correlation, refined to a fraction of a sample); after it, the eye's own lag (B's eye behind
//   A's), the eye amplitude ratio B/A (first harmonic) and the RMS differences of head, eye and
//   retinal slip.
// - A verdict per metric against a tolerance (CompareTolerances; flags of `vorbench compare`).
//
// Runs of different scenarios or schema versions are refused (CompareRefused) unless `force`.
// Different trial counts compare the common trials and the comparison says it is partial;
// nothing is padded. A metric one run did not measure (an imported session has no network) is
// "n/a", never zero.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "experiment/run_dir.h"

namespace vorbench::experiment {

class CompareRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CompareTolerances {
  double mae_deg_s = 1.0;        // mean |diff| of the per-trial MAE
  double gain = 0.05;            // mean |diff| of the per-trial gain
  double phase_deg = 5.0;        // mean |diff| of the per-trial phase
  double cf_rate_hz = 0.5;       // mean |diff| of the per-trial CF rate
  double weight_pfpc_nS = 0.1;   // RMS of the end PF-PC weight differences
  double weight_mfvn_nS = 0.1;   // RMS of the end MF-VN weight differences
  double trace_rms_deg_s = 2.0;  // RMS of the aligned last-trial eye velocity difference
  double delay_ms = 10.0;        // |eye lag| of B behind A in the last trial
  double slip_flow_deg_s = 1.0;  // mean |diff| of the optical-flow slip (runs that measure it)
};

struct CompareOptions {
  CompareTolerances tolerances;
  bool force = false;  // compare runs of different scenarios / schema versions anyway
  // The per-trial statistics over trials first_trial..last_trial only (1-based, inclusive; 0:
  // from the first, to the last common trial): two real-time runs, which are not reproducible
  // step for step, are compared on what they learned (e.g. the last 100 trials), not on the
  // course of their early overshoot. The weights and the last-trial trace are the runs' ends.
  int first_trial = 0, last_trial = 0;
};

struct DiffStats {
  int n = 0;  // values compared (0: not available)
  double mean = NAN, std = NAN, mean_abs = NAN, max_abs = NAN, last = NAN;
  double rms() const { return std::sqrt(mean * mean + std * std); }
};
DiffStats diff_stats(const std::vector<double>& differences);

struct TrialDiff {
  int trial = 0;
  double mae_deg_s = NAN, gain = NAN, phase_deg = NAN, cf_rate_hz = NAN, slip_flow_deg_s = NAN;
};

struct TraceComparison {
  bool available = false;
  std::string note;
  int samples = 0;
  bool resampled = false;            // B's grid differed from A's
  double head_lag_ms = NAN;          // B's head behind A's (the time alignment applied to B)
  double eye_lag_ms = NAN;           // B's eye behind A's, after the alignment (cross-correlation)
  double eye_phase_lag_ms = NAN;     // the same from the first-harmonic phases
  double eye_amplitude_ratio = NAN;  // B / A, first harmonic
  double rms_head_deg_s = NAN, rms_eye_deg_s = NAN, rms_slip_deg_s = NAN;  // aligned
  double rms_eye_unaligned_deg_s = NAN;
};

struct WeightComparison {
  bool available = false;
  std::string note;  // why not, when not
  DiffStats start, end;
};

struct Verdict {
  std::string metric, statistic, unit;
  double value = NAN, tolerance = NAN;
  std::string status;  // "pass", "FAIL", "n/a"
  std::string note;
};

struct Comparison {
  RunData a, b;
  bool partial = false;
  std::vector<std::string> notes;  // partial comparisons, forced mismatches, cut-short runs
  std::vector<TrialDiff> trials;   // the compared trials
  DiffStats mae, gain, phase, cf_rate, slip_flow;
  WeightComparison pfpc, mfvn;
  TraceComparison trace;
  std::vector<Verdict> verdicts;
  bool all_pass() const;
};

// Per-trial phase differences count only where both runs' gains reach this (a still eye has no
// phase to speak of).
constexpr double kMinGainForPhase = 0.02;
// The one threshold for "the eye moves enough to have a lag and a phase worth a verdict": the
// phase and eye-delay verdicts are n/a (with a note) unless the last compared trial's gain of both
// runs reaches it. Below it (a network a few trials into learning, gain ~0.2) the eye's lag and
// phase are those of a small, noisy signal and would decide a comparison on noise.
constexpr double kMinGainForLag = 0.3;

// Phase difference wrapped into [-180, 180).
double wrap_phase_deg(double difference_deg);

// Circular lag (in samples, fractional) of `b` behind `a`: b[k] ~ a[k - lag]. Equal lengths.
double circular_lag_samples(const std::vector<double>& a, const std::vector<double>& b);

Comparison compare_runs(const RunData& a, const RunData& b, const CompareOptions& options);
// Reads both directories (RunFileError on bad input) and compares them.
Comparison compare_run_dirs(const std::string& dir_a, const std::string& dir_b,
                            const CompareOptions& options);

// compare.md (the report with the verdicts), compare.json (every number, for the figures and
// for scripts) and compare_trials.csv (the per-trial differences), atomically, into out_dir.
void write_comparison(const Comparison& c, const std::string& out_dir);
std::string comparison_markdown(const Comparison& c);

// Batch: the run directories (holding summary.json) directly inside each folder, paired by
// scenario name. Compares each pair into out_dir/<scenario>/ and writes out_dir/compare.md with
// one row per scenario; scenarios only on one side are listed (the batch is then partial).
struct BatchComparison {
  std::vector<std::string> scenarios;  // compared
  std::vector<Comparison> results;
  std::vector<std::string> failed;  // "scenario: message"
  std::vector<std::string> only_a, only_b;
  bool partial() const { return !only_a.empty() || !only_b.empty() || !failed.empty(); }
};
BatchComparison compare_batches(const std::string& dir_a, const std::string& dir_b,
                                const std::string& out_dir, const CompareOptions& options);

}  // namespace vorbench::experiment
