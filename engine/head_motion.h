// The scenario's head motion: the head angular velocity h(t) about one plane's axis, its position
// (the integral) and acceleration (the derivative), and what the loop and the metrics need to
// know about it (how long a trial lasts, which frequencies to fit, the largest velocity and the
// position's extent for the neck's limits).
//
// Kinds:
// - sinusoid: h(t) = A sin(2 pi f t + phase). Its position is -A / (2 pi f) cos(2 pi f t + phase):
//   with phase 0 the head is at rest at one extreme at t = 0, which a real neck can reach slowly
//   before the run begins (the convention of every run so far; keep it bitwise).
// - sum of sines: the sum of such components, the position the sum of their positions.
// - trapezoid: segments (ramp linearly to a velocity over ramp_s, hold it for hold_s), repeating;
//   each cycle starts from the last segment's velocity, so a cycle is continuous when the last
//   segment ends where the first starts (e.g. at rest). Position: the integral from 0.
// - noise: band-limited noise as a random-phase multisine: every frequency k / period_s of
//   [low_hz, high_hz] with one amplitude (so that the velocity's rms is rms_velocity_deg_s) and a
//   phase drawn from its own seed; it repeats after period_s (long, so consecutive trials see
//   different stretches of it). Evaluated as the sum of sines it is.
// - recorded: samples (t_s, velocity_deg_s) interpolated linearly (0 outside them, the head at
//   rest), the position their cumulative (trapezoidal) integral from 0. Loaded by experiment/
//   (engine reads no files).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vorbench {

enum class Plane { kHorizontal, kVertical };

const char* plane_name(Plane plane);

enum class MotionKind { kSinusoid, kSumOfSines, kTrapezoid, kNoise, kRecorded };

const char* motion_kind_name(MotionKind kind);  // sinusoid, sum_of_sines, trapezoid, ...

inline constexpr double kMinMotionFrequencyHz = 0.05;
inline constexpr double kMaxMotionFrequencyHz = 5.0;

struct SineComponent {
  double peak_velocity_deg_s = 0.0;
  double frequency_hz = 1.0;
  double phase_deg = 0.0;
};

struct TrapezoidSegment {
  double velocity_deg_s = 0.0;  // reached at the end of the ramp, then held
  double ramp_s = 0.0;
  double hold_s = 0.0;
};

struct NoiseSpec {
  double low_hz = 0.2;
  double high_hz = 2.0;
  double rms_velocity_deg_s = 30.0;
  double period_s = 100.0;  // the frequency grid's spacing is 1 / period_s
  std::uint64_t seed = 1;
};

struct RecordedSample {
  double t_s = 0.0;
  double velocity_deg_s = 0.0;
};

struct PositionExtent {
  double min_deg = 0.0;
  double max_deg = 0.0;
};

struct HeadMotion {
  Plane plane = Plane::kHorizontal;
  MotionKind kind = MotionKind::kSinusoid;
  std::vector<SineComponent> sines{SineComponent{}};  // sinusoid: one; sum: >= 1; noise: grid
  std::vector<TrapezoidSegment> segments;             // trapezoid
  NoiseSpec noise;                                    // noise: what generated `sines`
  double noise_peak_deg_s = 0.0;            // noise: max |h| over its period, scanned once
  std::vector<RecordedSample> samples;      // recorded, by increasing t_s
  std::vector<double> sample_position_deg;  // recorded: the integral at each sample
  std::string source;                       // recorded: where the samples came from (for logs)
  double trial_s_given = 0.0;               // > 0: an explicit trial duration

  static HeadMotion sinusoid(Plane plane, double peak_velocity_deg_s, double frequency_hz,
                             double phase_deg = 0.0);
  static HeadMotion sum_of_sines(Plane plane, std::vector<SineComponent> components);
  static HeadMotion trapezoid(Plane plane, std::vector<TrapezoidSegment> segments);
  static HeadMotion band_noise(Plane plane, const NoiseSpec& spec);
  // Samples must have increasing times (throws std::invalid_argument otherwise, or if fewer
  // than two).
  static HeadMotion recorded(Plane plane, std::vector<RecordedSample> samples,
                             std::string source = "");

  double velocity_deg_s(double t_s) const;
  double position_deg(double t_s) const;
  double acceleration_deg_s2(double t_s) const;

  // > 0 when the motion repeats exactly after it: a sinusoid's 1 / f; a sum of sines' common
  // period when every frequency is an integer multiple (within 1e-9) of a base >= 0.05 Hz, else
  // 0; a trapezoid's cycle; the noise's period; 0 for a recording.
  double period_s() const;
  // The trial's duration: trial_s_given when > 0, else the period. Throws std::invalid_argument
  // when neither.
  double trial_s() const;
  // The sines' frequencies (per-component metrics); empty for the other kinds.
  std::vector<double> component_frequencies_hz() const;
  // max |h(t)|: a sinusoid's peak exactly; otherwise scanned at 1 ms over span_s().
  double peak_abs_velocity_deg_s() const;
  // The position's min and max over [0, duration_s] (scanned at 1 ms, both ends included). A
  // motion whose position repeats (sines) needs only its period, which is used when shorter.
  PositionExtent position_extent_deg(double duration_s) const;
  // What one scan covers: the period if any, else the trial, else the recording.
  double span_s() const;
  // One line for logs and figure titles, e.g. "horizontal sinusoid 30 deg/s at 1 Hz".
  std::string describe() const;
  // The first (or only) sine, for the first-component metrics; null for the other kinds.
  const SineComponent* first_sine() const;
  // max |h(t)| scanned at 1 ms over [0, span_s].
  double scan_peak_abs_velocity_deg_s(double span_s) const;
};

}  // namespace vorbench
