#include "engine/head_motion.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "common/number_format.h"
#include "engine/rng.h"

namespace vorbench {

namespace {

constexpr double kScanStepS = 1e-3;

std::string num(double v) { return format_number(v, 6); }

// One sine's velocity, position and acceleration. A zero phase is not added, so that the classic
// sinusoid evaluates exactly the expressions it always has (bitwise identical runs).
double sine_velocity(const SineComponent& c, double t_s) {
  const double arg = 2.0 * std::numbers::pi * c.frequency_hz * t_s;
  return c.peak_velocity_deg_s *
         std::sin(c.phase_deg == 0.0 ? arg : arg + c.phase_deg * std::numbers::pi / 180.0);
}

double sine_position(const SineComponent& c, double t_s) {
  const double amplitude_deg = c.peak_velocity_deg_s / (2.0 * std::numbers::pi * c.frequency_hz);
  const double arg = 2.0 * std::numbers::pi * c.frequency_hz * t_s;
  return -amplitude_deg *
         std::cos(c.phase_deg == 0.0 ? arg : arg + c.phase_deg * std::numbers::pi / 180.0);
}

double sine_acceleration(const SineComponent& c, double t_s) {
  const double w = 2.0 * std::numbers::pi * c.frequency_hz;
  const double arg = w * t_s;
  return c.peak_velocity_deg_s * w *
         std::cos(c.phase_deg == 0.0 ? arg : arg + c.phase_deg * std::numbers::pi / 180.0);
}

double cycle_s(const std::vector<TrapezoidSegment>& segments) {
  double total = 0.0;
  for (const auto& s : segments) total += s.ramp_s + s.hold_s;
  return total;
}

// The displacement of one trapezoid cycle.
double cycle_displacement_deg(const std::vector<TrapezoidSegment>& segments) {
  double d = 0.0, v_prev = segments.back().velocity_deg_s;
  for (const auto& s : segments) {
    d += 0.5 * (v_prev + s.velocity_deg_s) * s.ramp_s + s.velocity_deg_s * s.hold_s;
    v_prev = s.velocity_deg_s;
  }
  return d;
}

struct TrapezoidPoint {
  double velocity_deg_s, position_deg, acceleration_deg_s2;
};

TrapezoidPoint trapezoid_at(const std::vector<TrapezoidSegment>& segments, double t_s) {
  const double cycle = cycle_s(segments);
  const double cycles = std::floor(t_s / cycle);
  double tau = t_s - cycles * cycle;
  double p = cycles * cycle_displacement_deg(segments);
  double v_prev = segments.back().velocity_deg_s;
  for (const auto& s : segments) {
    if (tau < s.ramp_s) {
      const double a = (s.velocity_deg_s - v_prev) / s.ramp_s;
      return {v_prev + a * tau, p + v_prev * tau + 0.5 * a * tau * tau, a};
    }
    p += 0.5 * (v_prev + s.velocity_deg_s) * s.ramp_s;
    tau -= s.ramp_s;
    if (tau < s.hold_s) return {s.velocity_deg_s, p + s.velocity_deg_s * tau, 0.0};
    p += s.velocity_deg_s * s.hold_s;
    tau -= s.hold_s;
    v_prev = s.velocity_deg_s;
  }
  return {v_prev, p, 0.0};  // rounding at the cycle's very end
}

}  // namespace

const char* plane_name(Plane plane) {
  return plane == Plane::kHorizontal ? "horizontal" : "vertical";
}

const char* motion_kind_name(MotionKind kind) {
  switch (kind) {
    case MotionKind::kSinusoid:
      return "sinusoid";
    case MotionKind::kSumOfSines:
      return "sum_of_sines";
    case MotionKind::kTrapezoid:
      return "trapezoid";
    case MotionKind::kNoise:
      return "noise";
    case MotionKind::kRecorded:
      return "recorded";
  }
  return "?";
}

HeadMotion HeadMotion::sinusoid(Plane plane, double peak_velocity_deg_s, double frequency_hz,
                                double phase_deg) {
  HeadMotion m;
  m.plane = plane;
  m.kind = MotionKind::kSinusoid;
  m.sines = {{peak_velocity_deg_s, frequency_hz, phase_deg}};
  return m;
}

HeadMotion HeadMotion::sum_of_sines(Plane plane, std::vector<SineComponent> components) {
  if (components.empty())
    throw std::invalid_argument("a sum of sines needs at least one component");
  HeadMotion m;
  m.plane = plane;
  m.kind = MotionKind::kSumOfSines;
  m.sines = std::move(components);
  return m;
}

HeadMotion HeadMotion::trapezoid(Plane plane, std::vector<TrapezoidSegment> segments) {
  if (segments.empty()) throw std::invalid_argument("a trapezoid needs at least one segment");
  for (const auto& s : segments)
    if (!(s.ramp_s >= 0 && s.hold_s >= 0))
      throw std::invalid_argument("a trapezoid segment's ramp_s and hold_s must be >= 0");
  if (!(cycle_s(segments) > 0)) throw std::invalid_argument("a trapezoid's cycle must last > 0 s");
  HeadMotion m;
  m.plane = plane;
  m.kind = MotionKind::kTrapezoid;
  m.segments = std::move(segments);
  return m;
}

HeadMotion HeadMotion::band_noise(Plane plane, const NoiseSpec& spec) {
  if (!(spec.period_s > 0) || !(spec.low_hz > 0) || !(spec.high_hz >= spec.low_hz))
    throw std::invalid_argument("noise needs period_s > 0 and 0 < low_hz <= high_hz");
  HeadMotion m;
  m.plane = plane;
  m.kind = MotionKind::kNoise;
  m.noise = spec;
  // The grid k / period_s within the band (a tolerance for the band edges given as grid points).
  const long first = static_cast<long>(std::ceil(spec.low_hz * spec.period_s - 1e-9));
  const long last = static_cast<long>(std::floor(spec.high_hz * spec.period_s + 1e-9));
  if (last < first)
    throw std::invalid_argument("the noise band holds no frequency k / period_s; widen the band");
  const long n = last - first + 1;
  // rms of a sum of n sines of amplitude a at distinct frequencies: a sqrt(n / 2).
  const double a = spec.rms_velocity_deg_s * std::sqrt(2.0 / static_cast<double>(n));
  Rng rng(spec.seed);
  m.sines.clear();
  for (long k = first; k <= last; ++k)
    m.sines.push_back({a, static_cast<double>(k) / spec.period_s, 360.0 * rng.uniform()});
  // Scanned here once: a long period of many sines takes a while, and the loop, the scenario
  // checks and the summary each ask.
  m.noise_peak_deg_s = m.scan_peak_abs_velocity_deg_s(spec.period_s);
  return m;
}

HeadMotion HeadMotion::recorded(Plane plane, std::vector<RecordedSample> samples,
                                std::string source) {
  if (samples.size() < 2) throw std::invalid_argument("a recording needs at least two samples");
  for (std::size_t i = 1; i < samples.size(); ++i)
    if (!(samples[i].t_s > samples[i - 1].t_s))
      throw std::invalid_argument("a recording's times must increase (sample " +
                                  std::to_string(i + 1) + ")");
  HeadMotion m;
  m.plane = plane;
  m.kind = MotionKind::kRecorded;
  m.samples = std::move(samples);
  m.source = std::move(source);
  m.sample_position_deg.assign(m.samples.size(), 0.0);
  for (std::size_t i = 1; i < m.samples.size(); ++i)
    m.sample_position_deg[i] = m.sample_position_deg[i - 1] +
                               0.5 *
                                   (m.samples[i - 1].velocity_deg_s + m.samples[i].velocity_deg_s) *
                                   (m.samples[i].t_s - m.samples[i - 1].t_s);
  return m;
}

namespace {

// The recorded segment containing t (index of its first sample), or -1 before / size-1 after.
long recorded_segment(const std::vector<RecordedSample>& s, double t_s) {
  if (t_s < s.front().t_s) return -1;
  if (t_s >= s.back().t_s) return static_cast<long>(s.size()) - 1;
  const auto it = std::upper_bound(s.begin(), s.end(), t_s,
                                   [](double t, const RecordedSample& x) { return t < x.t_s; });
  return static_cast<long>(it - s.begin()) - 1;
}

}  // namespace

double HeadMotion::velocity_deg_s(double t_s) const {
  switch (kind) {
    case MotionKind::kSinusoid:
      return sine_velocity(sines.front(), t_s);
    case MotionKind::kSumOfSines:
    case MotionKind::kNoise: {
      double v = 0.0;
      for (const auto& c : sines) v += sine_velocity(c, t_s);
      return v;
    }
    case MotionKind::kTrapezoid:
      return trapezoid_at(segments, t_s).velocity_deg_s;
    case MotionKind::kRecorded: {
      const long i = recorded_segment(samples, t_s);
      if (i < 0 || i + 1 >= static_cast<long>(samples.size())) return 0.0;
      const RecordedSample& a = samples[i];
      const RecordedSample& b = samples[i + 1];
      return a.velocity_deg_s +
             (b.velocity_deg_s - a.velocity_deg_s) * (t_s - a.t_s) / (b.t_s - a.t_s);
    }
  }
  return 0.0;
}

double HeadMotion::position_deg(double t_s) const {
  switch (kind) {
    case MotionKind::kSinusoid:
      return sine_position(sines.front(), t_s);
    case MotionKind::kSumOfSines:
    case MotionKind::kNoise: {
      double p = 0.0;
      for (const auto& c : sines) p += sine_position(c, t_s);
      return p;
    }
    case MotionKind::kTrapezoid:
      return trapezoid_at(segments, t_s).position_deg;
    case MotionKind::kRecorded: {
      const long i = recorded_segment(samples, t_s);
      if (i < 0) return 0.0;
      if (i + 1 >= static_cast<long>(samples.size())) return sample_position_deg.back();
      const RecordedSample& a = samples[i];
      const RecordedSample& b = samples[i + 1];
      const double slope = (b.velocity_deg_s - a.velocity_deg_s) / (b.t_s - a.t_s);
      const double dt = t_s - a.t_s;
      return sample_position_deg[i] + a.velocity_deg_s * dt + 0.5 * slope * dt * dt;
    }
  }
  return 0.0;
}

double HeadMotion::acceleration_deg_s2(double t_s) const {
  switch (kind) {
    case MotionKind::kSinusoid:
      return sine_acceleration(sines.front(), t_s);
    case MotionKind::kSumOfSines:
    case MotionKind::kNoise: {
      double a = 0.0;
      for (const auto& c : sines) a += sine_acceleration(c, t_s);
      return a;
    }
    case MotionKind::kTrapezoid:
      return trapezoid_at(segments, t_s).acceleration_deg_s2;
    case MotionKind::kRecorded: {
      const long i = recorded_segment(samples, t_s);
      if (i < 0 || i + 1 >= static_cast<long>(samples.size())) return 0.0;
      return (samples[i + 1].velocity_deg_s - samples[i].velocity_deg_s) /
             (samples[i + 1].t_s - samples[i].t_s);
    }
  }
  return 0.0;
}

double HeadMotion::period_s() const {
  switch (kind) {
    case MotionKind::kSinusoid:
      return 1.0 / sines.front().frequency_hz;
    case MotionKind::kSumOfSines: {
      // The largest base f_min / n (>= 0.05 Hz) of which every frequency is a whole multiple.
      double f_min = sines.front().frequency_hz;
      for (const auto& c : sines) f_min = std::min(f_min, c.frequency_hz);
      if (!(f_min > 0)) return 0.0;
      for (int n = 1; f_min / n >= kMinMotionFrequencyHz - 1e-12; ++n) {
        const double base = f_min / n;
        bool all = true;
        for (const auto& c : sines) {
          const double ratio = c.frequency_hz / base;
          all = all && std::fabs(ratio - std::round(ratio)) * base < 1e-9;
        }
        if (all) return 1.0 / base;
      }
      return 0.0;
    }
    case MotionKind::kTrapezoid:
      return cycle_s(segments);
    case MotionKind::kNoise:
      return noise.period_s;
    case MotionKind::kRecorded:
      return 0.0;
  }
  return 0.0;
}

double HeadMotion::trial_s() const {
  if (trial_s_given > 0) return trial_s_given;
  const double period = period_s();
  if (period > 0) return period;
  throw std::invalid_argument(std::string("the ") + motion_kind_name(kind) +
                              " motion does not repeat exactly, so a trial has no default "
                              "length. Fix: give trial_s");
}

std::vector<double> HeadMotion::component_frequencies_hz() const {
  std::vector<double> f;
  if (kind == MotionKind::kSinusoid || kind == MotionKind::kSumOfSines)
    for (const auto& c : sines) f.push_back(c.frequency_hz);
  return f;
}

const SineComponent* HeadMotion::first_sine() const {
  return (kind == MotionKind::kSinusoid || kind == MotionKind::kSumOfSines) && !sines.empty()
             ? &sines.front()
             : nullptr;
}

double HeadMotion::span_s() const {
  const double period = period_s();
  if (period > 0) return period;
  if (trial_s_given > 0) return trial_s_given;
  if (kind == MotionKind::kRecorded) return samples.back().t_s;
  return 0.0;
}

double HeadMotion::peak_abs_velocity_deg_s() const {
  if (kind == MotionKind::kSinusoid) return std::fabs(sines.front().peak_velocity_deg_s);
  if (kind == MotionKind::kRecorded) {
    double peak = 0.0;
    for (const auto& s : samples) peak = std::max(peak, std::fabs(s.velocity_deg_s));
    return peak;  // exact: the interpolant's extremes are at samples
  }
  if (kind == MotionKind::kTrapezoid) {
    double peak = 0.0;
    for (const auto& s : segments) peak = std::max(peak, std::fabs(s.velocity_deg_s));
    return peak;  // exact: linear ramps between held velocities
  }
  if (kind == MotionKind::kNoise) return noise_peak_deg_s;
  return scan_peak_abs_velocity_deg_s(span_s());
}

double HeadMotion::scan_peak_abs_velocity_deg_s(double span) const {
  const long n = static_cast<long>(std::ceil(span / kScanStepS));
  double peak = 0.0;
  for (long k = 0; k <= n; ++k)
    peak = std::max(peak, std::fabs(velocity_deg_s(static_cast<double>(k) * kScanStepS)));
  return peak;
}

PositionExtent HeadMotion::position_extent_deg(double duration_s) const {
  double span = duration_s;
  // Sines come back to where they started after a period; a trapezoid only when its cycle's
  // displacement is zero (else it drifts: scan the whole run).
  const double period = period_s();
  const bool position_repeats = period > 0 && (kind != MotionKind::kTrapezoid ||
                                               std::fabs(cycle_displacement_deg(segments)) < 1e-12);
  if (position_repeats && kind != MotionKind::kRecorded) span = std::min(span, period);
  PositionExtent e{position_deg(0.0), position_deg(0.0)};
  const long n = static_cast<long>(std::ceil(span / kScanStepS));
  for (long k = 1; k <= n; ++k) {
    const double p = position_deg(std::min(static_cast<double>(k) * kScanStepS, span));
    e.min_deg = std::min(e.min_deg, p);
    e.max_deg = std::max(e.max_deg, p);
  }
  return e;
}

std::string HeadMotion::describe() const {
  std::ostringstream os;
  os << plane_name(plane) << ' ';
  auto sine = [&](const SineComponent& c) {
    os << num(c.peak_velocity_deg_s) << " deg/s at " << num(c.frequency_hz) << " Hz";
    if (c.phase_deg != 0.0) os << " phase " << num(c.phase_deg) << " deg";
  };
  switch (kind) {
    case MotionKind::kSinusoid:
      os << "sinusoid ";
      sine(sines.front());
      break;
    case MotionKind::kSumOfSines:
      os << "sum of sines ";
      for (std::size_t i = 0; i < sines.size(); ++i) {
        if (i) os << " + ";
        sine(sines[i]);
      }
      break;
    case MotionKind::kTrapezoid:
      os << "trapezoid";
      for (std::size_t i = 0; i < segments.size(); ++i)
        os << (i ? "; " : " ") << "ramp " << num(segments[i].ramp_s) << " s to "
           << num(segments[i].velocity_deg_s) << " deg/s, hold " << num(segments[i].hold_s) << " s";
      break;
    case MotionKind::kNoise:
      os << "noise " << num(noise.low_hz) << "-" << num(noise.high_hz) << " Hz, "
         << num(noise.rms_velocity_deg_s) << " deg/s rms, seed " << noise.seed << ", period "
         << num(noise.period_s) << " s";
      break;
    case MotionKind::kRecorded:
      os << "recorded " << samples.size() << " samples over " << num(samples.back().t_s) << " s";
      if (!source.empty()) os << " from " << source;
      break;
  }
  if (trial_s_given > 0) os << ", trial " << num(trial_s_given) << " s";
  return os.str();
}

}  // namespace vorbench
