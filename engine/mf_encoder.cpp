#include "engine/mf_encoder.h"

#include <cmath>

#include "common/param_registry.h"
#include "engine/membrane.h"

namespace vorbench {

void MfParams::validate(const std::string& p) const { check_registered_ranges(*this, p); }

void MfParams::register_params(ParamRegistry& r, const std::string& p) {
  // Two fibres at least: the preferred velocities span the range in fibres - 1 intervals.
  r.add(p + "fibres", &fibres, {2, 100000, "", "paper Table I", "number of mossy fibres"});
  r.add(p + "range_deg_s", &range_deg_s,
        {1, 2000, "deg/s", "choice", "MF preferred velocities span [-range, range]"});
  r.add(p + "band_sigma_deg_s", &band_sigma_deg_s,
        {0.01, 2000, "deg/s", "calibration, engine/calibration.h",
         "MF tuning width (the paper gives none)"});
  r.add(
      p + "peak_rate_hz", &peak_rate_hz,
      {0, 2000, "Hz", "calibration, engine/calibration.h", "MF peak rate (the paper gives none)"});
  r.add(p + "regular", &regular, "choice",
        "MF spike trains regular (true) or Bernoulli per step (false)");
}

MfEncoder::MfEncoder(const MfParams& p, Rng r) : params(p), rng(r) {
  params.validate();
  if (params.regular) {
    phase_.resize(params.fibres);
    for (double& x : phase_) x = rng.uniform();
  }
}

double MfEncoder::preferred_velocity_deg_s(int j) const {
  return -params.range_deg_s + 2.0 * params.range_deg_s * j / (params.fibres - 1);
}

double MfEncoder::rate_hz(int j, double h) const {
  const double d = (h - preferred_velocity_deg_s(j)) / params.band_sigma_deg_s;
  return params.peak_rate_hz * std::exp(-0.5 * d * d);
}

void MfEncoder::spikes(double h, double dt_ms, std::vector<int>* fibres) {
  if (h != cached_velocity_deg_s_ || dt_ms != cached_dt_ms_) {
    cached_velocity_deg_s_ = h;
    cached_dt_ms_ = dt_ms;
    spike_probability_.resize(params.fibres);
    for (int j = 0; j < params.fibres; ++j) spike_probability_[j] = rate_hz(j, h) * dt_ms * 1e-3;
  }
  if (params.regular) {
    for (int j = 0; j < params.fibres; ++j) {
      phase_[j] += spike_probability_[j];
      if (phase_[j] >= 1.0) {
        phase_[j] -= 1.0;
        fibres->push_back(j);
      }
    }
    return;
  }
  // One uniform draw per fibre and step, whatever the rates: the stream stays aligned in time.
  // The generator is copied into a local for the loop: as a member, its state went through
  // memory at every draw (push_back may alias it), which put a store and a load on the
  // generator's dependent chain (~2x the time per draw). The same draws, in the same order.
  Rng local = rng;
  const double* p = spike_probability_.data();
  for (int j = 0, n = params.fibres; j < n; ++j)
    if (local.uniform() < p[j]) fibres->push_back(j);
  rng = local;
}

void MfEncoder::state_fields(StateFields* out) {
  out->value("rng", &rng);
  // Bernoulli trains have no phases; a state from such a run leaves a regular run its own.
  out->add(
      "phase", [this] { return StateFields::bytes_of(phase_); },
      [this](std::string_view b) {
        if (b.size() == phase_.size() * sizeof(double) && !b.empty())
          std::memcpy(phase_.data(), b.data(), b.size());
      });
  cached_velocity_deg_s_ = std::nan("");  // recomputed from this run's parameters
}

}  // namespace vorbench
