#include "engine/vor_metrics.h"

#include <cmath>
#include <numbers>

namespace vorbench {

void TrialTrace::clear() {
  for (auto* v : {&t_s, &head_vel_deg_s, &eye_vel_deg_s, &error_deg_s, &output_deg_s, &io_ag_input,
                  &io_ant_input, &eye_pos_deg, &quick_phase})
    v->clear();
}

double Harmonic::amplitude() const { return std::hypot(re, im); }
double Harmonic::phase_rad() const { return std::atan2(im, re); }

Harmonic fit_harmonic(const std::vector<double>& t, const std::vector<double>& y, double f) {
  // Least squares of y = m + a cos(wt) + b sin(wt) over the samples (exact for whole periods,
  // robust for partial ones).
  const double w = 2.0 * std::numbers::pi * f;
  double s[3][3] = {}, r[3] = {};
  for (size_t k = 0; k < t.size(); ++k) {
    const double basis[3] = {1.0, std::cos(w * t[k]), std::sin(w * t[k])};
    for (int i = 0; i < 3; ++i) {
      r[i] += basis[i] * y[k];
      for (int j = 0; j < 3; ++j) s[i][j] += basis[i] * basis[j];
    }
  }
  // Solve the 3x3 normal equations (Cramer's rule).
  auto det3 = [](double m[3][3]) {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  };
  const double d = det3(s);
  if (std::fabs(d) < 1e-300) return {};
  double coef[3];
  for (int c = 0; c < 3; ++c) {
    double m[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m[i][j] = j == c ? r[i] : s[i][j];
    coef[c] = det3(m) / d;
  }
  // a cos + b sin = Re((a - i b) e^{iwt}).
  return {coef[1], -coef[2]};
}

namespace {

double mean_abs(const std::vector<double>& x) {
  double sum = 0;
  for (double v : x) sum += std::fabs(v);
  return x.empty() ? 0.0 : sum / static_cast<double>(x.size());
}

void gain_phase(const TrialTrace& tr, double f, double* gain, double* phase_deg) {
  const Harmonic h = fit_harmonic(tr.t_s, tr.head_vel_deg_s, f);
  const Harmonic e = fit_harmonic(tr.t_s, tr.eye_vel_deg_s, f);
  *gain = h.amplitude() > 0 ? e.amplitude() / h.amplitude() : 0.0;
  double ph = (e.phase_rad() - h.phase_rad()) * 180.0 / std::numbers::pi;
  ph = std::fmod(ph, 360.0);
  if (ph < 0) ph += 360.0;
  *phase_deg = ph;
}

}  // namespace

void vor_metrics(const TrialTrace& tr, double f, double* gain, double* phase_deg, double* mae) {
  gain_phase(tr, f, gain, phase_deg);
  *mae = mean_abs(tr.error_deg_s);
}

void broadband_vor_metrics(const TrialTrace& tr, double* gain, double* phase_deg, double* mae) {
  double he = 0, hh = 0;
  for (size_t k = 0; k < tr.head_vel_deg_s.size(); ++k) {
    he += tr.head_vel_deg_s[k] * tr.eye_vel_deg_s[k];
    hh += tr.head_vel_deg_s[k] * tr.head_vel_deg_s[k];
  }
  const double b = hh > 0 ? he / hh : 0.0;
  *gain = std::fabs(b);
  *phase_deg = b < 0 ? 180.0 : 0.0;
  *mae = mean_abs(tr.error_deg_s);
}

double slip_ratio(const TrialTrace& tr) {
  double ee = 0, hh = 0;
  for (double v : tr.error_deg_s) ee += v * v;
  for (double v : tr.head_vel_deg_s) hh += v * v;
  return hh > 0 ? std::sqrt(ee / hh) : 0.0;
}

VorMeasures measure_trial(const TrialTrace& tr, const std::vector<double>& frequencies_hz) {
  VorMeasures m;
  if (frequencies_hz.empty())
    broadband_vor_metrics(tr, &m.gain, &m.phase_deg, &m.mae_deg_s);
  else
    vor_metrics(tr, frequencies_hz.front(), &m.gain, &m.phase_deg, &m.mae_deg_s);
  m.slip_ratio = slip_ratio(tr);
  for (double f : frequencies_hz) {
    ComponentMetrics c;
    c.frequency_hz = f;
    gain_phase(tr, f, &c.gain, &c.phase_deg);
    m.components.push_back(c);
  }
  return m;
}

TrialTrace slow_phase(const TrialTrace& tr) {
  if (tr.quick_phase.size() != tr.t_s.size()) return tr;
  TrialTrace out;
  for (size_t k = 0; k < tr.t_s.size(); ++k) {
    if (tr.quick_phase[k] != 0) continue;
    out.t_s.push_back(tr.t_s[k]);
    out.head_vel_deg_s.push_back(tr.head_vel_deg_s[k]);
    out.eye_vel_deg_s.push_back(tr.eye_vel_deg_s[k]);
    out.error_deg_s.push_back(tr.error_deg_s[k]);
    out.output_deg_s.push_back(tr.output_deg_s[k]);
    out.io_ag_input.push_back(tr.io_ag_input[k]);
    out.io_ant_input.push_back(tr.io_ant_input[k]);
    out.eye_pos_deg.push_back(tr.eye_pos_deg[k]);
    out.quick_phase.push_back(0.0);
  }
  return out;
}

double eye_limit_fraction(const TrialTrace& tr, double limit_deg) {
  if (tr.eye_pos_deg.empty()) return 0.0;
  // Within 0.05 deg of the limit counts as at it (the backends stop the joint there).
  long long at = 0;
  for (double x : tr.eye_pos_deg) at += std::fabs(x) >= limit_deg - 0.05;
  return static_cast<double>(at) / static_cast<double>(tr.eye_pos_deg.size());
}

}  // namespace vorbench
