// The VOR's measures of one trial: how well the eyes counter-rotate against the head.
//
// - gain and phase of the first (or only) sine of the motion: first-harmonic fits of the eye and
//   the head velocity at its frequency; gain = |eye| / |head|, phase = arg(eye) - arg(head) in
//   [0, 360) (180 = exact counter-rotation). Motions without sines (trapezoid, noise, recording)
//   have no frequency to fit: their gain and phase are the zero-lag least-squares fit
//   eye = b head, gain |b|, phase 180 when b < 0 (counter-rotating) else 0.
// - per component (a sum of sines): the same fit at each component's frequency (exact over the
//   trial when the trial is a common period: the other components are orthogonal to it).
// - MAE: mean |head + eye|; slip ratio: rms(head + eye) / rms(head) (0 = perfect, 1 = no VOR).
#pragma once

#include <vector>

namespace vorbench {

// Per-step record of a trial (for trace_*.csv).
struct TrialTrace {
  std::vector<double> t_s, head_vel_deg_s, eye_vel_deg_s, error_deg_s, output_deg_s, io_ag_input,
      io_ant_input;
  // Eye position and the quick-phase mark (1 during a quick phase and its settling time), empty
  // in traces written before they were recorded.
  std::vector<double> eye_pos_deg, quick_phase;
  void clear();
};

// First-harmonic fit at frequency f of samples y(t): returns the complex amplitude a such that
// y ~ Re(a exp(i 2 pi f t)) + mean.
struct Harmonic {
  double re = 0, im = 0;
  double amplitude() const;
  double phase_rad() const;
};
Harmonic fit_harmonic(const std::vector<double>& t_s, const std::vector<double>& y,
                      double frequency_hz);

// gain, phase in [0, 360) (180 = exact counter-rotation) and MAE (mean |head + eye|) at one
// frequency.
void vor_metrics(const TrialTrace& trace, double frequency_hz, double* gain, double* phase_deg,
                 double* mae_deg_s);

// Zero-lag gain and phase (see above) and MAE, for motions without sines.
void broadband_vor_metrics(const TrialTrace& trace, double* gain, double* phase_deg,
                           double* mae_deg_s);

// rms(error) / rms(head) over the trial (0 when the head did not move).
double slip_ratio(const TrialTrace& trace);

struct ComponentMetrics {
  double frequency_hz = 0, gain = 0, phase_deg = 0;
};

// The metrics of one trial for a motion with these sine frequencies (empty: no sines).
struct VorMeasures {
  double gain = 0, phase_deg = 0, mae_deg_s = 0, slip_ratio = 0;
  std::vector<ComponentMetrics> components;  // one per frequency given
};
VorMeasures measure_trial(const TrialTrace& trace, const std::vector<double>& frequencies_hz);

// The trace without its quick phases (the samples marked in quick_phase): what VOR analyses
// call the desaccaded slow phase. A trace without marks is returned whole.
TrialTrace slow_phase(const TrialTrace& trace);
// Fraction of the trace's samples with the eye within 0.05 deg of +-limit_deg.
double eye_limit_fraction(const TrialTrace& trace, double limit_deg);

}  // namespace vorbench
