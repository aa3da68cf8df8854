// Vestibular nuclei (VN) cells: leaky integrate-and-fire with AMPA, NMDA and GABA conductances,
// paper eq. (3)-(9), constants from EDLUT (docs/model.md#vestibular-nuclei-vn):
//
//   C dV/dt = g_L (E_L - V) + (g_AMPA + g_NMDA g_inf(V)) (E_AMPA - V) + g_GABA (E_GABA - V)
//   dg_x/dt = -g_x / tau_x                      (each incoming spike adds its weight to g_x)
//   g_inf(V) = 1 / (1 + exp(-0.062 V) 1.2 / 3.57)   (eq. 9 with V in mV; the paper prints V in V)
//
// Eq. (4) prints -g_L (V + E_L) with E_L = +70 meaning "rest at -70 mV"; written here as
// g_L (E_L - V) with E_L = -70. On reaching V_th the cell spikes, is reset to E_L and held there
// for the refractory period.
#pragma once

#include <string>
#include <vector>

#include "engine/fast_math.h"
#include "engine/gate_table.h"
#include "engine/membrane.h"
#include "engine/neuron_layer.h"

namespace vorbench {

class ParamRegistry;

struct VnParams {
  double c_pF = 2.0;
  double g_leak_nS = 0.2;
  double e_leak_mV = -70.0;
  double v_threshold_mV = -40.0;
  double t_refractory_ms = 1.0;
  double e_ampa_mV = 0.0;
  double e_nmda_mV = 0.0;
  double e_gaba_mV = -80.0;
  double tau_ampa_ms = 0.5;
  double tau_nmda_ms = 14.0;
  double tau_gaba_ms = 10.0;

  // Throws std::invalid_argument naming the parameter by its key under `prefix`: the registered
  // ranges and the threshold above E_L.
  void validate(const std::string& prefix = "network.vn.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

// NMDA voltage block, eq. (9), V in mV.
[[gnu::always_inline]] inline double nmda_block(double v_mV) {
  return 1.0 / (1.0 + exp_fast(-0.062 * v_mV) * (1.2 / 3.57));
}

// A population of VN cells advanced on a fixed step. Synapses add to g_*_nS between steps.
struct VnLayer final : NeuronLayer {
  VnLayer(const VnParams& params, int size, double dt_ms);

  // Advances every cell from t_ms to t_ms + dt_ms. Appends the index and the precise (linearly
  // interpolated) threshold-crossing time of every spike.
  void step(double t_ms, std::vector<int>* spiking, std::vector<double>* spike_times_ms) override;

  int size() const override { return static_cast<int>(v_mV.size()); }
  std::vector<double>* conductances(SynapseKind kind) override {
    return by_kind(kind, &g_ampa_nS, &g_nmda_nS, &g_gaba_nS);
  }
  void set_substeps(
      int count) override;  // fast-path sub-steps per step (default from kMaxSubstepMs)
  int substep_count() const override { return substeps; }
  void state_fields(StateFields* out) override;

  // Scheme constants (measured against the RK4 reference, tests/engine/neuron_reference_test).
  static constexpr double kMaxSubstepMs = 0.125;    // fast-path sub-step bound
  static constexpr int kFineSubsteps = 4;           // sub-steps of a step near threshold
  static constexpr double kCrossingMarginMv = 1.0;  // "near threshold" band

  VnParams params;
  double dt_ms;
  int substeps = 1;  // fast-path sub-steps per step (read-only; see set_substeps)
  std::vector<double> v_mV, g_ampa_nS, g_nmda_nS, g_gaba_nS, refractory_until_ms;

 private:
  SynapseStep ampa_, nmda_, gaba_;                 // per step
  SynapseStep ampa_sub_, nmda_sub_, gaba_sub_;     // per fast-path sub-step
  SynapseStep ampa_fine_, nmda_fine_, gaba_fine_;  // per near-threshold sub-step
  VoltageTable nmda_block_table_;                  // eq. (9) tabulated (engine/gate_table.h)
  std::vector<double> v_next_mV_;
  std::vector<double> dv_prev_mV_, dv_next_mV_;  // last sub-step's voltage change (predictor)
  std::vector<int> slow_;                        // this step's cells on the slow path
  std::vector<int> slow_flag_;                   // per cell: 1 if on the slow path this step
  // The slow cells that integrate (not held refractory for the whole step), gathered (structure
  // of arrays) so that their fine sub-steps vectorise across cells; each has its own segment
  // (the whole step, or from the end of its refractory period).
  struct FineBatch {
    std::vector<double> segment_start, v, slope, ga, gn, gg, fa, fn, fg, da, dn, dg, hf;
    std::vector<double> back;              // hs / hf: the fine slope back to a fast sub-step's
    std::vector<int> partial, partial_at;  // entry flags (refractory, then crossed), flagged ones
    std::vector<double> staged;            // the partial-step entries' factors (rows)
    std::vector<double> crossed, sub, v0, v1, v_inf, rate;  // the first crossing's sub-step
    std::vector<double> block;                              // NMDA block of the sub-step
    void resize(int n);
  } fine_;
};

}  // namespace vorbench
