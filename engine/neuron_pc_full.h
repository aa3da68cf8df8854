// Purkinje cells (PC), the full single-compartment model of paper eq. (12)-(17) with five ionic
// currents (ref. [26, 27] of the paper: Miyasho et al. 2001; Middleton et al. 2008):
//
//   c_m dV/dt = - g_K n^4 (V + 95) - g_Na m0(V)^3 h (V - 50) - g_Ca c^2 (V - 125)
//               - g_L (V + 70) - g_M M (V + 95) + I_bias + I_syn / area          (eq. 12-13)
//   I_syn = g_AMPA (E_AMPA - V) + g_GABA (E_GABA - V)                           (eq. 14-16)
//   dx/dt = (x0(V) - x) / tau_x(V)   for x = n, h, c, M                          (eq. 17)
//
// Kinetics (Table II, reconstructed where the printed table is garbled):
//   n0 = 1 / (1 + exp((-V - 29.5) / 10))
//   tau_n = 0.25 + 4.35 exp((V + 10) / 10)   for V <= -10 mV
//           0.25 + 4.35 exp((-V - 10) / 10)  for V >  -10 mV
//     (the table prints "if V <= 10"; the curve is continuous and peaks at -10 mV only with
//      -10, which is also how Middleton et al. 2008 / Traub's delayed rectifier write it)
//   h0 = 1 / (1 + exp((V + 59.4) / 10.7))
//     (printed with (V - 59.4): an inactivation curve must fall with V and sit at ~-60 mV)
//   tau_h = 0.15 + 1.15 / (1 + exp((V + 33.5) / 15))
//     (printed with the voltage lost: "exp(33.5 / 15)" would make tau_h a constant)
//   m0 = 1 / (1 + exp((m0_half - V) / 10)), m0_half = -34.5 mV by default
//     (the table prints (-V - 48) / 10 followed by a stray "m". Measured here: with -48 and the
//      conductances below the cell has no firing regime at all - it rests for bias currents
//      up to about -11 uA/cm2 and jumps straight into a depolarisation block at -24 mV above.
//      -34.5 is the value of Middleton et al. 2008's model as written out by Kramer, Traub &
//      Kopell 2008 (the paper's ref. [27] family), and gives the tri-modal behaviour; the
//      printed value stays selectable through m0_half_mV.)
//   Ca: a = 1.6 / (1 + exp(-0.072 (V - 5))), b = 0.02 (V + 8.9) / (exp((V + 8.9) / 5) - 1)
//     (the table prints -0.0072; -0.072 is the standard Traub Ca activation and what the
//      reduced model and the NEURON port use)
//   M:  a = 0.3 / (1 + exp((-V - 2) / 5)),  b = 0.001 exp((-V - 70) / 18)   (as printed)
//   x0 = a / (a + b), tau_x = 1 / (a + b).
// Conductances (not given by the paper): g_Na 125, g_K 10, g_Ca 1, g_L 2, g_M 0.75 mS/cm2 with
// c_m 1 uF/cm2, the values of the Middleton et al. 2008 single-compartment PC (as used by Kramer,
// Traub & Kopell 2008 and in the Luque & Carrillo NEURON port: gnabar 0.125, gkbar 0.01,
// gcabar 0.001, glbar 0.002 S/cm2). Reversals as in eq. (13).
//
// Modes (measured, tests/engine/neuron_pc_full_test.cpp), by injected bias current alone:
// silent (rest near -70 mV) below ~28 uA/cm2; sparse single spikes up to ~43; bursts of 3-5
// spikes at ~3 ms intervals separated by 180-450 ms pauses (the M current builds up in a burst
// and decays in the pause) from ~44 to ~51; tonic firing, regular at 550-650 Hz (this model's
// fast oscillation, Middleton et al. 2008), from ~52.
//
// Integration: the fast Na inactivation (tau_h >= 0.15 ms) and the spike upstroke need short
// steps, so each network step is split into `substeps()` internal sub-steps of at most
// kMaxSubstepMs (20 at dt 0.25 ms). A sub-step is a second-order exponential (Rush-Larsen type)
// midpoint step: gates and membrane are first advanced half a sub-step with the rates at the
// sub-step start, then the whole sub-step from the start with the rates and conductances at that
// midpoint. Every update is exp(-h/tau)-exact for frozen rates, so it is stable for any step.
// A spike is an upward crossing of v_spike_detect_mV, located by linear interpolation inside the
// sub-step.
#pragma once

#include <string>
#include <vector>

#include "engine/membrane.h"
#include "engine/neuron_layer.h"

namespace vorbench {

class ParamRegistry;

struct PcFullParams {
  double c_m_uF_cm2 = 1.0;
  double area_cm2 = 7.54e-6;  // soma as a cylinder, L 15 um, r 8 um (as the reduced model)
  double g_na_mS_cm2 = 125.0;
  double g_k_mS_cm2 = 10.0;
  double g_ca_mS_cm2 = 1.0;
  double g_leak_mS_cm2 = 2.0;
  double g_m_mS_cm2 = 0.75;
  double e_na_mV = 50.0;
  double e_k_mV = -95.0;
  double e_ca_mV = 125.0;
  double e_leak_mV = -70.0;
  double e_m_mV = -95.0;
  double e_ampa_mV = 0.0;
  double e_gaba_mV = -80.0;
  double tau_ampa_ms = 1.0;
  double tau_gaba_ms = 2.0;
  double i_bias_uA_cm2 = 0.0;  // injected current (depolarising when positive)
  double v_spike_detect_mV = -20.0;
  double m0_half_mV = -34.5;  // m0 = 1 / (1 + exp((m0_half - V) / 10)); see the header comment

  // Throws std::invalid_argument naming the parameter by its key under `prefix`.
  void validate(const std::string& prefix = "network.pc_full.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

// Table II kinetics of the full model (steady state and time constant, ms).
struct GateKinetics {
  double x0, tau_ms;
};
GateKinetics pc_full_n(double v_mV);
GateKinetics pc_full_h(double v_mV);
GateKinetics pc_full_c(double v_mV);
GateKinetics pc_full_m(double v_mV);
double pc_full_m0(double v_mV, double half_mV);  // instantaneous Na activation

struct PcFullLayer final : NeuronLayer {
  static constexpr double kMaxSubstepMs = 0.0125;

  PcFullLayer(const PcFullParams& params, int size, double dt_ms);

  // Advances every cell from t_ms to t_ms + dt_ms; appends the index and interpolated time of
  // every upward crossing of v_spike_detect_mV.
  void step(double t_ms, std::vector<int>* spiking, std::vector<double>* spike_times_ms) override;
  int size() const override { return static_cast<int>(v_mV.size()); }
  std::vector<double>* conductances(SynapseKind kind) override {
    return by_kind(kind, &g_ampa_nS, nullptr, &g_gaba_nS);
  }
  int substeps() const { return substeps_; }
  int substep_count() const override { return substeps_; }
  void state_fields(StateFields* out) override;
  void set_substeps(
      int count) override;  // internal sub-steps per step (default from kMaxSubstepMs)

  PcFullParams params;
  double dt_ms;
  std::vector<double> v_mV, n, h, c, m, g_ampa_nS, g_gaba_nS;

 private:
  SubsteppedSynapse ampa_, gaba_;
  int substeps_ = 1;
  double nS_to_mS_cm2_;
  std::vector<double> crossing_ms_;  // per cell: crossing time in this step, or -1
};

}  // namespace vorbench
