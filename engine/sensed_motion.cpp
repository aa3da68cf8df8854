#include "engine/sensed_motion.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/param_registry.h"
#include "common/validation.h"

namespace vorbench {

void SensedMotionParams::validate(const std::string& p) const { check_registered_ranges(*this, p); }

void SensedMotionParams::register_params(ParamRegistry& r, const std::string& p) {
  const char* kSrc = "choice, engine/sensed_motion.h";
  r.add(p + "accel_filter_ms", &accel_filter_ms,
        {0, 1000, "ms", kSrc, "low-pass time constant of the sensed head acceleration (0: none)"});
  r.add(p + "gain_control_tau_s", &gain_control_tau_s,
        {0.01, 1000, "s", kSrc,
         "window of the running rms of the sensed head velocity and acceleration"});
  r.add(p + "magnitude_bands", &magnitude_bands,
        {1, 100, "", kSrc,
         "bands of the normalised signal radius the granular states split into (1: phase only)"});
  r.add(p + "band_width", &band_width,
        {0.01, 10, "", kSrc, "width of one radius band (a sinusoid's radius is 1)"});
  r.add(p + "teach_once_per_visit", &teach_once_per_visit, kSrc,
        "only a granular state's first step of each visit is plastic (PF-PC)");
  r.add(p + "min_radius", &min_radius,
        {0, 10, "", kSrc,
         "normalised signal radius below which the sensed phase is held (the head is still)"});
}

SensedMotion::SensedMotion(const SensedMotionParams& p, double step) : params(p), step_s(step) {
  params.validate();
}

void SensedMotion::update(double gyro_deg_s, double interval_s) {
  const double dt_s = interval_s > 0 ? interval_s : step_s;
  const double previous = have_sample_ ? sample_deg_s_ : velocity_;
  // First sample: no derivative yet (the head starts at rest in every scenario).
  slope_deg_s2_ = samples_ > 0 ? (gyro_deg_s - previous) / dt_s : 0.0;
  sample_deg_s_ = gyro_deg_s;
  sample_age_s_ = 0.0;
  have_sample_ = true;
  velocity_ = gyro_deg_s;
  filter_acceleration();
  advance();
}

void SensedMotion::hold() {
  if (!have_sample_) {  // a loaded state: its last velocity and acceleration stand as the sample
    sample_deg_s_ = velocity_;
    slope_deg_s2_ = acceleration_;
    sample_age_s_ = 0.0;
    have_sample_ = true;
  }
  // Between samples the velocity goes on along the last two samples' slope (first-order hold),
  // so the phase advances on every step, not in jumps of a sample interval (which would leave
  // most granular states unvisited); past kMaxExtrapolation_s (a stalled sensor) it stays.
  constexpr double kMaxExtrapolation_s = 0.05;
  sample_age_s_ += step_s;
  velocity_ = sample_deg_s_ + slope_deg_s2_ * std::min(sample_age_s_, kMaxExtrapolation_s);
  filter_acceleration();
  advance();
}

void SensedMotion::filter_acceleration() {
  // The low-pass runs on every loop step, toward the slope of the last two samples.
  const double tau_s = params.accel_filter_ms * 1e-3;
  const double k_acc = tau_s > 0 ? 1.0 - std::exp(-step_s / tau_s) : 1.0;
  acceleration_ += k_acc * (slope_deg_s2_ - acceleration_);
}

void SensedMotion::advance() {
  ++samples_;
  // Bias-corrected exponential window: the plain mean of the first samples until the window
  // is full, then the exponential average.
  const double k =
      std::max(1.0 / static_cast<double>(samples_), step_s / params.gain_control_tau_s);
  ms_velocity_ += k * (velocity_ * velocity_ - ms_velocity_);
  ms_acceleration_ += k * (acceleration_ * acceleration_ - ms_acceleration_);
  const double rv = rms_velocity_deg_s(), ra = rms_acceleration_deg_s2();
  if (rv <= 0 || ra <= 0) return;
  const double u = velocity_ / rv, w = acceleration_ / ra;
  if (std::hypot(u, w) < params.min_radius) return;
  radius_ = std::hypot(u, w) / std::numbers::sqrt2;
  // v = sin(wt), a = w cos(wt): normalised (sin, cos), angle atan2(sin, cos) = wt.
  double ph = std::atan2(u, w);
  if (ph < 0) ph += 2.0 * std::numbers::pi;
  phase_ = ph;
}

int SensedMotion::granular_state(int states) const {
  const int bands = std::max(1, std::min(params.magnitude_bands, states));
  const int bins = states / bands;
  const double turn = phase_ / (2.0 * std::numbers::pi);
  const int bin = std::min(bins - 1, static_cast<int>(turn * bins));
  const int band = std::min(bands - 1, static_cast<int>(radius_ / params.band_width));
  return band * bins + bin;
}

double SensedMotion::rms_velocity_deg_s() const { return std::sqrt(ms_velocity_); }
double SensedMotion::rms_acceleration_deg_s2() const { return std::sqrt(ms_acceleration_); }
double SensedMotion::peak_velocity_estimate_deg_s() const {
  return std::numbers::sqrt2 * rms_velocity_deg_s();
}

void SensedMotion::state_fields(StateFields* f) {
  f->value("sensed_samples", &samples_);
  f->value("sensed_velocity", &velocity_);
  f->value("sensed_acceleration", &acceleration_);
  f->value("sensed_ms_velocity", &ms_velocity_);
  f->value("sensed_ms_acceleration", &ms_acceleration_);
  f->value("sensed_phase", &phase_);
  f->value("sensed_radius", &radius_);
}

}  // namespace vorbench
