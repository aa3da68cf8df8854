#include "engine/calibration.h"

#include <algorithm>
#include <cmath>

#include "common/param_registry.h"
#include "engine/membrane.h"

namespace vorbench {

void Calibration::validate(const std::string& p) const { check_registered_ranges(*this, p); }

void Calibration::register_params(ParamRegistry& r, const std::string& p) {
  const char* kCal = "calibration, engine/calibration.h";
  r.add(p + "pfpc_conductance_scale", &pfpc_conductance_scale,
        {1e-3, 100, "", kCal, "AMPA conductance (nS) opened per nS of PF-PC weight"});
  r.add(
      p + "pc_pf_gain_spread", &pc_pf_gain_spread,
      {0, 0.99, "", kCal, "spread of the PCs' PF efficacies, uniform in [1 - spread, 1 + spread]"});
  r.add(
      p + "teaching_w_nS", &teaching_w_nS,
      {0, 1000, "nS", kCal, "weight of a teaching-input spike onto its IO cell (not in Table I)"});
  r.add(p + "error_full_scale_fraction", &error_full_scale_fraction,
        {1e-3, 100, "", kCal,
         "retinal slip giving a normalised error of 1, as a fraction of the peak head velocity"});
  r.add(p + "error_full_scale_min_deg_s", &error_full_scale_min_deg_s,
        {0, 1000, "deg/s", kCal, "lower bound of that full scale"});
  r.add(p + "decoder_deg_s_per_spike", &decoder_deg_s_per_spike,
        {1e-6, 1e4, "deg/s", kCal,
         "eq. (2) alpha's upper bound: cerebellar output per VN spike per 2 ms step"});
  r.add(p + "decoder_min_spikes_at_peak", &decoder_min_spikes_at_peak,
        {0, 1e4, "", kCal,
         "net VN spikes per step that decode the peak head velocity, at least "
         "(alpha = min(upper bound, peak / this); 0: off)"});
}

double Calibration::decoder_alpha_deg_s_per_spike(double peak_deg_s) const {
  if (decoder_min_spikes_at_peak <= 0) return decoder_deg_s_per_spike;
  return std::min(decoder_deg_s_per_spike, peak_deg_s / decoder_min_spikes_at_peak);
}

double Calibration::error_full_scale_deg_s(double peak_deg_s) const {
  return std::max(error_full_scale_fraction * peak_deg_s, error_full_scale_min_deg_s);
}

}  // namespace vorbench
