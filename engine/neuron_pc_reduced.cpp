#include "engine/neuron_pc_reduced.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "common/param_registry.h"
#include "engine/compact.h"
#include "engine/fast_math.h"

namespace vorbench {

void PcReducedParams::validate(const std::string& p) const {
  check_registered_ranges(*this, p);
  triangle_spike(*this).validate(p);
}

void PcReducedParams::register_params(ParamRegistry& r, const std::string& p) {
  const char* kRef = "authors' simulator (EDLUT), docs/model.md";
  const char* kEdlut = "authors' simulator (EDLUT)";
  r.add(p + "c_m_uF_cm2", &c_m_uF_cm2, {1e-3, 100, "uF/cm2", kEdlut, "PC specific capacitance"});
  r.add(p + "area_cm2", &area_cm2,
        {1e-9, 1e-2, "cm2", kRef, "PC soma area (a cylinder, L 15 um, r 8 um)"});
  r.add(p + "g_leak_mS_cm2", &g_leak_mS_cm2,
        {1e-5, 100, "mS/cm2", kEdlut, "PC leak conductance, eq. (18)"});
  r.add(p + "g_ca_mS_cm2", &g_ca_mS_cm2,
        {0, 100, "mS/cm2", kEdlut, "PC high-threshold Ca conductance, eq. (18)"});
  r.add(p + "g_m_mS_cm2", &g_m_mS_cm2,
        {0, 100, "mS/cm2", "calibration, engine/calibration.h",
         "PC muscarinic K (M current) conductance, eq. (18) (EDLUT: 0.75)"});
  r.add(p + "e_leak_mV", &e_leak_mV,
        {-120, 0, "mV", "paper eq. (18)", "PC leak reversal, where the spike ends"});
  r.add(p + "e_ca_mV", &e_ca_mV, {0, 200, "mV", "paper eq. (18)", "PC Ca reversal potential"});
  r.add(p + "e_m_mV", &e_m_mV, {-150, 0, "mV", "paper eq. (18)", "PC M-current reversal"});
  r.add(p + "e_ampa_mV", &e_ampa_mV,
        {-50, 50, "mV", "paper eq. (14)", "PC AMPA reversal potential"});
  r.add(p + "e_gaba_mV", &e_gaba_mV,
        {-120, -40, "mV", "paper eq. (14)", "PC GABA reversal potential"});
  r.add(p + "tau_ampa_ms", &tau_ampa_ms, {0.01, 1e12, "ms", kRef, "PC AMPA decay"});
  r.add(p + "tau_gaba_ms", &tau_gaba_ms, {0.01, 1e12, "ms", kRef, "PC GABA decay"});
  r.add(p + "v_threshold_mV", &v_threshold_mV, {-100, 0, "mV", kEdlut, "PC spike threshold"});
  register_triangle_spike(r, p, "PC", &v_spike_peak_mV, &spike_duration_ms, &spike_rise_fraction);
}

PcReducedLayer::PcReducedLayer(const PcReducedParams& p, int n, double dt)
    : params(p),
      dt_ms(dt),
      v_mV(n, p.e_leak_mV),
      c(n),
      m(n),
      g_ampa_nS(n, 0.0),
      g_gaba_nS(n, 0.0),
      spike_start_ms(n, -1e300),
      c_at_spike(n, 0.0),
      m_at_spike(n, 0.0),
      ampa_(dt, p.tau_ampa_ms),
      gaba_(dt, p.tau_gaba_ms),
      triangle_(triangle_spike(p)),
      nS_to_mS_cm2_(1e-6 / p.area_cm2),
      v_next_(n),
      c_next_(n),
      m_next_(n),
      v_sum_(n),
      dv_last_(n),
      kind_(n),
      inside_(n + kCompactSlack),
      leaving_(n + kCompactSlack),
      near_(n + kCompactSlack) {
  params.validate();
  require_positive("dt_ms", dt);
  const GateRates rc = pc_ca_rates(p.e_leak_mV), rm = pc_m_rates(p.e_leak_mV);
  for (int i = 0; i < n; ++i) {
    c[i] = rc.alpha / (rc.alpha + rc.beta);
    m[i] = rm.alpha / (rm.alpha + rm.beta);
  }
  set_substeps(substeps_for(dt, kMaxSubstepMs));
  ampa_fine_ = SynapseStep(dt / kFineSubsteps, p.tau_ampa_ms);
  gaba_fine_ = SynapseStep(dt / kFineSubsteps, p.tau_gaba_ms);
  ca_map_ = TriangleGateMap(triangle_, pc_ca_rates);
  m_map_ = TriangleGateMap(triangle_, pc_m_rates);
  triangle_pair_.resize(TriangleGateMap::kPoints);  // intervals 0 .. kPoints - 1
  for (int k = 0; k < TriangleGateMap::kPoints; ++k) {
    triangle_pair_[k] = {ca_map_.a_at(k), ca_map_.a_at(k + 1) - ca_map_.a_at(k),
                         ca_map_.b_at(k), ca_map_.b_at(k + 1) - ca_map_.b_at(k),
                         m_map_.a_at(k),  m_map_.a_at(k + 1) - m_map_.a_at(k),
                         m_map_.b_at(k),  m_map_.b_at(k + 1) - m_map_.b_at(k)};
  }
  for (auto* x : {&inside_since_, &inside_c_, &inside_m_}) x->resize(padded_batch_size(n));
  for (auto* x : {&leaving_batch_.spike_start, &leaving_batch_.c_at, &leaving_batch_.m_at,
                  &leaving_batch_.ge, &leaving_batch_.gi, &leaving_batch_.c, &leaving_batch_.m,
                  &leaving_batch_.v1, &leaving_batch_.c1, &leaving_batch_.m1, &leaving_batch_.done})
    x->resize(padded_batch_size(n));
  ca_table_ = GateTable(pc_ca_rates, dt);
  m_table_ = GateTable(pc_m_rates, dt);
  ca_fine_table_ = GateTable(pc_ca_rates, dt / kFineSubsteps);
  m_fine_table_ = GateTable(pc_m_rates, dt / kFineSubsteps);
  if (!ca_table_.same_grid(m_table_) || !ca_fine_table_.same_grid(m_fine_table_))
    throw std::logic_error("PC gate tables must share one voltage grid");
  gates_step_ = GatePairTable(ca_table_, m_table_);
  gates_fine_ = GatePairTable(ca_fine_table_, m_fine_table_);
  near_batch_.resize(n);
}

void PcReducedLayer::set_substeps(int count) {
  substeps_ = std::max(1, count);
  set_substep_synapse(dt_ms, substeps_, params.tau_ampa_ms, &ampa_sub_, &sub_decay_ampa_);
  set_substep_synapse(dt_ms, substeps_, params.tau_gaba_ms, &gaba_sub_, &sub_decay_gaba_);
}

void PcReducedLayer::NearBatch::resize(int n) {
  for (auto* x : {&v, &c, &m, &ge, &gi, &crossed, &sub, &v0, &v1, &v_inf, &rate, &c0, &m0, &v_sum})
    x->resize(padded_batch_size(n));
}

TriangleGateMap::TriangleGateMap(const TriangleSpike& tri, GateRates (*rates)(double v_mV))
    : ds_ms_(tri.duration_ms / kPoints),
      per_ms_(kPoints / tri.duration_ms),
      a_(kPoints + 1),
      b_(kPoints + 1) {
  // Along the prescribed triangle, x' = alpha(V(s)) (1 - x) - beta(V(s)) x is linear in x, so
  // x(s) = A(s) x(0) + B(s) with A' = -(alpha + beta) A, B' = alpha - (alpha + beta) B,
  // A(0) = 1, B(0) = 0 (RK4, 8 steps per table interval).
  a_[0] = 1.0;
  b_[0] = 0.0;
  const int fine = 8;
  const double h = ds_ms_ / fine;
  auto f = [&](double s, double a, double b, double* da, double* db) {
    const GateRates r = rates(tri.voltage_mV(s));
    *da = -(r.alpha + r.beta) * a;
    *db = r.alpha - (r.alpha + r.beta) * b;
  };
  double a = 1.0, b = 0.0, s = 0.0;
  for (int k = 1; k <= kPoints; ++k) {
    for (int q = 0; q < fine; ++q) {
      double ka1, kb1, ka2, kb2, ka3, kb3, ka4, kb4;
      f(s, a, b, &ka1, &kb1);
      f(s + 0.5 * h, a + 0.5 * h * ka1, b + 0.5 * h * kb1, &ka2, &kb2);
      f(s + 0.5 * h, a + 0.5 * h * ka2, b + 0.5 * h * kb2, &ka3, &kb3);
      f(s + h, a + h * ka3, b + h * kb3, &ka4, &kb4);
      a += h / 6 * (ka1 + 2 * ka2 + 2 * ka3 + ka4);
      b += h / 6 * (kb1 + 2 * kb2 + 2 * kb3 + kb4);
      s += h;
    }
    a_[k] = a;
    b_[k] = b;
  }
}

double TriangleGateMap::advance(double x, double from_ms, double to_ms) const {
  double a0, b0, a1, b1;
  lookup(from_ms, &a0, &b0);
  lookup(to_ms, &a1, &b1);
  return a1 / a0 * (x - b0) + b1;
}

namespace {

struct PcUpdate {
  double v, v_inf, rate_per_ms;
};
// Exponential-Euler membrane sub-step with fixed gate values and (already averaged, mS/cm2)
// synaptic conductances.
[[gnu::always_inline]] inline PcUpdate pc_update(const PcReducedParams& p, double v, double c,
                                                 double m, double g_syn_e, double g_syn_i,
                                                 double h_ms) {
  const double g_ca = p.g_ca_mS_cm2 * c * c, g_m = p.g_m_mS_cm2 * m;
  const double g_total = p.g_leak_mS_cm2 + g_ca + g_m + g_syn_e + g_syn_i;
  const double drive = p.g_leak_mS_cm2 * p.e_leak_mV + g_ca * p.e_ca_mV + g_m * p.e_m_mV +
                       g_syn_e * p.e_ampa_mV + g_syn_i * p.e_gaba_mV;
  const double v_inf = drive / g_total;
  const double rate = g_total * (1.0 / p.c_m_uF_cm2);  // loop-invariant inverse: no division
  return {v_inf + (v - v_inf) * exp_fast(-h_ms * rate), v_inf, rate};
}

// The fast path's constants in single precision (see pc_fast_substep).
struct PcFastConstants {
  float g_leak, leak_drive, g_ca_max, g_m_max, e_ca, e_m, e_ampa, e_gaba, h_per_c;
  PcFastConstants(const PcReducedParams& p, double hs)
      : g_leak(static_cast<float>(p.g_leak_mS_cm2)),
        leak_drive(static_cast<float>(p.g_leak_mS_cm2 * p.e_leak_mV)),
        g_ca_max(static_cast<float>(p.g_ca_mS_cm2)),
        g_m_max(static_cast<float>(p.g_m_mS_cm2)),
        e_ca(static_cast<float>(p.e_ca_mV)),
        e_m(static_cast<float>(p.e_m_mV)),
        e_ampa(static_cast<float>(p.e_ampa_mV)),
        e_gaba(static_cast<float>(p.e_gaba_mV)),
        h_per_c(static_cast<float>(hs / p.c_m_uF_cm2)) {}
};

// The voltage change of one exponential-Euler sub-step (eq. 18) in single precision, the gates'
// conductances g_ca, g_m and the synaptic ones ge, gi (mS/cm2) given.
[[gnu::always_inline]] inline float pc_fast_dv(const PcFastConstants& k, float vf, float g_ca,
                                               float g_m, float ge, float gi) {
  const float g_total = k.g_leak + g_ca + g_m + ge + gi;
  const float v_inf =
      (k.leak_drive + g_ca * k.e_ca + g_m * k.e_m + ge * k.e_ampa + gi * k.e_gaba) / g_total;
  return (v_inf - vf) * one_minus_exp_neg_f(k.h_per_c * g_total);
}

// One fast-path membrane sub-step of every cell (the loop that must vectorise: raw restrict
// pointers and the parameters by value); accumulates the sub-step mean voltages. The change is
// computed in single precision (16 cells per AVX-512 vector instead of 8) and added to the
// double voltage, so that rounding stays relative to the change (~1e-7 of it), far below the
// scheme's error; cells near threshold are integrated again in double (pc_near_substeps).
// kFirst: the step's first sub-step, from v_start into v_sub, starting the sums (no copy and
// clear before it); otherwise v_sub in place.
template <bool kFirst>
void pc_fast_substep(const PcFastConstants k, int n, double fe, double fi,
                     const double* __restrict v_start, double* __restrict v_sub,
                     double* __restrict v_sum, double* __restrict dv_last,
                     const double* __restrict c, const double* __restrict m,
                     const double* __restrict ga, const double* __restrict gg) {
  const float fe_f = static_cast<float>(fe), fi_f = static_cast<float>(fi);
  for (int i = 0; i < n; ++i) {
    const double v = kFirst ? v_start[i] : v_sub[i];
    const float cf = static_cast<float>(c[i]);
    const float g_ca = k.g_ca_max * cf * cf, g_m = k.g_m_max * static_cast<float>(m[i]);
    const float dv = pc_fast_dv(k, static_cast<float>(v), g_ca, g_m,
                                static_cast<float>(ga[i]) * fe_f, static_cast<float>(gg[i]) * fi_f);
    const double mean = v + 0.5 * static_cast<double>(dv);  // (v + v1) / 2 of the sub-step
    v_sum[i] = kFirst ? mean : v_sum[i] + mean;
    dv_last[i] = dv;
    v_sub[i] = v + dv;
  }
}

// Two sub-steps of every cell in one pass, the first from v_start (a step of two sub-steps,
// the default): the same arithmetic per cell as pc_fast_substep<true> then <false>, so the same
// bits, with the cell's voltage, gates and conductances kept in registers between the two.
void pc_fast_substep_pair(const PcFastConstants k, int n, double fe0, double fi0, double fe1,
                          double fi1, const double* __restrict v_start, double* __restrict v_sub,
                          double* __restrict v_sum, double* __restrict dv_last,
                          const double* __restrict c, const double* __restrict m,
                          const double* __restrict ga, const double* __restrict gg) {
  const float fe0_f = static_cast<float>(fe0), fi0_f = static_cast<float>(fi0),
              fe1_f = static_cast<float>(fe1), fi1_f = static_cast<float>(fi1);
  for (int i = 0; i < n; ++i) {
    const double v0 = v_start[i];
    const float cf = static_cast<float>(c[i]);
    const float g_ca = k.g_ca_max * cf * cf, g_m = k.g_m_max * static_cast<float>(m[i]);
    const float ga_f = static_cast<float>(ga[i]), gg_f = static_cast<float>(gg[i]);
    const float dv0 = pc_fast_dv(k, static_cast<float>(v0), g_ca, g_m, ga_f * fe0_f, gg_f * fi0_f);
    const double mean0 = v0 + 0.5 * static_cast<double>(dv0);
    const double v1 = v0 + dv0;
    const float dv1 = pc_fast_dv(k, static_cast<float>(v1), g_ca, g_m, ga_f * fe1_f, gg_f * fi1_f);
    const double mean1 = v1 + 0.5 * static_cast<double>(dv1);
    v_sum[i] = mean0 + mean1;
    dv_last[i] = dv1;
    v_sub[i] = v1 + dv1;
  }
}

// This step's slow cells, by kind: inside a triangular spike for the whole step, leaving one
// (it ends inside the step), or near threshold (V ends above threshold, or within the margin of it
// on the way down). Kinds vectorised, then a branch-free compaction into the three lists.
struct SlowCounts {
  int inside, leaving, near;
};
SlowCounts pc_slow_cells(int n, double t_ms, double t_end, double spike_duration_ms, double v_th,
                         double margin, const double* __restrict spike_start,
                         const double* __restrict v0, const double* __restrict v1,
                         const double* __restrict dv_last, int* __restrict kind,
                         int* __restrict inside, int* __restrict leaving, int* __restrict near) {
  for (int i = 0; i < n; ++i) {  // vectorised
    const double spike_end = spike_start[i] + spike_duration_ms;
    const double v_hi = v0[i] > v1[i] ? v0[i] : v1[i];
    const bool in_spike = spike_end > t_ms;
    const bool whole = spike_end >= t_end;
    const bool may_cross = v1[i] >= v_th || (v_hi >= v_th - margin && dv_last[i] < 0.0);
    kind[i] = (whole ? 1 : 0) | ((in_spike & !whole) ? 2 : 0) | ((!in_spike & may_cross) ? 4 : 0);
  }
  return {compact_flagged(n, kind, 1, inside), compact_flagged(n, kind, 2, leaving),
          compact_flagged(n, kind, 4, near)};
}

}  // namespace

void PcReducedLayer::step(double t_ms, std::vector<int>* spiking,
                          std::vector<double>* spike_times_ms) {
  const int n = size(), k = substeps_;
  const PcReducedParams& p = params;
  const double h = dt_ms, hs = h / k, t_end = t_ms + h;
  // Fast path for every cell as if it were between spikes (vectorised): `substeps_`
  // exponential-Euler membrane sub-steps with the gates at their start-of-step values and exact
  // sub-step averages of the synaptic conductances (the gates change little in a step and feed
  // back on V only through small conductances), then both gates relax over the step at the
  // step's mean voltage: the Ca gate (tau ~ 1 ms, 4 steps) and the slow M gate (tau from ~3 ms
  // in a spike to ~1 s at rest). Relaxing Ca per sub-step instead changes the RK4 check
  // (tests/engine/neuron_reference_test) by less than 1e-5 ms and costs a table lookup more.
  // Taking the voltage from this step (not extrapolated from the last) matters: PF volleys
  // make V jump at the start of a step.
  // Sub-steps outside, cells inside, so that the cell loop vectorises.
  const PcFastConstants fast(p, hs);
  auto fe = [&](int s) { return nS_to_mS_cm2_ * ampa_sub_.average * sub_decay_ampa_[s]; };
  auto fi = [&](int s) { return nS_to_mS_cm2_ * gaba_sub_.average * sub_decay_gaba_[s]; };
  if (k == 2) {
    pc_fast_substep_pair(fast, n, fe(0), fi(0), fe(1), fi(1), v_mV.data(), v_next_.data(),
                         v_sum_.data(), dv_last_.data(), c.data(), m.data(), g_ampa_nS.data(),
                         g_gaba_nS.data());
  } else {
    for (int s = 0; s < k; ++s)
      (s == 0 ? pc_fast_substep<true> : pc_fast_substep<false>)(fast, n, fe(s), fi(s), v_mV.data(),
                                                                v_next_.data(), v_sum_.data(),
                                                                dv_last_.data(), c.data(), m.data(),
                                                                g_ampa_nS.data(), g_gaba_nS.data());
  }
  // Both gates relaxed over the whole step at the step's mean voltage (the tables' decay is for
  // one step; they share one grid, so the voltage is located once).
  relax_gate_pair(gates_step_.view(), n, 1.0 / k, v_sum_.data(), c.data(), m.data(), c_next_.data(),
                  m_next_.data());
  // Slow paths: cells inside a triangular spike (gates advanced by the exact triangle map),
  // leaving one, or near threshold (re-integrated with kFineSubsteps sub-steps, the crossing
  // solved for exactly inside its sub-step).
  const SlowCounts slow =
      pc_slow_cells(n, t_ms, t_end, p.spike_duration_ms, p.v_threshold_mV, kCrossingMarginMv,
                    spike_start_ms.data(), v_mV.data(), v_next_.data(), dv_last_.data(),
                    kind_.data(), inside_.data(), leaving_.data(), near_.data());
  n_inside_ = slow.inside;
  n_leaving_ = slow.leaving;
  n_near_ = slow.near;
  inside_spike(t_end);
  leaving_spike(t_ms, spiking, spike_times_ms);
  near_threshold(t_ms, spiking, spike_times_ms);
  v_mV.swap(v_next_);
  c.swap(c_next_);
  m.swap(m_next_);
  for (int i = 0; i < n; ++i) {
    g_ampa_nS[i] *= ampa_.decay;
    g_gaba_nS[i] *= gaba_.decay;
  }
}

#if defined(__AVX512F__)
namespace {
// The cells inside a spike at since[q] ms after their crossing (v, Ca and M gates from their
// values at the crossing), 8 per AVX-512 vector (count whole vectors); the same arithmetic as
// TriangleSpike::voltage_mV and TriangleGateMap::from_crossing.
void pc_inside_vector(const TriangleSpike tri, const TrianglePairRecord* rec, double per_ms,
                      int count, const double* since, const double* c_x, const double* m_x,
                      double* v_out, double* c_out, double* m_out) {
  const double rise_ms = tri.duration_ms * tri.rise_fraction, fall_ms = tri.duration_ms - rise_ms;
  const __m512d rise = _mm512_set1_pd(rise_ms), fall = _mm512_set1_pd(fall_ms),
                v_th = _mm512_set1_pd(tri.v_threshold_mV), peak = _mm512_set1_pd(tri.v_peak_mV),
                up = _mm512_set1_pd(tri.v_peak_mV - tri.v_threshold_mV),
                down = _mm512_set1_pd(tri.v_end_mV - tri.v_peak_mV), one = _mm512_set1_pd(1.0),
                per = _mm512_set1_pd(per_ms), zero = _mm512_setzero_pd(),
                points = _mm512_set1_pd(TriangleGateMap::kPoints);
  const __m256i last_k = _mm256_set1_epi32(TriangleGateMap::kPoints - 1);
  for (int q = 0; q < count; q += 8) {
    const __m512d s = _mm512_loadu_pd(since + q);
    const __m512d rising = _mm512_fmadd_pd(up, _mm512_div_pd(s, rise), v_th);
    const __m512d falling = _mm512_fmadd_pd(
        down, _mm512_min_pd(one, _mm512_div_pd(_mm512_sub_pd(s, rise), fall)), peak);
    _mm512_storeu_pd(
        v_out + q, _mm512_mask_blend_pd(_mm512_cmp_pd_mask(s, rise, _CMP_LE_OQ), falling, rising));
    const __m512d x = _mm512_min_pd(_mm512_max_pd(_mm512_mul_pd(s, per), zero), points);
    const __m256i k = _mm256_min_epi32(_mm512_cvttpd_epi32(x), last_k);
    const __m512d u = _mm512_sub_pd(x, _mm512_cvtepi32_pd(k));
    __m512d f[8];
    load_records_transposed(reinterpret_cast<const double*>(rec), k, f);
    const __m512d a_c = _mm512_fmadd_pd(f[1], u, f[0]), b_c = _mm512_fmadd_pd(f[3], u, f[2]),
                  a_m = _mm512_fmadd_pd(f[5], u, f[4]), b_m = _mm512_fmadd_pd(f[7], u, f[6]);
    _mm512_storeu_pd(c_out + q, _mm512_fmadd_pd(a_c, _mm512_loadu_pd(c_x + q), b_c));
    _mm512_storeu_pd(m_out + q, _mm512_fmadd_pd(a_m, _mm512_loadu_pd(m_x + q), b_m));
  }
}
}  // namespace
#endif

void PcReducedLayer::inside_spike(double t_end) {
#if defined(__AVX512F__)
  // Gathered, whole vectors (padding lanes repeat the first cell), then scattered back.
  const int count = n_inside_, padded = padded_batch_size(count);
  if (count == 0) return;
  for (int q = 0; q < padded; ++q) {
    const int i = inside_[q < count ? q : 0];
    inside_since_[q] = t_end - spike_start_ms[i];
    inside_c_[q] = c_at_spike[i];
    inside_m_[q] = m_at_spike[i];
  }
  pc_inside_vector(triangle_, triangle_pair_.data(), ca_map_.per_ms(), padded, inside_since_.data(),
                   inside_c_.data(), inside_m_.data(), inside_since_.data(), inside_c_.data(),
                   inside_m_.data());
  for (int q = 0; q < count; ++q) {
    const int i = inside_[q];
    v_next_[i] = inside_since_[q];
    c_next_[i] = inside_c_[q];
    m_next_[i] = inside_m_[q];
  }
#else
  for (int q = 0; q < n_inside_; ++q) {
    const int i = inside_[q];
    const double to = t_end - spike_start_ms[i];
    v_next_[i] = triangle_.voltage_mV(to);
    c_next_[i] = ca_map_.from_crossing(c_at_spike[i], to);
    m_next_[i] = m_map_.from_crossing(m_at_spike[i], to);
  }
#endif
}

void PcReducedLayer::start_spike(int i, double t_spike, double ts, double v_before, double c_before,
                                 double m_before, double t_end, std::vector<int>* spiking,
                                 std::vector<double>* spike_times_ms) {
  const PcReducedParams& p = params;
  spiking->push_back(i);
  spike_times_ms->push_back(t_spike);
  spike_start_ms[i] = t_spike;
  // Gates: between-spike dynamics up to the crossing, then the triangle.
  const double v_mean = 0.5 * (v_before + p.v_threshold_mV);
  c_at_spike[i] = ca_table_.view().relax(c_before, v_mean, ts);
  m_at_spike[i] = m_table_.view().relax(m_before, v_mean, ts);
  v_next_[i] = triangle_.voltage_mV(t_end - t_spike);
  c_next_[i] = ca_map_.from_crossing(c_at_spike[i], t_end - t_spike);
  m_next_[i] = m_map_.from_crossing(m_at_spike[i], t_end - t_spike);
}

namespace {
// The first, single exponential-Euler step of `count` gathered cells leaving a spike (from E_L
// at the spike's end to the step's end), vectorised across the cells; the same arithmetic as
// the scalar path it replaces. done[q] = 1 where that step ends below the near-threshold band
// (v1, c1, m1 are then the cell's end of step); c, m are the gates at the spike's end, ge0, gi0
// the synaptic conductances (mS/cm2) there.
[[gnu::noinline]] void pc_leaving_first_step(
    const PcReducedParams p, const GateTableView ca, const GateTableView mt, int count, double t_ms,
    double t_end, double nS_to_mS_cm2, double ca_a, double ca_b, double m_a, double m_b,
    double margin, const double* __restrict spike_start, const double* __restrict c_at,
    const double* __restrict m_at, double* __restrict ge0, double* __restrict gi0,
    double* __restrict c, double* __restrict m, double* __restrict v1, double* __restrict c1,
    double* __restrict m1, double* __restrict done) {
  for (int q = 0; q < count; ++q) {
    const double spike_end = spike_start[q] + p.spike_duration_ms;
    const double ci = ca_a * c_at[q] + ca_b, mi = m_a * m_at[q] + m_b;  // from_crossing
    const double v = p.e_leak_mV;
    const double rest = t_end - spike_end, skip = spike_end - t_ms;
    const double ge = ge0[q] * nS_to_mS_cm2 * exp_fast(-skip / p.tau_ampa_ms);
    const double gi = gi0[q] * nS_to_mS_cm2 * exp_fast(-skip / p.tau_gaba_ms);
    const SynapseStep se = synapse_step_fast(rest, p.tau_ampa_ms);
    const SynapseStep si = synapse_step_fast(rest, p.tau_gaba_ms);
    const PcUpdate u = pc_update(p, v, ci, mi, ge * se.average, gi * si.average, rest);
    const double v_mean = 0.5 * (v + u.v);
    done[q] = u.v < p.v_threshold_mV - margin;
    v1[q] = u.v;
    c1[q] = ca.relax(ci, v_mean, rest);
    m1[q] = mt.relax(mi, v_mean, rest);
    c[q] = ci;
    m[q] = mi;
    ge0[q] = ge;
    gi0[q] = gi;
  }
}
}  // namespace

void PcReducedLayer::leaving_spike(double t_ms, std::vector<int>* spiking,
                                   std::vector<double>* spike_times_ms) {
  const int count = n_leaving_;
  if (count == 0) return;
  const PcReducedParams& p = params;
  const GateTableView ca = ca_table_.view(), mt = m_table_.view();
  const double t_end = t_ms + dt_ms;
  // The rest of the step starts from E_L, 35 mV below threshold: one exponential-Euler step
  // suffices unless it ends near threshold (then kFineSubsteps sub-steps). That first step for
  // all the cells at once (gathered, whole vectors: padding lanes repeat the first cell).
  LeavingBatch& b = leaving_batch_;
  const int padded = padded_batch_size(count);
  for (int q = 0; q < padded; ++q) {
    const int i = leaving_[q < count ? q : 0];
    b.spike_start[q] = spike_start_ms[i];
    b.c_at[q] = c_at_spike[i];
    b.m_at[q] = m_at_spike[i];
    b.ge[q] = g_ampa_nS[i];
    b.gi[q] = g_gaba_nS[i];
  }
  double ca_a, ca_b, m_a, m_b;  // the triangle maps over the whole spike
  ca_map_.coefficients(p.spike_duration_ms, &ca_a, &ca_b);
  m_map_.coefficients(p.spike_duration_ms, &m_a, &m_b);
  pc_leaving_first_step(p, ca, mt, padded, t_ms, t_end, nS_to_mS_cm2_, ca_a, ca_b, m_a, m_b,
                        kCrossingMarginMv, b.spike_start.data(), b.c_at.data(), b.m_at.data(),
                        b.ge.data(), b.gi.data(), b.c.data(), b.m.data(), b.v1.data(), b.c1.data(),
                        b.m1.data(), b.done.data());
  for (int q = 0; q < count; ++q) {
    const int i = leaving_[q];
    if (b.done[q] != 0.0) {
      v_next_[i] = b.v1[q];
      c_next_[i] = b.c1[q];
      m_next_[i] = b.m1[q];
      continue;
    }
    const double spike_end = b.spike_start[q] + p.spike_duration_ms;
    const double rest = t_end - spike_end;
    double ci = b.c[q], mi = b.m[q], v = p.e_leak_mV;
    const double hf = rest / kFineSubsteps;
    const SynapseStep se = synapse_step_fast(hf, p.tau_ampa_ms);
    const SynapseStep si = synapse_step_fast(hf, p.tau_gaba_ms);
    double ge = b.ge[q] * se.average, gi = b.gi[q] * si.average;
    bool fired = false;
    for (int s = 0; s < kFineSubsteps && !fired; ++s) {
      const PcUpdate u = pc_update(p, v, ci, mi, ge, gi, hf);
      if (u.v >= p.v_threshold_mV) {
        const double ts =
            threshold_crossing_time_ms(v, u.v, u.v_inf, u.rate_per_ms, hf, p.v_threshold_mV);
        start_spike(i, spike_end + s * hf + ts, ts, v, ci, mi, t_end, spiking, spike_times_ms);
        fired = true;
        break;
      }
      const double v_mean = 0.5 * (v + u.v);
      ci = ca.relax(ci, v_mean, hf);
      mi = mt.relax(mi, v_mean, hf);
      v = u.v;
      ge *= se.decay;
      gi *= si.decay;
    }
    if (fired) continue;
    v_next_[i] = v;
    c_next_[i] = ci;
    m_next_[i] = mi;
  }
}

namespace {
// kFineSubsteps sub-steps of `count` gathered near-threshold cells, vectorised across the
// cells. A cell that crosses keeps its crossing sub-step's start and end (crossed = 1, sub =
// its index); the others end the step in v, c, m.
// The gate tables' decay is for one sub-step hf.
// Not inlined: inlined into near_threshold() the restrict pointers lose their meaning and the
// loop no longer vectorises.
[[gnu::noinline]] void pc_near_membrane(const PcReducedParams p, int count, int s, double hf,
                                        double de, double di, double* __restrict v,
                                        const double* __restrict c, const double* __restrict m,
                                        double* __restrict ge, double* __restrict gi,
                                        double* __restrict crossed, double* __restrict sub,
                                        double* __restrict v0, double* __restrict v1,
                                        double* __restrict v_inf, double* __restrict rate,
                                        double* __restrict c0, double* __restrict m0,
                                        double* __restrict v_sum) {
  for (int q = 0; q < count; ++q) {
    const PcUpdate u = pc_update(p, v[q], c[q], m[q], ge[q], gi[q], hf);
    const bool alive = crossed[q] == 0.0;
    const bool cross_now = alive & (u.v >= p.v_threshold_mV);  // & not &&: no branch
    v0[q] = cross_now ? v[q] : v0[q];
    v1[q] = cross_now ? u.v : v1[q];
    v_inf[q] = cross_now ? u.v_inf : v_inf[q];
    rate[q] = cross_now ? u.rate_per_ms : rate[q];
    c0[q] = cross_now ? c[q] : c0[q];
    m0[q] = cross_now ? m[q] : m0[q];
    sub[q] = cross_now ? s : sub[q];
    v_sum[q] = v[q] + u.v;  // the gates relax at the sub-step's mean voltage, v_sum / 2
    // A crossed cell's v, c, m are not read after the sub-steps (its crossing sub-step is kept
    // above), so they go on unconditionally.
    v[q] = u.v;
    crossed[q] = cross_now ? 1.0 : crossed[q];
    ge[q] *= de;
    gi[q] *= di;
  }
}

// kFineSubsteps sub-steps of `count` gathered near-threshold cells, vectorised across the
// cells: the membrane (above), then both gates from the paired tables (decay for one sub-step
// hf). A cell that crosses keeps its crossing sub-step's start and end (crossed = 1, sub = its
// index); the others end the step in v, c, m.
void pc_near_substeps(const PcReducedParams& p, const GatePairView gates, int count, double hf,
                      double de, double di, double* v, double* c, double* m, double* ge, double* gi,
                      double* crossed, double* sub, double* v0, double* v1, double* v_inf,
                      double* rate, double* c0, double* m0, double* v_sum, int substeps) {
  for (int q = 0; q < count; ++q) crossed[q] = 0.0;
  for (int s = 0; s < substeps; ++s) {
    pc_near_membrane(p, count, s, hf, de, di, v, c, m, ge, gi, crossed, sub, v0, v1, v_inf, rate,
                     c0, m0, v_sum);
    relax_gate_pair(gates, count, 0.5, v_sum, c, m, c, m);
  }
}
}  // namespace

void PcReducedLayer::near_threshold(double t_ms, std::vector<int>* spiking,
                                    std::vector<double>* spike_times_ms) {
  const int count = n_near_;
  if (count == 0) return;
  const PcReducedParams& p = params;
  const double t_end = t_ms + dt_ms, hf = dt_ms / kFineSubsteps;
  NearBatch& b = near_batch_;
  const double fe = nS_to_mS_cm2_ * ampa_fine_.average, fi = nS_to_mS_cm2_ * gaba_fine_.average;
  for (int q = 0; q < count; ++q) {
    const int i = near_[q];
    b.v[q] = v_mV[i];
    b.c[q] = c[i];
    b.m[q] = m[i];
    b.ge[q] = g_ampa_nS[i] * fe;
    b.gi[q] = g_gaba_nS[i] * fi;
  }
  // Padding lanes repeat the first cell (results unread), so that the batch is whole vectors and
  // the compiler's scalar remainder loop, slow for the handful of cells here, never runs.
  const int padded = padded_batch_size(count);
  for (int q = count; q < padded; ++q) {
    b.v[q] = b.v[0];
    b.c[q] = b.c[0];
    b.m[q] = b.m[0];
    b.ge[q] = b.ge[0];
    b.gi[q] = b.gi[0];
  }
  pc_near_substeps(p, gates_fine_.view(), padded, hf, ampa_fine_.decay, gaba_fine_.decay,
                   b.v.data(), b.c.data(), b.m.data(), b.ge.data(), b.gi.data(), b.crossed.data(),
                   b.sub.data(), b.v0.data(), b.v1.data(), b.v_inf.data(), b.rate.data(),
                   b.c0.data(), b.m0.data(), b.v_sum.data(), kFineSubsteps);
  for (int q = 0; q < count; ++q) {
    const int i = near_[q];
    if (b.crossed[q] == 0.0) {
      v_next_[i] = b.v[q];
      c_next_[i] = b.c[q];
      m_next_[i] = b.m[q];
      continue;
    }
    const double ts =
        threshold_crossing_time_ms(b.v0[q], b.v1[q], b.v_inf[q], b.rate[q], hf, p.v_threshold_mV);
    start_spike(i, t_ms + b.sub[q] * hf + ts, ts, b.v0[q], b.c0[q], b.m0[q], t_end, spiking,
                spike_times_ms);
  }
}

void PcReducedLayer::state_fields(StateFields* out) {
  out->fixed("v_mV", &v_mV);
  out->fixed("c", &c);
  out->fixed("m", &m);
  out->fixed("g_ampa_nS", &g_ampa_nS);
  out->fixed("g_gaba_nS", &g_gaba_nS);
  out->fixed("spike_start_ms", &spike_start_ms);
  out->fixed("c_at_spike", &c_at_spike);
  out->fixed("m_at_spike", &m_at_spike);
  out->fixed("dv_last_mV", &dv_last_);  // the last sub-step's voltage change (predictor)
}

}  // namespace vorbench
