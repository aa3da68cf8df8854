// Inferior olive (IO) cells: leaky integrate-and-fire with AMPA and GABA conductances and
// electrical coupling, paper eq. (10)-(11), constants from EDLUT (docs/model.md#inferior-olive-io):
//
//   C dV/dt = g_L (E_L - V) + g_AMPA (E_AMPA - V) + g_GABA (E_GABA - V) + I_GJ
//   I_GJ = sum_i w_i (V_i - V) (0.6 exp(-(V_i - V)^2 / 50^2) + 0.4)          (eq. 11; pA)
//
// Instead of a reset, a crossing of V_th draws a triangular spike V_th -> +31 mV -> E_L over the
// refractory 1.35 ms, so that coupled neighbours feel the spike through the junctions.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "engine/membrane.h"
#include "engine/neuron_layer.h"

namespace vorbench {

class ParamRegistry;

struct IoParams {
  double c_pF = 10.0;       // 1 uF/cm2 x 1e-5 cm2
  double g_leak_nS = 0.15;  // 0.015 mS/cm2 x 1e-5 cm2
  double e_leak_mV = -70.0;
  double v_threshold_mV = -50.0;
  double v_spike_peak_mV = 31.0;
  double spike_duration_ms = 1.35;
  double spike_rise_fraction = 0.5;
  double e_ampa_mV = 0.0;
  double e_gaba_mV = -80.0;
  double tau_ampa_ms = 1.0;
  double tau_gaba_ms = 2.0;

  // Throws std::invalid_argument naming the parameter by its key under `prefix`.
  void validate(const std::string& prefix = "network.io.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

// One electrical synapse between cells a and b (symmetric: it couples both ways).
struct GapJunction {
  int a = 0, b = 0;
  double w_nS = 0.0;
};

// Current into a cell at v_mV from a neighbour at v_other_mV through a junction of weight w_nS,
// eq. (11), in pA.
double gap_junction_current_pA(double w_nS, double v_mV, double v_other_mV);

struct IoLayer final : NeuronLayer {
  IoLayer(const IoParams& params, int size, double dt_ms, std::vector<GapJunction> junctions);

  void step(double t_ms, std::vector<int>* spiking, std::vector<double>* spike_times_ms) override;
  int size() const override { return static_cast<int>(v_mV.size()); }
  std::vector<double>* conductances(SynapseKind kind) override {
    return by_kind(kind, &g_ampa_nS, nullptr, &g_gaba_nS);
  }
  void set_substeps(
      int count) override;  // fast-path sub-steps per step (default from kMaxSubstepMs)
  int substep_count() const override { return substeps_; }
  void state_fields(StateFields* out) override;

  // Fast-path sub-step bound: one sub-step at dt 0.25 ms. Against the RK4 reference
  // (tests/engine/neuron_reference_test) this gives 0.024 / 0.043 ms (pair / four cells); the
  // tolerance is 0.1 ms.
  static constexpr double kMaxSubstepMs = 0.25;
  static constexpr int kFineSubsteps = 4;  // sub-steps of a step near threshold
  // "Near threshold" band: a cell whose step ends within it on the way down may have crossed
  // inside the step. The overshoot of an interior maximum over the step's ends is about
  // (h / 2)^2 |V''| / 2: 0.08 mV at h = 0.25 ms for |V''| = 10 mV/ms^2, the IO's largest under
  // 1 ms AMPA input; 0.25 mV covers three times that. (1 mV sent ~3 cells per step through the
  // fine path, a fifth of the IO's cost, for hovering cells that never crossed.)
  static constexpr double kCrossingMarginMv = 0.25;

  IoParams params;
  double dt_ms;
  std::vector<GapJunction> junctions;
  bool gap_junctions_enabled = true;
  std::vector<double> v_mV, g_ampa_nS, g_gaba_nS;
  std::vector<double> spike_start_ms;  // start of the current or last triangular spike

 private:
  void accumulate_coupling(const double* v);
  // Sub-step s of every cell (with one sub-step, also into v_mV and the slow-path flags).
  void free_substep_all(int s, double t_ms, const double* v_from, double* v_to);
  double substep_average_mV(int i, int s, double t_ms) const;
  double neighbour_voltage_mV(int j, double t_ms, double tau_ms) const;
  void fine_step(int i, double t_ms);

  SynapseStep ampa_, gaba_, ampa_sub_, gaba_sub_, ampa_fine_, gaba_fine_;
  int substeps_ = 1;
  TriangleSpike triangle_;
  std::vector<double> g_gap_nS_, gap_drive_;  // per step: sum of coupling conductances, sum g V_i
  std::vector<double> sub_decay_ampa_, sub_decay_gaba_;  // decay from step start to sub-step s
  std::vector<double> v_points_, v_corr_;  // predicted / corrected V at sub-step boundaries
  std::vector<double> v_avg_;
  std::vector<double> dv_last_;  // last step's fast-path voltage change (coupling predictor)
  std::vector<double> prev_spike_start_ms_;  // before this step's first spike (saved then)
  bool prev_spike_start_saved_ = false;
  std::vector<std::pair<int, double>> step_spikes_;  // spikes of the current step
  std::vector<int> redo_;
  std::vector<int> slow_;       // this step's cells on the slow path
  std::vector<int> slow_flag_;  // per cell: 1 if on the slow path this step
  std::vector<int> in_spike_;   // cells inside (or leaving) a triangular spike in this step (a
                                // prefix; room for the compaction's whole-vector stores)
  // The junctions as arrays (their conductances are computed once per evaluation, in a
  // vectorised loop), plus a last entry of conductance 0 for padding.
  std::vector<int> junction_a_, junction_b_;
  std::vector<double> junction_w_nS_, junction_g_nS_;
  // Every cell's junctions and neighbours padded to the largest degree (padding: the zero
  // junction and the cell itself), slot-major: slot q of cell i at q * n + i, so that each cell
  // gathers its coupling in a vectorised loop (no scatter).
  int max_degree_ = 0;
  std::vector<int> padded_junction_, padded_neighbour_;
  // The same junctions by index distance, when there are few distances (no gathers at all).
  static constexpr int kMaxStencilDistances = 4;
  std::vector<int> stencil_distance_;
  std::vector<double> stencil_w_nS_,
      stencil_g_nS_;  // weight, conductance of (i, i + o) at d * n + i
  std::vector<int> neighbour_begin_, neighbours_;
  std::vector<double> neighbour_w_nS_;
};

}  // namespace vorbench
