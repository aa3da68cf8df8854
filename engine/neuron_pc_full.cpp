#include "engine/neuron_pc_full.h"

#include <algorithm>
#include <cmath>

#include "common/param_registry.h"
#include "engine/fast_math.h"
#include "engine/pc_gates.h"

namespace vorbench {

void PcFullParams::validate(const std::string& p) const { check_registered_ranges(*this, p); }

void PcFullParams::register_params(ParamRegistry& r, const std::string& p) {
  const char* kMiddleton = "Middleton et al. 2008 (the paper gives none)";
  r.add(p + "c_m_uF_cm2", &c_m_uF_cm2,
        {1e-3, 100, "uF/cm2", kMiddleton, "full PC specific capacitance"});
  r.add(p + "area_cm2", &area_cm2,
        {1e-9, 1e-2, "cm2", "authors' simulator (EDLUT), docs/model.md",
         "full PC soma area (as the reduced model)"});
  r.add(p + "g_na_mS_cm2", &g_na_mS_cm2,
        {0, 1000, "mS/cm2", kMiddleton, "full PC transient Na conductance, eq. (13)"});
  r.add(p + "g_k_mS_cm2", &g_k_mS_cm2,
        {0, 1000, "mS/cm2", kMiddleton, "full PC delayed-rectifier K conductance, eq. (13)"});
  r.add(p + "g_ca_mS_cm2", &g_ca_mS_cm2,
        {0, 100, "mS/cm2", kMiddleton, "full PC high-threshold Ca conductance, eq. (13)"});
  r.add(p + "g_leak_mS_cm2", &g_leak_mS_cm2,
        {1e-5, 100, "mS/cm2", kMiddleton, "full PC leak conductance, eq. (13)"});
  r.add(p + "g_m_mS_cm2", &g_m_mS_cm2,
        {0, 100, "mS/cm2", kMiddleton, "full PC M-current conductance, eq. (13)"});
  r.add(p + "e_na_mV", &e_na_mV, {0, 150, "mV", "paper eq. (13)", "full PC Na reversal"});
  r.add(p + "e_k_mV", &e_k_mV, {-150, 0, "mV", "paper eq. (13)", "full PC K reversal"});
  r.add(p + "e_ca_mV", &e_ca_mV, {0, 200, "mV", "paper eq. (13)", "full PC Ca reversal"});
  r.add(p + "e_leak_mV", &e_leak_mV, {-120, 0, "mV", "paper eq. (13)", "full PC leak reversal"});
  r.add(p + "e_m_mV", &e_m_mV, {-150, 0, "mV", "paper eq. (13)", "full PC M-current reversal"});
  r.add(p + "e_ampa_mV", &e_ampa_mV,
        {-50, 50, "mV", "paper eq. (14)", "full PC AMPA reversal potential"});
  r.add(p + "e_gaba_mV", &e_gaba_mV,
        {-120, -40, "mV", "paper eq. (14)", "full PC GABA reversal potential"});
  r.add(p + "tau_ampa_ms", &tau_ampa_ms,
        {0.01, 1e12, "ms", "authors' simulator (EDLUT), docs/model.md", "full PC AMPA decay"});
  r.add(p + "tau_gaba_ms", &tau_gaba_ms,
        {0.01, 1e12, "ms", "authors' simulator (EDLUT), docs/model.md", "full PC GABA decay"});
  r.add(p + "i_bias_uA_cm2", &i_bias_uA_cm2,
        {-1000, 1000, "uA/cm2", "choice", "full PC injected bias current (depolarising if > 0)"});
  r.add(p + "v_spike_detect_mV", &v_spike_detect_mV,
        {-60, 50, "mV", "choice", "full PC spike detection: upward crossing of this voltage"});
  r.add(p + "m0_half_mV", &m0_half_mV,
        {-80, 0, "mV", "Middleton et al. 2008 (Kramer, Traub & Kopell 2008)",
         "full PC Na activation half-voltage of m0, Table II (paper: -48)"});
}

// The rate functions are written branch-free (selects, no early returns) so that the cell loop
// vectorises.
GateKinetics pc_full_n(double v) {
  const double x0 = 1.0 / (1.0 + exp_fast((-v - 29.5) / 10.0));
  const double tau = 0.25 + 4.35 * exp_fast(-std::fabs(v + 10.0) / 10.0);
  return {x0, tau};
}

GateKinetics pc_full_h(double v) {
  return {1.0 / (1.0 + exp_fast((v + 59.4) / 10.7)),
          0.15 + 1.15 / (1.0 + exp_fast((v + 33.5) / 15.0))};
}

GateKinetics pc_full_c(double v) {
  const GateRates r = pc_ca_rates(v);
  const double sum = r.alpha + r.beta;
  return {r.alpha / sum, 1.0 / sum};
}

GateKinetics pc_full_m(double v) {
  const GateRates r = pc_m_rates(v);
  const double sum = r.alpha + r.beta;
  return {r.alpha / sum, 1.0 / sum};
}

double pc_full_m0(double v, double half_mV) { return 1.0 / (1.0 + exp_fast((half_mV - v) / 10.0)); }

PcFullLayer::PcFullLayer(const PcFullParams& p, int size, double dt)
    : params(p),
      dt_ms(dt),
      v_mV(size, p.e_leak_mV),
      n(size),
      h(size),
      c(size),
      m(size),
      g_ampa_nS(size, 0.0),
      g_gaba_nS(size, 0.0),
      nS_to_mS_cm2_(1e-6 / p.area_cm2),
      crossing_ms_(size, -1.0) {
  params.validate();
  require_positive("dt_ms", dt);
  set_substeps(substeps_for(dt, kMaxSubstepMs));
  // Start at the resting state of the gates at E_L.
  const double v0 = p.e_leak_mV;
  std::fill(n.begin(), n.end(), pc_full_n(v0).x0);
  std::fill(h.begin(), h.end(), pc_full_h(v0).x0);
  std::fill(c.begin(), c.end(), pc_full_c(v0).x0);
  std::fill(m.begin(), m.end(), pc_full_m(v0).x0);
}

void PcFullLayer::set_substeps(int count) {
  substeps_ = std::max(1, count);
  ampa_ = SubsteppedSynapse(dt_ms, params.tau_ampa_ms, substeps_);
  gaba_ = SubsteppedSynapse(dt_ms, params.tau_gaba_ms, substeps_);
}

namespace {

struct FullState {
  double v, n, h, c, m;
};

inline double relax(double x, GateKinetics k, double dt) {
  return k.x0 + (x - k.x0) * exp_fast(-dt / k.tau_ms);
}

// Advances `from` by dt with the rates and conductances evaluated at `at` (frozen over dt):
// each gate relaxes exactly towards x0(V_at), the membrane exactly towards its V_inf.
inline FullState advance(const PcFullParams& p, const FullState& from, const FullState& at,
                         double g_e, double g_i, double dt) {
  const double va = at.v;
  FullState r;
  r.n = relax(from.n, pc_full_n(va), dt);
  r.h = relax(from.h, pc_full_h(va), dt);
  r.c = relax(from.c, pc_full_c(va), dt);
  r.m = relax(from.m, pc_full_m(va), dt);
  const double m0 = pc_full_m0(va, p.m0_half_mV);
  const double n2 = at.n * at.n;
  const double g_k = p.g_k_mS_cm2 * n2 * n2;
  const double g_na = p.g_na_mS_cm2 * m0 * m0 * m0 * at.h;
  const double g_ca = p.g_ca_mS_cm2 * at.c * at.c;
  const double g_m = p.g_m_mS_cm2 * at.m;
  const double g_total = g_k + g_na + g_ca + p.g_leak_mS_cm2 + g_m + g_e + g_i;
  const double drive = g_k * p.e_k_mV + g_na * p.e_na_mV + g_ca * p.e_ca_mV +
                       p.g_leak_mS_cm2 * p.e_leak_mV + g_m * p.e_m_mV + g_e * p.e_ampa_mV +
                       g_i * p.e_gaba_mV + p.i_bias_uA_cm2;
  const double v_inf = drive / g_total;
  r.v = v_inf + (from.v - v_inf) * exp_fast(-dt * g_total / p.c_m_uF_cm2);
  return r;
}

// One sub-step of every cell (the loop that must vectorise).
void full_substep(const PcFullParams p, int count, double hs, double t0, double ge_factor,
                  double gi_factor, double* __restrict v, double* __restrict n,
                  double* __restrict h, double* __restrict c, double* __restrict m,
                  double* __restrict crossing, const double* __restrict ga,
                  const double* __restrict gg) {
  const double th = p.v_spike_detect_mV;
  for (int i = 0; i < count; ++i) {
    const FullState s0{v[i], n[i], h[i], c[i], m[i]};
    const double ge = ga[i] * ge_factor, gi = gg[i] * gi_factor;
    const FullState mid = advance(p, s0, s0, ge, gi, 0.5 * hs);
    const FullState s1 = advance(p, s0, mid, ge, gi, hs);
    // Upward crossing of the detection level: time by linear interpolation (select, no branch).
    const double up = static_cast<double>(s0.v < th) * static_cast<double>(s1.v >= th) *
                      static_cast<double>(crossing[i] < 0.0);
    const double span = s1.v - s0.v;
    const double frac = (th - s0.v) / (span + (1.0 - up));
    crossing[i] = up * (t0 + hs * frac) + (1.0 - up) * crossing[i];
    v[i] = s1.v;
    n[i] = s1.n;
    h[i] = s1.h;
    c[i] = s1.c;
    m[i] = s1.m;
  }
}

}  // namespace

void PcFullLayer::step(double t_ms, std::vector<int>* spiking,
                       std::vector<double>* spike_times_ms) {
  const int count = size();
  const double hs = dt_ms / substeps_;
  std::fill(crossing_ms_.begin(), crossing_ms_.end(), -1.0);
  double ge_factor = nS_to_mS_cm2_ * ampa_.sub.average,
         gi_factor = nS_to_mS_cm2_ * gaba_.sub.average;
  for (int s = 0; s < substeps_; ++s) {
    full_substep(params, count, hs, t_ms + s * hs, ge_factor, gi_factor, v_mV.data(), n.data(),
                 h.data(), c.data(), m.data(), crossing_ms_.data(), g_ampa_nS.data(),
                 g_gaba_nS.data());
    ge_factor *= ampa_.sub.decay;
    gi_factor *= gaba_.sub.decay;
  }
  for (int i = 0; i < count; ++i) {
    if (crossing_ms_[i] >= 0.0) {
      spiking->push_back(i);
      spike_times_ms->push_back(crossing_ms_[i]);
    }
  }
  decay_conductances(g_ampa_nS, ampa_.step);
  decay_conductances(g_gaba_nS, gaba_.step);
}

void PcFullLayer::state_fields(StateFields* out) {
  out->fixed("v_mV", &v_mV);
  out->fixed("n", &n);
  out->fixed("h", &h);
  out->fixed("c", &c);
  out->fixed("m", &m);
  out->fixed("g_ampa_nS", &g_ampa_nS);
  out->fixed("g_gaba_nS", &g_gaba_nS);
}

}  // namespace vorbench
