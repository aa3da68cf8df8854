#include "experiment/compare.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>

#include "common/atomic_file.h"
#include "common/markdown.h"

namespace vorbench::experiment {

namespace fs = std::filesystem;

namespace {

std::string num(double v, const char* format = "%.4g") {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v + 0.0);  // + 0.0: no "-0"
  return buf;
}

std::string cell(const std::string& text) { return markdown_cell(text); }

std::string pm(const DiffStats& s) { return s.n > 0 ? num(s.mean) + " ± " + num(s.std) : "n/a"; }

std::string describe_run(const RunData& r) {
  const RunSummary& s = r.summary;
  std::ostringstream os;
  os << s.scenario << " (" << motion_description(s) << "), "
     << (s.backend.empty() ? "?" : s.backend) << " backend";
  if (s.source != "run") os << ", recorded session (" << s.source << ")";
  if (!s.seed.empty()) os << ", seed " << s.seed;
  os << ", " << r.trials.size() << " trials" << (s.realtime ? ", realtime" : "") << ", schema "
     << s.schema_version;
  return os.str();
}

// Value of a periodic signal sampled at (t[k], y[k]) with period T, at time x (linear).
double periodic_value(const std::vector<double>& t, const std::vector<double>& y, double period,
                      double x) {
  const double t0 = t.front();
  double u = std::fmod(x - t0, period);
  if (u < 0) u += period;
  u += t0;
  const auto it = std::upper_bound(t.begin(), t.end(), u);
  if (it == t.begin()) return y.front();
  const std::size_t hi = static_cast<std::size_t>(it - t.begin());
  if (hi == t.size()) {  // between the last sample and the first one a period later
    const double span = t.front() + period - t.back();
    const double w = span > 0 ? (u - t.back()) / span : 0.0;
    return y.back() + w * (y.front() - y.back());
  }
  const std::size_t lo = hi - 1;
  const double w = (u - t[lo]) / (t[hi] - t[lo]);
  return y[lo] + w * (y[hi] - y[lo]);
}

std::vector<double> resample(const std::vector<double>& t_from, const std::vector<double>& y,
                             double period, const std::vector<double>& t_to, double shift_s) {
  std::vector<double> out(t_to.size());
  for (std::size_t k = 0; k < t_to.size(); ++k)
    out[k] = periodic_value(t_from, y, period, t_to[k] + shift_s);
  return out;
}

double rms_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += (b[k] - a[k]) * (b[k] - a[k]);
  return a.empty() ? NAN : std::sqrt(sum / static_cast<double>(a.size()));
}

TraceComparison compare_traces(const RunData& a, const RunData& b) {
  TraceComparison c;
  const TrialTrace& ta = a.trace_last;
  const TrialTrace& tb = b.trace_last;
  const double f = a.summary.frequency_hz;
  const double period = 1.0 / f;
  if (ta.t_s.empty() || tb.t_s.empty()) {
    c.note = std::string(ta.t_s.empty() ? "A" : "B") +
             " has no last-trial trace (an unfinished run); not compared";
    return c;
  }
  c.samples = static_cast<int>(ta.t_s.size());
  c.resampled = ta.t_s.size() != tb.t_s.size();
  for (std::size_t k = 0; !c.resampled && k < ta.t_s.size(); ++k)
    c.resampled = std::fabs(ta.t_s[k] - tb.t_s[k]) > 1e-9;
  const double dt = (ta.t_s.back() - ta.t_s.front()) / static_cast<double>(ta.t_s.size() - 1);
  if (ta.t_s.back() - ta.t_s.front() > 1.05 * period ||
      tb.t_s.back() - tb.t_s.front() > 1.05 * period) {
    c.note = "a last-trial trace spans more than one period of the head motion; not aligned";
    return c;
  }
  const auto head_b = resample(tb.t_s, tb.head_vel_deg_s, period, ta.t_s, 0.0);
  const auto eye_b = resample(tb.t_s, tb.eye_vel_deg_s, period, ta.t_s, 0.0);
  c.head_lag_ms = circular_lag_samples(ta.head_vel_deg_s, head_b) * dt * 1e3;
  c.rms_eye_unaligned_deg_s = rms_difference(ta.eye_vel_deg_s, eye_b);
  // B delayed by L means b(t) = a(t - L): a's time t is b's time t + L.
  const double shift_s = c.head_lag_ms * 1e-3;
  const auto head_al = resample(tb.t_s, tb.head_vel_deg_s, period, ta.t_s, shift_s);
  const auto eye_al = resample(tb.t_s, tb.eye_vel_deg_s, period, ta.t_s, shift_s);
  const auto slip_al = resample(tb.t_s, tb.error_deg_s, period, ta.t_s, shift_s);
  c.rms_head_deg_s = rms_difference(ta.head_vel_deg_s, head_al);
  c.rms_eye_deg_s = rms_difference(ta.eye_vel_deg_s, eye_al);
  c.rms_slip_deg_s = rms_difference(ta.error_deg_s, slip_al);
  c.eye_lag_ms = circular_lag_samples(ta.eye_vel_deg_s, eye_al) * dt * 1e3;
  const Harmonic ha = fit_harmonic(ta.t_s, ta.eye_vel_deg_s, f);
  const Harmonic hb = fit_harmonic(ta.t_s, eye_al, f);
  if (ha.amplitude() > 1e-12) {
    c.eye_amplitude_ratio = hb.amplitude() / ha.amplitude();
    const double dphase =
        wrap_phase_deg((hb.phase_rad() - ha.phase_rad()) * 180.0 / std::numbers::pi);
    c.eye_phase_lag_ms = -dphase / (360.0 * f) * 1e3;
  }
  c.available = true;
  return c;
}

WeightComparison compare_weights(const RunData& a, const RunData& b, bool pfpc) {
  WeightComparison w;
  const char* name = pfpc ? "PF-PC" : "MF-VN";
  if (!a.summary.network || !b.summary.network) {
    w.note = std::string(!a.summary.network ? "A" : "B") +
             " is a recorded session without a network (no weights)";
    return w;
  }
  const WeightMatrix& as = pfpc ? a.pfpc_start : a.mfvn_start;
  const WeightMatrix& ae = pfpc ? a.pfpc_end : a.mfvn_end;
  const WeightMatrix& bs = pfpc ? b.pfpc_start : b.mfvn_start;
  const WeightMatrix& be = pfpc ? b.pfpc_end : b.mfvn_end;
  if (as.empty() || ae.empty() || bs.empty() || be.empty()) {
    w.note = std::string(as.empty() || ae.empty() ? "A" : "B") + " lacks its " + name +
             " weights (an unfinished run); not compared";
    return w;
  }
  if (as.rows != bs.rows || as.cols != bs.cols || ae.rows != be.rows || ae.cols != be.cols) {
    w.note = std::string("the ") + name + " matrices differ in shape (" + std::to_string(ae.rows) +
             " x " + std::to_string(ae.cols) + " vs " + std::to_string(be.rows) + " x " +
             std::to_string(be.cols) + ")";
    return w;
  }
  auto stats = [](const WeightMatrix& x, const WeightMatrix& y) {
    std::vector<double> d(x.values.size());
    for (std::size_t i = 0; i < d.size(); ++i)
      d[i] = static_cast<double>(y.values[i]) - static_cast<double>(x.values[i]);
    return diff_stats(d);
  };
  w.start = stats(as, bs);
  w.end = stats(ae, be);
  w.available = true;
  return w;
}

Verdict verdict(const std::string& metric, const std::string& statistic, const std::string& unit,
                double value, double tolerance, const std::string& why_not = "") {
  Verdict v{metric, statistic, unit, value, tolerance, "", why_not};
  if (!std::isfinite(value))
    v.status = "n/a";
  else
    v.status = std::fabs(value) <= tolerance ? "pass" : "FAIL";
  return v;
}

std::string stats_json(const DiffStats& s) {
  return "{\"n\": " + std::to_string(s.n) + ", \"mean\": " + json_number(s.mean) +
         ", \"std\": " + json_number(s.std) + ", \"mean_abs\": " + json_number(s.mean_abs) +
         ", \"max_abs\": " + json_number(s.max_abs) + ", \"last\": " + json_number(s.last) + "}";
}

std::string run_json(const RunData& r) {
  const RunSummary& s = r.summary;
  return "{\"dir\": " + json_string(fs::absolute(r.dir).string()) +
         ", \"scenario\": " + json_string(s.scenario) + ", \"backend\": " + json_string(s.backend) +
         ", \"source\": " + json_string(s.source) + ", \"seed\": " + json_string(s.seed) +
         ", \"plane\": " + json_string(s.plane) +
         ", \"peak_velocity_deg_s\": " + json_number(s.peak_velocity_deg_s) +
         ", \"frequency_hz\": " + json_number(s.frequency_hz) +
         ", \"motion\": " + (s.motion ? *s.motion : std::string("null")) +
         ", \"trials\": " + std::to_string(r.trials.size()) +
         ", \"network\": " + (s.network ? "true" : "false") +
         ", \"schema_version\": " + std::to_string(s.schema_version) + "}";
}

std::string comparison_json(const Comparison& c) {
  std::ostringstream js;
  js << "{\n  \"schema_version\": 1,\n  \"a\": " << run_json(c.a) << ",\n  \"b\": " << run_json(c.b)
     << ",\n  \"partial\": " << (c.partial ? "true" : "false") << ",\n  \"notes\": [";
  for (std::size_t i = 0; i < c.notes.size(); ++i) js << (i ? ", " : "") << json_string(c.notes[i]);
  js << "],\n  \"trials_compared\": " << c.trials.size()
     << ",\n  \"mae_deg_s\": " << stats_json(c.mae) << ",\n  \"gain\": " << stats_json(c.gain)
     << ",\n  \"phase_deg\": " << stats_json(c.phase)
     << ",\n  \"cf_rate_hz\": " << stats_json(c.cf_rate)
     << ",\n  \"slip_flow_deg_s\": " << stats_json(c.slip_flow);
  for (const auto* w : {&c.pfpc, &c.mfvn})
    js << ",\n  \"weights_" << (w == &c.pfpc ? "pfpc" : "mfvn")
       << "_nS\": {\"available\": " << (w->available ? "true" : "false")
       << ", \"note\": " << json_string(w->note) << ", \"start\": " << stats_json(w->start)
       << ", \"end\": " << stats_json(w->end) << "}";
  const TraceComparison& t = c.trace;
  js << ",\n  \"last_trial\": {\"available\": " << (t.available ? "true" : "false")
     << ", \"note\": " << json_string(t.note) << ", \"samples\": " << t.samples
     << ", \"resampled\": " << (t.resampled ? "true" : "false")
     << ", \"head_lag_ms\": " << json_number(t.head_lag_ms)
     << ", \"eye_lag_ms\": " << json_number(t.eye_lag_ms)
     << ", \"eye_phase_lag_ms\": " << json_number(t.eye_phase_lag_ms)
     << ", \"eye_amplitude_ratio\": " << json_number(t.eye_amplitude_ratio)
     << ", \"rms_head_deg_s\": " << json_number(t.rms_head_deg_s)
     << ", \"rms_eye_deg_s\": " << json_number(t.rms_eye_deg_s)
     << ", \"rms_slip_deg_s\": " << json_number(t.rms_slip_deg_s)
     << ", \"rms_eye_unaligned_deg_s\": " << json_number(t.rms_eye_unaligned_deg_s) << "}";
  js << ",\n  \"verdicts\": [";
  for (std::size_t i = 0; i < c.verdicts.size(); ++i) {
    const Verdict& v = c.verdicts[i];
    js << (i ? "," : "") << "\n    {\"metric\": " << json_string(v.metric)
       << ", \"statistic\": " << json_string(v.statistic) << ", \"value\": " << json_number(v.value)
       << ", \"tolerance\": " << json_number(v.tolerance) << ", \"unit\": " << json_string(v.unit)
       << ", \"status\": " << json_string(v.status) << "}";
  }
  js << "\n  ],\n  \"all_pass\": " << (c.all_pass() ? "true" : "false") << "\n}\n";
  return js.str();
}

std::string trials_diff_csv(const Comparison& c) {
  auto field = [](double v) { return std::isfinite(v) ? format_number(v) : std::string(); };
  std::ostringstream os;
  os << "trial,mae_a_deg_s,mae_b_deg_s,d_mae_deg_s,gain_a,gain_b,d_gain,phase_a_deg,phase_b_deg,"
        "d_phase_deg,cf_a_hz,cf_b_hz,d_cf_rate_hz,slip_flow_a_deg_s,slip_flow_b_deg_s,"
        "d_slip_flow_deg_s\n";
  for (std::size_t i = 0; i < c.trials.size(); ++i) {
    const TrialRow& ra = c.a.trials[i];
    const TrialRow& rb = c.b.trials[i];
    const TrialDiff& d = c.trials[i];
    os << d.trial << ',' << field(ra.mae_deg_s) << ',' << field(rb.mae_deg_s) << ','
       << field(d.mae_deg_s) << ',' << field(ra.gain) << ',' << field(rb.gain) << ','
       << field(d.gain) << ',' << field(ra.phase_deg) << ',' << field(rb.phase_deg) << ','
       << field(d.phase_deg) << ',' << field(ra.cf_rate_hz) << ',' << field(rb.cf_rate_hz) << ','
       << field(d.cf_rate_hz) << ',' << field(ra.slip_flow_deg_s) << ','
       << field(rb.slip_flow_deg_s) << ',' << field(d.slip_flow_deg_s) << '\n';
  }
  return os.str();
}

}  // namespace

DiffStats diff_stats(const std::vector<double>& differences) {
  DiffStats s;
  double sum = 0, sum_abs = 0, max_abs = 0;
  for (double d : differences) {
    if (!std::isfinite(d)) continue;
    ++s.n;
    sum += d;
    sum_abs += std::fabs(d);
    max_abs = std::max(max_abs, std::fabs(d));
    s.last = d;
  }
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  double sq = 0;
  for (double d : differences)
    if (std::isfinite(d)) sq += (d - s.mean) * (d - s.mean);
  s.std = std::sqrt(sq / s.n);
  s.mean_abs = sum_abs / s.n;
  s.max_abs = max_abs;
  return s;
}

bool Comparison::all_pass() const {
  for (const Verdict& v : verdicts)
    if (v.status == "FAIL") return false;
  return true;
}

double wrap_phase_deg(double d) {
  if (d >= -180.0 && d < 180.0) return d;  // exact when already in range
  d = std::fmod(d + 180.0, 360.0);
  if (d < 0) d += 360.0;
  return d - 180.0;
}

double circular_lag_samples(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  if (n < 3 || b.size() != n) return NAN;
  double ma = 0, mb = 0;
  for (std::size_t k = 0; k < n; ++k) ma += a[k], mb += b[k];
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  auto corr = [&](long long s) {
    double sum = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t j =
          static_cast<std::size_t>(((static_cast<long long>(k) + s) % static_cast<long long>(n) +
                                    static_cast<long long>(n)) %
                                   static_cast<long long>(n));
      sum += (a[k] - ma) * (b[j] - mb);
    }
    return sum;
  };
  // b[k] = a[k - L] correlates best with a when shifted by s = L.
  long long best = 0;
  double best_c = -INFINITY;
  std::vector<double> c(n);
  for (std::size_t s = 0; s < n; ++s) {
    c[s] = corr(static_cast<long long>(s));
    if (c[s] > best_c) best_c = c[s], best = static_cast<long long>(s);
  }
  const double cm = c[(best + n - 1) % n], cp = c[(best + 1) % n];
  const double denom = cm - 2 * best_c + cp;
  double frac = std::fabs(denom) > 1e-300 ? 0.5 * (cm - cp) / denom : 0.0;
  if (std::fabs(frac) < 1e-9) frac = 0.0;  // rounding of the sums, not a lag
  double lag = static_cast<double>(best) + std::clamp(frac, -0.5, 0.5);
  if (lag > static_cast<double>(n) / 2) lag -= static_cast<double>(n);
  return lag;
}

Comparison compare_runs(const RunData& a, const RunData& b, const CompareOptions& o) {
  Comparison c;
  c.a = a;
  c.b = b;
  const RunSummary& sa = a.summary;
  const RunSummary& sb = b.summary;
  const bool same_motion =
      sa.plane == sb.plane && std::fabs(sa.frequency_hz - sb.frequency_hz) < 1e-9 &&
      std::fabs(sa.peak_velocity_deg_s - sb.peak_velocity_deg_s) < 1e-9 &&
      // Runs before the motion object (and imports) have none: the
      // sinusoid above says it all.
      (!sa.motion || !sb.motion || motion_description(sa) == motion_description(sb));
  if (sa.scenario != sb.scenario || !same_motion) {
    const std::string msg = a.dir + " is scenario " + describe_run(a) + ", but " + b.dir +
                            " is scenario " + describe_run(b) +
                            ": runs of different scenarios do not compare";
    if (!o.force) throw CompareRefused(msg + " (pass --force to compare them anyway)");
    c.notes.push_back("forced: " + msg);
  }
  if (sa.schema_version != sb.schema_version || sa.schema_version != kRunSchemaVersion) {
    const std::string msg = "schema versions differ: " + a.dir + "/summary.json has " +
                            std::to_string(sa.schema_version) + ", " + b.dir +
                            "/summary.json has " + std::to_string(sb.schema_version) +
                            " (this vorbench writes " + std::to_string(kRunSchemaVersion) + ")";
    if (!o.force) throw CompareRefused(msg + "; pass --force to compare them anyway");
    c.notes.push_back("forced: " + msg);
  }
  // An unfinished run (incomplete, failed or interrupted) is compared as far as it got.
  for (const RunData* r : {&a, &b})
    if (r->status != RunStatus::kComplete) {
      c.partial = true;
      c.notes.push_back("partial: " + r->dir + " is " + run_status_name(r->status) + " (" +
                        std::to_string(r->trials.size()) + " of " +
                        std::to_string(r->summary.trials) +
                        " trials); the trials it has are compared");
    }
  for (const auto& n : a.notes) c.notes.push_back("A: " + n);
  for (const auto& n : b.notes) c.notes.push_back("B: " + n);

  const std::size_t n = std::min(a.trials.size(), b.trials.size());
  if (a.trials.size() != b.trials.size()) {
    c.partial = true;
    const bool a_longer = a.trials.size() > b.trials.size();
    const RunData& shorter = a_longer ? b : a;
    const RunData& longer = a_longer ? a : b;
    c.notes.push_back(
        "partial: " + (fs::path(shorter.dir) / "trials.csv").string() + " ends at line " +
        std::to_string(shorter.trials.size() + 1) + " (" + std::to_string(shorter.trials.size()) +
        " trials) while " + (fs::path(longer.dir) / "trials.csv").string() + " has " +
        std::to_string(longer.trials.size()) + "; only trials 1-" + std::to_string(n) +
        " are compared, the rest of " + longer.dir + " is left out (not padded)");
  }
  if (!a.notes.empty() || !b.notes.empty()) c.partial = true;
  std::size_t lo = 0, hi = n;
  if (o.first_trial > 0 || o.last_trial > 0) {
    lo = o.first_trial > 0 ? static_cast<std::size_t>(o.first_trial - 1) : 0;
    hi = o.last_trial > 0 ? std::min(n, static_cast<std::size_t>(o.last_trial)) : n;
    if (lo >= hi)
      throw CompareRefused("--trials " + std::to_string(lo + 1) + "-" +
                           std::to_string(o.last_trial > 0 ? o.last_trial : n) +
                           " selects no trial: the runs have " + std::to_string(n) +
                           " trials in common. Fix: give FROM-TO within 1-" + std::to_string(n));
    c.notes.push_back("trials " + std::to_string(lo + 1) + "-" + std::to_string(hi) + " of " +
                      std::to_string(n) + " compared (--trials); the weights and the trace are " +
                      "the runs' ends");
  }
  std::vector<double> d_mae, d_gain, d_phase, d_cf, d_slip;
  for (std::size_t i = lo; i < hi; ++i) {
    const TrialRow& ra = a.trials[i];
    const TrialRow& rb = b.trials[i];
    TrialDiff d;
    d.trial = ra.trial;
    d.mae_deg_s = rb.mae_deg_s - ra.mae_deg_s;
    d.gain = rb.gain - ra.gain;
    // The phase of an eye that hardly moves is noise: compared only where both gains count.
    d.phase_deg = std::min(ra.gain, rb.gain) >= kMinGainForPhase
                      ? wrap_phase_deg(rb.phase_deg - ra.phase_deg)
                      : NAN;
    d.cf_rate_hz = rb.cf_rate_hz - ra.cf_rate_hz;  // NaN when either did not measure it
    d.slip_flow_deg_s = rb.slip_flow_deg_s - ra.slip_flow_deg_s;
    c.trials.push_back(d);
    d_mae.push_back(d.mae_deg_s);
    d_gain.push_back(d.gain);
    d_phase.push_back(d.phase_deg);
    d_cf.push_back(d.cf_rate_hz);
    d_slip.push_back(d.slip_flow_deg_s);
  }
  c.mae = diff_stats(d_mae);
  c.gain = diff_stats(d_gain);
  c.phase = diff_stats(d_phase);
  c.cf_rate = diff_stats(d_cf);
  c.slip_flow = diff_stats(d_slip);
  c.pfpc = compare_weights(a, b, true);
  c.mfvn = compare_weights(a, b, false);
  c.trace = compare_traces(a, b);
  if (!c.pfpc.available || !c.mfvn.available || c.cf_rate.n == 0 || !c.trace.available)
    c.partial = true;

  const CompareTolerances& t = o.tolerances;
  const std::string cf_why = c.cf_rate.n == 0 ? "not measured in a recorded session" : "";
  // The eye's lag and phase need an eye that moves: held back unless the last trial's gain of
  // both runs reaches kMinGainForLag.
  std::string lag_why = c.trace.note;
  double phase_value = c.phase.mean_abs;
  double lag_value = std::fabs(c.trace.eye_lag_ms);
  if (hi > lo) {
    const double ga = a.trials[hi - 1].gain, gb = b.trials[hi - 1].gain;
    if (!(std::min(ga, gb) >= kMinGainForLag)) {
      lag_why = "held back: the last compared trial's gain is " + num(ga) + " in A and " + num(gb) +
                " in B, below " + num(kMinGainForLag) +
                " in at least one; an eye that moves so little has no lag or phase to compare";
      c.notes.push_back("lag and phase verdicts " + lag_why);
      phase_value = lag_value = NAN;
    }
  }
  c.verdicts = {
      verdict("MAE per trial", "mean |B - A|", "deg/s", c.mae.mean_abs, t.mae_deg_s),
      verdict("gain per trial", "mean |B - A|", "", c.gain.mean_abs, t.gain),
      verdict("phase per trial", "mean |B - A|", "deg", phase_value, t.phase_deg,
              std::isfinite(phase_value) ? "" : lag_why),
      verdict("CF rate per trial", "mean |B - A|", "Hz", c.cf_rate.mean_abs, t.cf_rate_hz, cf_why),
      verdict("PF-PC weights (end)", "RMS of B - A", "nS",
              c.pfpc.available ? c.pfpc.end.rms() : NAN, t.weight_pfpc_nS, c.pfpc.note),
      verdict("MF-VN weights (end)", "RMS of B - A", "nS",
              c.mfvn.available ? c.mfvn.end.rms() : NAN, t.weight_mfvn_nS, c.mfvn.note),
      verdict("last-trial eye velocity", "RMS of B - A, aligned", "deg/s", c.trace.rms_eye_deg_s,
              t.trace_rms_deg_s, c.trace.note),
      verdict("last-trial eye delay", "|lag of B behind A|", "ms", lag_value, t.delay_ms, lag_why),
  };
  if (a.has_slip_column || b.has_slip_column)
    c.verdicts.push_back(verdict("optical-flow slip per trial", "mean |B - A|", "deg/s",
                                 c.slip_flow.mean_abs, t.slip_flow_deg_s,
                                 c.slip_flow.n == 0 ? "not measured in both runs" : ""));
  return c;
}

Comparison compare_run_dirs(const std::string& dir_a, const std::string& dir_b,
                            const CompareOptions& options) {
  return compare_runs(read_run(dir_a), read_run(dir_b), options);
}

std::string comparison_markdown(const Comparison& c) {
  std::ostringstream md;
  md << "# Run comparison: " << c.a.summary.scenario << "\n\n"
     << "- A: `" << c.a.dir << "`: " << describe_run(c.a) << "\n"
     << "- B: `" << c.b.dir << "`: " << describe_run(c.b) << "\n\n"
     << "Every difference is B - A. Mean ± std over the compared trials (population std), as "
        "the paper's §III.B compares its runs.\n\n";
  if (c.partial)
    md << "**Partial comparison.** Some metrics could not be compared on every trial "
          "or at all; see the notes. Nothing was padded.\n\n";
  if (!c.notes.empty()) {
    md << "## Notes\n\n";
    for (const auto& n : c.notes) md << "- " << n << "\n";
    md << "\n";
  }
  md << "## Verdicts\n\n| metric | statistic | value | tolerance | verdict "
        "|\n|---|---|---|---|---|\n";
  for (const Verdict& v : c.verdicts) {
    const std::string unit = v.unit.empty() ? "" : " " + v.unit;
    md << "| " << cell(v.metric) << " | " << cell(v.statistic) << " | "
       << (std::isfinite(v.value) ? num(v.value) + unit : "n/a") << " | " << num(v.tolerance)
       << unit << " | " << v.status << cell(v.note.empty() ? "" : " (" + v.note + ")") << " |\n";
  }
  md << "\nOverall: " << (c.all_pass() ? "**pass**" : "**FAIL**")
     << " (tolerances set by `vorbench compare --tol-*`).\n\n";
  md << "## Per-trial differences (" << c.trials.size() << " trials compared)\n\n"
     << "| metric | mean ± std | mean abs | max abs | last trial | trials |\n"
     << "|---|---|---|---|---|---|\n";
  std::string phase_note;
  auto row = [&](const char* name, const DiffStats& s) {
    md << "| " << name << " | " << pm(s) << " | " << num(s.mean_abs) << " | " << num(s.max_abs)
       << " | " << num(s.last) << " | " << s.n << " |\n";
  };
  row("MAE (deg/s)", c.mae);
  row("gain", c.gain);
  row("phase (deg)", c.phase);
  if (c.phase.n < static_cast<int>(c.trials.size()))
    phase_note = "Phase differences leave out the " +
                 std::to_string(c.trials.size() - static_cast<std::size_t>(c.phase.n)) +
                 " trials where a gain is below " + num(kMinGainForPhase) +
                 " (the phase of an eye that hardly moves is undefined).\n";
  row("CF rate (Hz)", c.cf_rate);
  if (c.slip_flow.n > 0) row("optical-flow slip (deg/s)", c.slip_flow);
  md << "\n"
     << phase_note
     << "The MAE row is the difference between the MAE evolutions (the paper reports "
        "0.1165 ± 0.3293 deg/s between its RT and non-RT runs).\n\n";
  md << "## Weight distributions (element-wise B - A, nS)\n\n| synapses | start | end "
        "|\n|---|---|---|\n";
  for (const auto* w : {&c.pfpc, &c.mfvn}) {
    md << "| " << (w == &c.pfpc ? "PF-PC" : "MF-VN") << " | ";
    if (w->available)
      md << pm(w->start) << " | " << pm(w->end) << " |\n";
    else
      md << "n/a (" << cell(w->note) << ") | n/a |\n";
  }
  md << "\n(The paper: -0.0059 ± 0.0523 nS at PF-PC and 0.00003 ± 0.0776 nS at MF-VN.)\n\n";
  const TraceComparison& t = c.trace;
  md << "## Last-trial traces\n\n";
  if (!t.available) {
    md << "Not compared: " << t.note << "\n";
  } else {
    md << "- samples: " << t.samples << (t.resampled ? " (B resampled onto A's time grid)" : "")
       << "\n- time alignment: B's head lags A's by " << num(t.head_lag_ms)
       << " ms (B shifted by it)"
       << "\n- eye: B lags A by " << num(t.eye_lag_ms) << " ms (cross-correlation), "
       << num(t.eye_phase_lag_ms) << " ms (first-harmonic phase); amplitude ratio B/A "
       << num(t.eye_amplitude_ratio, "%.5g") << "\n- RMS difference after alignment: head "
       << num(t.rms_head_deg_s) << ", eye " << num(t.rms_eye_deg_s) << ", retinal slip "
       << num(t.rms_slip_deg_s)
       << " deg/s (eye without alignment: " << num(t.rms_eye_unaligned_deg_s) << " deg/s)\n";
  }
  md << "\n## Files\n\n- compare_trials.csv: per-trial values of A and B and their differences\n"
     << "- compare.json: every number above\n"
     << "- compare_mae.png, compare_last_trial.png, compare_weights.png (with a network), "
        "compare_slip.png (with optical-flow slip): overlays of A and B\n";
  return md.str();
}

void write_comparison(const Comparison& c, const std::string& out_dir) {
  fs::create_directories(out_dir);
  auto path = [&](const char* f) { return (fs::path(out_dir) / f).string(); };
  write_file_atomically(path("compare_trials.csv"), trials_diff_csv(c));
  write_file_atomically(path("compare.json"), comparison_json(c));
  write_file_atomically(path("compare.md"), comparison_markdown(c));
}

BatchComparison compare_batches(const std::string& dir_a, const std::string& dir_b,
                                const std::string& out_dir, const CompareOptions& options) {
  auto runs_in = [](const std::string& dir) {
    if (!fs::is_directory(dir))
      throw RunFileError(dir, 0,
                         "not a directory (give a batch folder written by `vorbench batch`)");
    std::map<std::string, std::string> by_scenario;
    std::vector<fs::path> subdirs;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_directory() &&
          (fs::exists(e.path() / run_file::kSummary) || fs::exists(e.path() / run_file::kRunning)))
        subdirs.push_back(e.path());
    std::sort(subdirs.begin(), subdirs.end());
    for (const auto& p : subdirs) {
      std::string name = p.filename().string();
      try {
        name = read_run_summary(p.string(), nullptr).scenario;
      } catch (const RunFileError&) {
        // compared (and reported) under its folder name
      }
      by_scenario[name] = p.string();
    }
    if (by_scenario.empty())
      throw RunFileError(dir, 0, "holds no run directories (folders with a summary.json)");
    return by_scenario;
  };
  const auto a = runs_in(dir_a);
  const auto b = runs_in(dir_b);
  BatchComparison batch;
  for (const auto& [name, path] : a) {
    if (!b.count(name)) {
      batch.only_a.push_back(name);
      continue;
    }
    try {
      Comparison c = compare_run_dirs(path, b.at(name), options);
      write_comparison(c, (fs::path(out_dir) / name).string());
      batch.scenarios.push_back(name);
      batch.results.push_back(std::move(c));
    } catch (const std::exception& e) {
      batch.failed.push_back(name + ": " + e.what());
    }
  }
  for (const auto& [name, path] : b)
    if (!a.count(name)) batch.only_b.push_back(name);

  std::ostringstream md;
  md << "# Batch comparison\n\n- A: `" << dir_a << "`\n- B: `" << dir_b << "`\n\n"
     << "Every difference is B - A; one folder per scenario holds its compare.md.\n\n";
  if (batch.partial()) md << "**Partial batch comparison**: see below.\n\n";
  md << "| scenario | trials | MAE diff (deg/s) | last gain diff | last phase diff (deg) | "
        "PF-PC end (nS) | MF-VN end (nS) | eye lag (ms) | verdicts |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < batch.results.size(); ++i) {
    const Comparison& c = batch.results[i];
    int pass = 0, fail = 0;
    for (const Verdict& v : c.verdicts) pass += v.status == "pass", fail += v.status == "FAIL";
    md << "| [" << cell(batch.scenarios[i]) << "](" << cell(batch.scenarios[i]) << "/compare.md) | "
       << c.trials.size() << (c.partial ? " (partial)" : "") << " | " << pm(c.mae) << " | "
       << num(c.gain.last) << " | " << num(c.phase.last) << " | "
       << (c.pfpc.available ? pm(c.pfpc.end) : "n/a") << " | "
       << (c.mfvn.available ? pm(c.mfvn.end) : "n/a") << " | " << num(c.trace.eye_lag_ms) << " | "
       << pass << " pass, " << fail << " fail |\n";
  }
  if (!batch.failed.empty()) {
    md << "\n## Not compared\n\n";
    for (const auto& f : batch.failed) md << "- " << f << "\n";
  }
  if (!batch.only_a.empty() || !batch.only_b.empty()) {
    md << "\n## Only on one side\n\n";
    for (const auto& s : batch.only_a) md << "- " << s << ": only in A\n";
    for (const auto& s : batch.only_b) md << "- " << s << ": only in B\n";
  }
  fs::create_directories(out_dir);
  write_file_atomically((fs::path(out_dir) / "compare.md").string(), md.str());
  return batch;
}

}  // namespace vorbench::experiment
