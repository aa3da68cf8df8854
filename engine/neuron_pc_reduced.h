// Purkinje cells (PC), the reduced single-compartment model of paper eq. (18): the fast Na and
// K currents of eq. (13) are replaced by a threshold process that draws a triangular spike, which
// drives the Ca and M gates as a real spike would (this is what gives tonic, silent and burst
// modes). Constants: docs/model.md#purkinje-cell-pc-reduced-model.
//
//   c_m dV/dt = -g_L (V + 70) - g_Ca c^2 (V - 125) - g_M M (V + 95) + I_syn / area     (eq. 18)
//   I_syn = g_AMPA (E_AMPA - V) + g_GABA (E_GABA - V)                                (eq. 14)
//   dx/dt = (x0(V) - x) / tau_x(V),  x0 = a / (a + b),  tau_x = 1 / (a + b)     (eq. 17, Table II)
// with the Ca and M rates a, b of engine/pc_gates.h.
// Units: V mV, t ms, membrane conductances mS/cm2, c_m uF/cm2, synaptic conductances nS.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "engine/gate_table.h"
#include "engine/membrane.h"
#include "engine/neuron_layer.h"
#include "engine/pc_gates.h"

namespace vorbench {

class ParamRegistry;

struct PcReducedParams {
  double c_m_uF_cm2 = 0.95;
  double area_cm2 = 7.54e-6;  // soma as a cylinder, L 15 um, r 8 um
  double g_leak_mS_cm2 = 0.02;
  double g_ca_mS_cm2 = 0.001;
  double g_m_mS_cm2 = 0.05;  // calibrated (EDLUT: 0.75), see engine/calibration.h
  double e_leak_mV = -70.0;
  double e_ca_mV = 125.0;
  double e_m_mV = -95.0;
  double e_ampa_mV = 0.0;
  double e_gaba_mV = -80.0;
  double tau_ampa_ms = 1.0;
  double tau_gaba_ms = 2.0;
  double v_threshold_mV = -35.0;
  double v_spike_peak_mV = 31.0;
  double spike_duration_ms = 1.35;
  double spike_rise_fraction = 0.5;

  // Throws std::invalid_argument naming the parameter by its key under `prefix`.
  void validate(const std::string& prefix = "network.pc.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

// The gate map of a triangular spike: along the prescribed voltage the gate equation (17) is
// linear, x(s) = A(s) x(0) + B(s); A and B are tabulated once (fine RK4) so that a gate can be
// advanced exactly between any two times since the crossing.
class TriangleGateMap {
 public:
  TriangleGateMap() = default;
  TriangleGateMap(const TriangleSpike& triangle, GateRates (*rates)(double v_mV));
  double advance(double x, double from_ms, double to_ms) const;
  // The tabulated A and B at points 0 .. kPoints, kPoints / duration per ms.
  static constexpr int kPoints = 1024;
  double a_at(int k) const { return a_[k]; }
  double b_at(int k) const { return b_[k]; }
  double per_ms() const { return per_ms_; }
  // A(s), B(s) since_ms after the crossing (from_crossing is a x(0) + b).
  void coefficients(double since_ms, double* a, double* b) const { lookup(since_ms, a, b); }
  // The gate since_ms after the crossing, from its value at the crossing: A(s) x(0) + B(s).
  double from_crossing(double x_at_crossing, double since_ms) const {
    double a, b;
    lookup(since_ms, &a, &b);
    return a * x_at_crossing + b;
  }

 private:
  void lookup(double since_ms, double* a, double* b) const {
    const double x = std::clamp(since_ms * per_ms_, 0.0, static_cast<double>(kPoints));
    const int k = std::min(kPoints - 1, static_cast<int>(x));
    const double u = x - k;
    *a = a_[k] + (a_[k + 1] - a_[k]) * u;
    *b = b_[k] + (b_[k + 1] - b_[k]) * u;
  }
  double ds_ms_ = 1.0, per_ms_ = 1.0;
  std::vector<double> a_, b_;
};

// The Ca and M triangle maps in one 64-byte record per interval k (A, its step to k + 1, B, its
// step, for each gate): the cells inside a spike load one cache line each (gate_table.h's
// load_records_transposed) instead of eight scattered doubles. Same arithmetic as
// TriangleGateMap::from_crossing, so the same results.
struct alignas(64) TrianglePairRecord {
  double a_c, da_c, b_c, db_c, a_m, da_m, b_m, db_m;
};

struct PcReducedLayer final : NeuronLayer {
  PcReducedLayer(const PcReducedParams& params, int size, double dt_ms);

  void step(double t_ms, std::vector<int>* spiking, std::vector<double>* spike_times_ms) override;
  int size() const override { return static_cast<int>(v_mV.size()); }
  std::vector<double>* conductances(SynapseKind kind) override {
    return by_kind(kind, &g_ampa_nS, nullptr, &g_gaba_nS);
  }
  void set_substeps(
      int count) override;  // fast-path sub-steps per step (default from kMaxSubstepMs)
  int substep_count() const override { return substeps_; }
  void state_fields(StateFields* out) override;

  static constexpr double kMaxSubstepMs = 0.125;    // fast-path membrane sub-step bound
  static constexpr int kFineSubsteps = 4;           // sub-steps of a step near threshold
  static constexpr double kCrossingMarginMv = 1.0;  // "near threshold" band

  PcReducedParams params;
  double dt_ms;
  std::vector<double> v_mV, c, m, g_ampa_nS, g_gaba_nS;
  std::vector<double> spike_start_ms;
  std::vector<double> c_at_spike, m_at_spike;  // gate values at the last threshold crossing

 private:
  SynapseStep ampa_, gaba_, ampa_sub_, gaba_sub_, ampa_fine_, gaba_fine_;
  int substeps_ = 1;
  std::vector<double> sub_decay_ampa_, sub_decay_gaba_;
  TriangleSpike triangle_;
  TriangleGateMap ca_map_, m_map_;
  std::vector<TrianglePairRecord> triangle_pair_;  // ca_map_ and m_map_ together
  GateTable ca_table_, m_table_;                   // Ca and M gates, decay over one step
  GateTable ca_fine_table_, m_fine_table_;         // decay over one near-threshold sub-step
  GatePairTable gates_step_, gates_fine_;  // the same, both gates in one record per interval
  double nS_to_mS_cm2_;
  std::vector<double> v_next_, c_next_, m_next_, v_sum_, dv_last_;

  // The slow paths, each over a compact list of this step's cells (they read the start-of-step
  // state and overwrite the fast path's result in v_next_, c_next_, m_next_).
  void inside_spike(double t_end);
  void leaving_spike(double t_ms, std::vector<int>* spiking, std::vector<double>* spike_times_ms);
  void near_threshold(double t_ms, std::vector<int>* spiking, std::vector<double>* spike_times_ms);
  // Cell i crosses threshold at t_spike, ts into a sub-step that started at v_before with gates
  // c_before, m_before: its gates at the crossing, then the triangle up to t_end.
  void start_spike(int i, double t_spike, double ts, double v_before, double c_before,
                   double m_before, double t_end, std::vector<int>* spiking,
                   std::vector<double>* spike_times_ms);
  // This step's slow cells by kind (the first n_inside_, n_leaving_, n_near_ entries), and a
  // kind code per cell (0 fast, 1 inside a spike, 2 leaving one, 4 near threshold).
  std::vector<int> kind_, inside_, leaving_, near_;
  int n_inside_ = 0, n_leaving_ = 0, n_near_ = 0;
  std::vector<double> inside_since_, inside_c_, inside_m_;  // the inside cells gathered
  // The cells leaving a spike gathered for their first step (pc_leaving_first_step): inputs,
  // then the gates and conductances at the spike's end and that step's result.
  struct LeavingBatch {
    std::vector<double> spike_start, c_at, m_at, ge, gi, c, m, v1, c1, m1, done;
  } leaving_batch_;
  // Near-threshold cells gathered (structure of arrays) so that their fine sub-steps vectorise.
  struct NearBatch {
    std::vector<double> v, c, m, ge, gi;              // running state
    std::vector<double> crossed, sub;                 // crossing flag (0/1), its sub-step
    std::vector<double> v0, v1, v_inf, rate, c0, m0;  // the crossing sub-step's start and end
    std::vector<double> v_sum;                        // sub-step start + end voltage
    void resize(int n);
  } near_batch_;
};

}  // namespace vorbench
