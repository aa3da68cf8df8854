#include "engine/neuron_vn.h"

#include <algorithm>
#include <cmath>

#include "common/param_registry.h"
#include "engine/compact.h"
#include "engine/fast_math.h"

namespace vorbench {

void VnParams::validate(const std::string& p) const {
  check_registered_ranges(*this, p);
  // Eq. (3): the cell resets to E_L, so the threshold must lie above it to be reached again.
  require_above(p + "v_threshold_mV", v_threshold_mV, p + "e_leak_mV", e_leak_mV);
}

void VnParams::register_params(ParamRegistry& r, const std::string& p) {
  const char* kRef = "authors' simulator (EDLUT), docs/model.md";
  r.add(p + "c_pF", &c_pF,
        {1e-3, 1e4, "pF", "authors' simulator (EDLUT)", "VN membrane capacitance"});
  r.add(p + "g_leak_nS", &g_leak_nS,
        {1e-4, 1e3, "nS", "authors' simulator (EDLUT)", "VN leak conductance"});
  r.add(p + "e_leak_mV", &e_leak_mV,
        {-120, 0, "mV", "paper eq. (4)", "VN resting and reset potential E_L"});
  r.add(p + "v_threshold_mV", &v_threshold_mV, {-100, 0, "mV", kRef, "VN spike threshold"});
  r.add(p + "t_refractory_ms", &t_refractory_ms,
        {0.01, 100, "ms", kRef, "VN refractory period (held at E_L)"});
  r.add(p + "e_ampa_mV", &e_ampa_mV,
        {-50, 50, "mV", "paper eq. (4)", "VN AMPA reversal potential"});
  r.add(p + "e_nmda_mV", &e_nmda_mV,
        {-50, 50, "mV", "paper eq. (4)", "VN NMDA reversal potential"});
  r.add(p + "e_gaba_mV", &e_gaba_mV,
        {-120, -40, "mV", "paper eq. (4)", "VN GABA reversal potential"});
  r.add(p + "tau_ampa_ms", &tau_ampa_ms, {0.01, 1e12, "ms", kRef, "VN AMPA decay, eq. (5)"});
  r.add(p + "tau_nmda_ms", &tau_nmda_ms, {0.01, 1e12, "ms", kRef, "VN NMDA decay, eq. (6)"});
  r.add(p + "tau_gaba_ms", &tau_gaba_ms, {0.01, 1e12, "ms", kRef, "VN GABA decay, eq. (7)"});
}

VnLayer::VnLayer(const VnParams& p, int n, double dt)
    : params(p),
      dt_ms(dt),
      v_mV(n, p.e_leak_mV),
      g_ampa_nS(n, 0.0),
      g_nmda_nS(n, 0.0),
      g_gaba_nS(n, 0.0),
      refractory_until_ms(n, -1e300),
      ampa_(dt, p.tau_ampa_ms),
      nmda_(dt, p.tau_nmda_ms),
      gaba_(dt, p.tau_gaba_ms),
      v_next_mV_(n),
      dv_prev_mV_(n, 0.0),
      dv_next_mV_(n),
      slow_(n + kCompactSlack),
      slow_flag_(n) {
  fine_.resize(n);
  params.validate();
  require_positive("dt_ms", dt);
  nmda_block_table_ = VoltageTable(nmda_block);
  set_substeps(substeps_for(dt, kMaxSubstepMs));
  ampa_fine_ = SynapseStep(dt / kFineSubsteps, p.tau_ampa_ms);
  nmda_fine_ = SynapseStep(dt / kFineSubsteps, p.tau_nmda_ms);
  gaba_fine_ = SynapseStep(dt / kFineSubsteps, p.tau_gaba_ms);
}

void VnLayer::FineBatch::resize(int n) {
  cell.resize(n);
  for (auto* x :
       {&segment_start, &v,   &slope, &ga, &gn,    &gg,   &fa,   &fn, &fg, &da, &dn, &dg, &hf,
        &crossed,       &sub, &v0,    &v1, &v_inf, &rate, &block})
    x->resize(padded_batch_size(n));
}

void VnLayer::set_substeps(int count) {
  substeps = std::max(1, count);
  ampa_sub_ = SynapseStep(dt_ms / substeps, params.tau_ampa_ms);
  nmda_sub_ = SynapseStep(dt_ms / substeps, params.tau_nmda_ms);
  gaba_sub_ = SynapseStep(dt_ms / substeps, params.tau_gaba_ms);
}

namespace {
// Exponential-Euler membrane step with the conductances held at their averages over the step
// (see membrane.h) and the NMDA block at v_block. Also returns V_inf and the rate g_total / C so
// that a threshold crossing inside the step can be solved for exactly.
struct VnUpdate {
  double v, v_inf, rate_per_ms;
};
inline VnUpdate vn_update(const VnParams& p, double v, double ga, double gn, double gg,
                          double block, double h_ms) {
  const double gn_eff = gn * block;
  const double g_total = p.g_leak_nS + ga + gn_eff + gg;
  const double drive =
      p.g_leak_nS * p.e_leak_mV + ga * p.e_ampa_mV + gn_eff * p.e_nmda_mV + gg * p.e_gaba_mV;
  const double v_inf = drive / g_total;
  const double rate = g_total * (1.0 / p.c_pF);  // the inverse is loop-invariant: no division
  return {v_inf + (v - v_inf) * exp_fast(-h_ms * rate), v_inf, rate};
}

// Cells for the slow path: refractory, or whose voltage may cross threshold in this step (it ends
// above threshold, or ends within the margin of it on the way down: a maximum inside the step;
// rising cells below threshold are done). Branch-free compaction.
int vn_slow_cells(int n, double t_ms, double v_th, double margin,
                  const double* __restrict refractory_until, const double* __restrict v0,
                  const double* __restrict v1, const double* __restrict dv_last,
                  int* __restrict flag, int* __restrict slow) {
  for (int i = 0; i < n; ++i) {  // vectorised
    const bool refractory = refractory_until[i] > t_ms;
    const double v_hi = v0[i] > v1[i] ? v0[i] : v1[i];
    const bool may_cross = v1[i] >= v_th || (v_hi >= v_th - margin && dv_last[i] < 0.0);
    flag[i] = refractory | may_cross;
  }
  return compact_flagged(n, flag, 1, slow);
}

// One fast-path sub-step of every cell (the loop that must vectorise: raw restrict pointers and
// the parameters by value): the NMDA block at the voltage extrapolated to the middle of the
// sub-step from the previous sub-step's change dv. The step's change is computed in single
// precision (16 cells per AVX-512 vector instead of 8, and the NMDA block computed rather than
// looked up: no per-cell gather) and added to the double voltage, so that rounding stays
// relative to the change (~1e-7 of it), far below the scheme's error; the cells near threshold
// are integrated again in double (vn_fine_substeps).
// kFirst: the step's first sub-step, from v_start, dv_start into v_sub, dv_sub (no copies
// before it); otherwise v_sub, dv_sub in place.
template <bool kFirst>
void vn_fast_substep(const VnParams p, int n, double hs, double fa, double fn, double fg,
                     const double* __restrict v_start, const double* __restrict dv_start,
                     double* __restrict v_sub, double* __restrict dv_sub,
                     const double* __restrict ga, const double* __restrict gn,
                     const double* __restrict gg) {
  const float g_leak = static_cast<float>(p.g_leak_nS),
              leak_drive = static_cast<float>(p.g_leak_nS * p.e_leak_mV),
              e_ampa = static_cast<float>(p.e_ampa_mV), e_nmda = static_cast<float>(p.e_nmda_mV),
              e_gaba = static_cast<float>(p.e_gaba_mV), h_per_c = static_cast<float>(hs / p.c_pF),
              fa_f = static_cast<float>(fa), fn_f = static_cast<float>(fn),
              fg_f = static_cast<float>(fg);
  for (int i = 0; i < n; ++i) {
    const double v = kFirst ? v_start[i] : v_sub[i];
    const float vf = static_cast<float>(v);
    const float v_block = vf + 0.5f * static_cast<float>(kFirst ? dv_start[i] : dv_sub[i]);
    // Eq. (9), as nmda_block() in single precision.
    const float block = 1.0f / (1.0f + exp_fast_f(-0.062f * v_block) * (1.2f / 3.57f));
    const float a = static_cast<float>(ga[i]) * fa_f, b = static_cast<float>(gn[i]) * fn_f * block,
                g = static_cast<float>(gg[i]) * fg_f;
    const float g_total = g_leak + a + b + g;
    const float v_inf = (leak_drive + a * e_ampa + b * e_nmda + g * e_gaba) / g_total;
    const float dv = (v_inf - vf) * one_minus_exp_neg_f(h_per_c * g_total);
    dv_sub[i] = dv;
    v_sub[i] = v + dv;
  }
}

// kFineSubsteps sub-steps of `count` gathered slow cells, vectorised across the cells: each with
// its own sub-step length and synapse factors. A cell that crosses keeps its crossing sub-step's
// start and end (crossed = 1, sub = its index); its running state goes on unconditionally but is
// not read afterwards (a select would keep the table lookup from vectorising). Not inlined:
// inlined, the restrict pointers lose their meaning and the loop no longer vectorises.
[[gnu::noinline]] void vn_fine_substeps(
    const VnParams p, const VoltageTableView block, int count, int substeps, double* __restrict v,
    double* __restrict slope, double* __restrict ga, double* __restrict gn, double* __restrict gg,
    const double* __restrict fa, const double* __restrict fn, const double* __restrict fg,
    const double* __restrict da, const double* __restrict dn, const double* __restrict dg,
    const double* __restrict hf, double* __restrict crossed, double* __restrict sub,
    double* __restrict v0, double* __restrict v1, double* __restrict v_inf, double* __restrict rate,
    double* __restrict block_at) {
  for (int q = 0; q < count; ++q) crossed[q] = 0.0;
  for (int s = 0; s < substeps; ++s) {
    voltage_table_at_midpoint(block, count, v, slope, block_at);
    for (int q = 0; q < count; ++q) {
      const double vq = v[q];
      const VnUpdate u =
          vn_update(p, vq, ga[q] * fa[q], gn[q] * fn[q], gg[q] * fg[q], block_at[q], hf[q]);
      const bool cross_now = (crossed[q] == 0.0) & (u.v >= p.v_threshold_mV);
      v0[q] = cross_now ? vq : v0[q];
      v1[q] = cross_now ? u.v : v1[q];
      v_inf[q] = cross_now ? u.v_inf : v_inf[q];
      rate[q] = cross_now ? u.rate_per_ms : rate[q];
      sub[q] = cross_now ? s : sub[q];
      crossed[q] = cross_now ? 1.0 : crossed[q];
      slope[q] = u.v - vq;
      v[q] = u.v;
      ga[q] *= da[q];
      gn[q] *= dn[q];
      gg[q] *= dg[q];
    }
  }
}
}  // namespace

void VnLayer::step(double t_ms, std::vector<int>* spiking, std::vector<double>* spike_times_ms) {
  const int n = size();
  const VnParams& p = params;
  const double h = dt_ms, hs = dt_ms / substeps;
  // Fast path for every cell (vectorised): `substeps` exponential-Euler sub-steps, each with
  // the exact sub-step averages of the decaying conductances and the NMDA block at the voltage
  // extrapolated to the middle of the sub-step (predictor from the previous sub-step's slope).
  // Sub-steps outside, cells inside, so that the cell loop vectorises.
  double fa = ampa_sub_.average, fn = nmda_sub_.average, fg = gaba_sub_.average;
  for (int s = 0; s < substeps; ++s) {
    (s == 0 ? vn_fast_substep<true> : vn_fast_substep<false>)(p, n, hs, fa, fn, fg, v_mV.data(),
                                                              dv_prev_mV_.data(), v_next_mV_.data(),
                                                              dv_next_mV_.data(), g_ampa_nS.data(),
                                                              g_nmda_nS.data(), g_gaba_nS.data());
    fa *= ampa_sub_.decay;
    fn *= nmda_sub_.decay;
    fg *= gaba_sub_.decay;
  }
  // Slow path for the few cells that are refractory, or whose voltage comes within
  // kCrossingMarginMv of threshold in this step: the step is integrated again with
  // kFineSubsteps sub-steps, and a crossing is solved for exactly inside its sub-step. This is
  // the "bi-fixed" idea of the authors' simulator (fine steps only near threshold).
  const double t_end = t_ms + h;
  const VoltageTableView block = nmda_block_table_.view();
  const int slow_count = vn_slow_cells(n, t_ms, p.v_threshold_mV, kCrossingMarginMv,
                                       refractory_until_ms.data(), v_mV.data(), v_next_mV_.data(),
                                       dv_next_mV_.data(), slow_flag_.data(), slow_.data());
  // Every cell takes the fast path's result; the slow cells overwrite it.
  v_mV.swap(v_next_mV_);
  dv_prev_mV_.swap(dv_next_mV_);
  // Gather the cells that integrate part or all of the step.
  FineBatch& f = fine_;
  int count = 0;
  for (int q = 0; q < slow_count; ++q) {
    const int i = slow_[q];
    const bool refractory = refractory_until_ms[i] > t_ms;
    if (refractory_until_ms[i] >= t_end) {
      v_mV[i] = p.e_leak_mV;
      dv_prev_mV_[i] = 0.0;
      continue;
    }
    // Integrate [segment_start, t_end] finely from the state at segment_start.
    const double segment_start = refractory ? refractory_until_ms[i] : t_ms;
    const double skip = segment_start - t_ms;
    const bool whole_step = skip <= 0.0;
    double ga = g_ampa_nS[i], gn = g_nmda_nS[i], gg = g_gaba_nS[i];
    if (!whole_step) {
      ga *= exp_fast(-skip / p.tau_ampa_ms);
      gn *= exp_fast(-skip / p.tau_nmda_ms);
      gg *= exp_fast(-skip / p.tau_gaba_ms);
    }
    const double hf = (t_end - segment_start) / kFineSubsteps;
    const SynapseStep sa = whole_step ? ampa_fine_ : synapse_step_fast(hf, p.tau_ampa_ms);
    const SynapseStep sn = whole_step ? nmda_fine_ : synapse_step_fast(hf, p.tau_nmda_ms);
    const SynapseStep sg = whole_step ? gaba_fine_ : synapse_step_fast(hf, p.tau_gaba_ms);
    f.cell[count] = i;
    f.segment_start[count] = segment_start;
    f.v[count] = refractory ? p.e_leak_mV : v_next_mV_[i];  // start-of-step V (swapped above)
    f.slope[count] = refractory ? 0.0 : dv_next_mV_[i] * (hf / hs);  // the previous step's
    f.ga[count] = ga;
    f.gn[count] = gn;
    f.gg[count] = gg;
    f.fa[count] = sa.average;
    f.fn[count] = sn.average;
    f.fg[count] = sg.average;
    f.da[count] = sa.decay;
    f.dn[count] = sn.decay;
    f.dg[count] = sg.decay;
    f.hf[count] = hf;
    ++count;
  }
  // Padding lanes repeat the first cell (results unread): whole vectors, no scalar remainder.
  const int padded = padded_batch_size(count);
  for (int q = count; q < padded; ++q) {
    for (auto* x :
         {&f.v, &f.slope, &f.ga, &f.gn, &f.gg, &f.fa, &f.fn, &f.fg, &f.da, &f.dn, &f.dg, &f.hf})
      (*x)[q] = (*x)[0];
  }
  vn_fine_substeps(p, block, padded, kFineSubsteps, f.v.data(), f.slope.data(), f.ga.data(),
                   f.gn.data(), f.gg.data(), f.fa.data(), f.fn.data(), f.fg.data(), f.da.data(),
                   f.dn.data(), f.dg.data(), f.hf.data(), f.crossed.data(), f.sub.data(),
                   f.v0.data(), f.v1.data(), f.v_inf.data(), f.rate.data(), f.block.data());
  for (int q = 0; q < count; ++q) {
    const int i = f.cell[q];
    const double hf = f.hf[q];
    if (f.crossed[q] == 0.0) {
      v_mV[i] = f.v[q];
      dv_prev_mV_[i] = f.slope[q] * (hs / hf);
      continue;
    }
    const double t_spike =
        f.segment_start[q] + f.sub[q] * hf +
        threshold_crossing_time_ms(f.v0[q], f.v1[q], f.v_inf[q], f.rate[q], hf, p.v_threshold_mV);
    spiking->push_back(i);
    spike_times_ms->push_back(t_spike);
    refractory_until_ms[i] = t_spike + p.t_refractory_ms;
    // A spike inside the step: reset; if the refractory period ends before t_end (only for
    // refractory periods shorter than a step) the remainder is integrated from the reset.
    double v = p.e_leak_mV;
    if (refractory_until_ms[i] < t_end) {
      const double rest = t_end - refractory_until_ms[i], skip2 = refractory_until_ms[i] - t_ms;
      v = vn_update(p, p.e_leak_mV,
                    g_ampa_nS[i] * exp_fast(-skip2 / p.tau_ampa_ms) *
                        conductance_average_factor(rest, p.tau_ampa_ms),
                    g_nmda_nS[i] * exp_fast(-skip2 / p.tau_nmda_ms) *
                        conductance_average_factor(rest, p.tau_nmda_ms),
                    g_gaba_nS[i] * exp_fast(-skip2 / p.tau_gaba_ms) *
                        conductance_average_factor(rest, p.tau_gaba_ms),
                    block.at(p.e_leak_mV), rest)
              .v;
    }
    v_mV[i] = v;
    dv_prev_mV_[i] = 0.0;
  }
  for (int i = 0; i < n; ++i) {
    g_ampa_nS[i] *= ampa_.decay;
    g_nmda_nS[i] *= nmda_.decay;
    g_gaba_nS[i] *= gaba_.decay;
  }
}

void VnLayer::state_fields(StateFields* out) {
  out->fixed("v_mV", &v_mV);
  out->fixed("g_ampa_nS", &g_ampa_nS);
  out->fixed("g_nmda_nS", &g_nmda_nS);
  out->fixed("g_gaba_nS", &g_gaba_nS);
  out->fixed("refractory_until_ms", &refractory_until_ms);
  // The voltage-change predictors: this step's and the previous one's (the fine path reads it).
  out->fixed("dv_prev_mV", &dv_prev_mV_);
  out->fixed("dv_next_mV", &dv_next_mV_);
}

}  // namespace vorbench
