// Mossy fibres (paper §II.B): 100 fibres carry head velocity as a population code. Fibre j is
// tuned to a band of velocities around its preferred velocity v_j (v_j evenly spaced over
// [-range, +range]); its rate is r_max exp(-(h - v_j)^2 / (2 sigma^2)), and it fires as a
// Bernoulli process on the step grid (rate x dt per step) from the seeded generator, or
// regularly at that rate (MfParams::regular). A larger head-velocity amplitude sweeps more bands
// and so recruits more fibres.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "engine/rng.h"
#include "engine/state_fields.h"

namespace vorbench {

class ParamRegistry;

struct MfParams {
  int fibres = 100;
  double range_deg_s = 160.0;      // preferred velocities span [-range, +range]
  double band_sigma_deg_s = 15.0;  // tuning width (calibrated, see engine/calibration.h)
  double peak_rate_hz = 300.0;     // (calibrated, see engine/calibration.h)
  // Spike trains: false, a Bernoulli process per step (Poisson-like); true, regular: each fibre
  // integrates its rate and fires when the integral passes a whole number, from a seeded random
  // initial phase (so the fibres are not in step), with no other randomness.
  bool regular = false;

  // Throws std::invalid_argument naming the parameter by its key under `prefix`.
  void validate(const std::string& prefix = "network.mf.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

struct MfEncoder {
  MfEncoder(const MfParams& params, Rng rng);

  double preferred_velocity_deg_s(int fibre) const;
  double rate_hz(int fibre, double head_velocity_deg_s) const;
  // Fibres spiking in a step of dt_ms with the given head velocity.
  void spikes(double head_velocity_deg_s, double dt_ms, std::vector<int>* fibres);
  // The generator and the regular trains' phases, for a run's state file (engine/state_io.h).
  // The spike probabilities cached for a velocity follow from the parameters and are recomputed.
  void state_fields(StateFields* out);

  MfParams params;
  Rng rng;

 private:
  double cached_velocity_deg_s_ = std::nan(""), cached_dt_ms_ = 0.0;
  std::vector<double> spike_probability_;
  std::vector<double> phase_;  // regular trains: the integral of each fibre's rate, mod 1
};

}  // namespace vorbench
