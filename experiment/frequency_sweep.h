// The VOR's frequency response (a Bode plot): `vorbench sweep-frequency` runs, from a saved state
// (or an untrained network), a few trials at each frequency in the dark with learning off (both
// plasticity rules off, the olive receiving no slip) and measures the reflex's gain and phase.
// Each frequency is one run directory (DIR/CONDITION/f_<F>Hz, continuing the state afresh); the
// table is DIR/bode.csv and DIR/bode.md, the figure DIR/bode.png (results/plot_bode.py).
//
// Each frequency starts with settle_s of motion that is not measured: the sensed inputs' gain
// control (loop.sensed.gain_control_tau_s, 20 s) must forget the amplitude of the run that saved
// the state before the decoder's scale is that of the sweep's motion (engine/sensed_motion.h).
// The head amplitude peak / (2 pi f) must fit the neck (experiment/scenario.h neck_range): where it
// would not, the peak velocity is lowered to 95 % of the neck's limit, and the table says so.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "experiment/run.h"
#include "experiment/run_dir.h"

namespace vorbench::experiment {

struct SweepOptions {
  std::string scenario = "h90";     // the base scenario (plane, backend, parameters)
  std::vector<std::string> states;  // saved states (files or run directories), a curve each
  bool compare_untrained = false;   // also the untrained network (the only curve without states)
  std::vector<double> frequencies_hz = {0.1, 0.2, 0.5, 1, 1.5, 2, 3, 5};
  double peak_velocity_deg_s = 30;
  int trials_per_frequency = 3;  // measured, after the settling
  double settle_s = 60;          // of motion before the measured trials, at every frequency
  std::string out_dir, scenarios_dir, source_dir, backend;
  std::vector<std::string> sets;  // KEY=VALUE for every run
  bool plots = true, force = false;
};

struct BodePoint {
  std::string condition;  // "untrained" or the state's label
  std::string state;      // the state file or run directory (empty: untrained)
  double frequency_hz = 0, peak_velocity_deg_s = 0, head_amplitude_deg = 0;
  bool peak_lowered = false;  // the neck's range lowered the requested peak
  int settle_trials = 0, measured_trials = 0;
  // Over the measured trials: the mean gain and its standard deviation, the circular mean of the
  // phase (vor_metrics' convention, 180 = compensatory) and the eye's lead over the ideal
  // compensatory eye (phase - 180, in (-180, 180]); and the last trial's.
  double gain = 0, gain_sd = 0, phase_deg = 0, eye_lead_deg = 0, gain_last = 0, phase_last_deg = 0;
  std::string run_dir;  // relative to the sweep's folder
};

// The peak velocity the sweep uses at `frequency_hz` (the requested one, or 95 % of what the
// neck's range allows) and whether it was lowered.
double sweep_peak_velocity_deg_s(Plane plane, double frequency_hz, double requested_deg_s,
                                 bool* lowered);

// bode.csv's columns, in order: bode_csv writes them, read_bode_csv checks them (one definition).
inline constexpr const char* kBodeCsvColumns[] = {"condition",     "state",
                                                  "frequency_hz",  "peak_velocity_deg_s",
                                                  "peak_lowered",  "head_amplitude_deg",
                                                  "settle_trials", "measured_trials",
                                                  "gain",          "gain_sd",
                                                  "phase_deg",     "eye_lead_deg",
                                                  "gain_last",     "phase_last_deg",
                                                  "run_dir"};
inline constexpr int kBodeCsvColumnCount = 15;
inline constexpr const char* kBodeCsv = "bode.csv";

std::string bode_csv(const std::vector<BodePoint>& points);
// A sweep's bode.csv (the file, or the folder holding it), checked: the header, every row's
// fields (finite numbers, frequencies in (0, 5] Hz, peak_lowered 0 or 1, whole trial counts, a
// condition and a run directory), each line with its line end. Errors are RunFileErrors naming
// the file and the line (experiment/run_dir.h). No row: a sweep stopped before its first point.
std::vector<BodePoint> read_bode_csv(const std::string& path);
std::string bode_markdown(const SweepOptions& options, const std::vector<BodePoint>& points);

struct SweepResult {
  std::vector<BodePoint> points;
  std::string csv_path, md_path, figure_path;
  std::string error;  // empty: every run and output done
  int interrupted_by = 0;
  bool ok() const { return error.empty(); }
};

// Progress after every trial: (run 1-based, runs, trials done in all, trials in all, wall s).
using SweepProgress = std::function<void(int, int, int, int, double)>;

// Throws std::invalid_argument / ScenarioError for bad options (before anything is written).
SweepResult run_frequency_sweep(const SweepOptions& options, const SweepProgress& progress);

}  // namespace vorbench::experiment
