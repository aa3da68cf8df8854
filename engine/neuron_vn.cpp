#include "engine/neuron_vn.h"

#include <algorithm>
#include <cmath>

#include "common/param_registry.h"
#include "engine/compact.h"
#include "engine/fast_math.h"

namespace vorbench {
namespace {
// Rows of FineBatch::staged: segment start, three conductances, six synapse factors, hf, back.
constexpr int kPartialRows = 12;
}  // namespace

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
  for (auto* x :
       {&segment_start, &v,       &slope, &ga, &gn, &gg,    &fa,   &fn,   &fg, &da, &dn, &dg, &hf,
        &back,          &crossed, &sub,   &v0, &v1, &v_inf, &rate, &block})
    x->resize(padded_batch_size(n));
  partial.resize(padded_batch_size(n));
  partial_at.resize(n + kCompactSlack);
  staged.resize(static_cast<std::size_t>(kPartialRows) * padded_batch_size(n));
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

// What the sorting of the cells after the fast sub-steps needs (see vn_sort_cells).
struct VnClassify {
  double t_ms, t_end, v_th, v_near;  // v_near: the threshold less the crossing margin
  double e_leak, decay_a, decay_n, decay_g;
};

// Flag bits of a cell in a step.
constexpr int kSlowBit = 1;  // on the slow path (integrates part or all of the step finely)

// One fast-path sub-step of every cell (the loop that must vectorise: raw restrict pointers and
// the parameters by value): the NMDA block at the voltage extrapolated to the middle of the
// sub-step from the previous sub-step's change dv. The step's change is computed in single
// precision (16 cells per AVX-512 vector instead of 8, and the NMDA block computed rather than
// looked up: no per-cell gather) and added to the double voltage, so that rounding stays
// relative to the change (~1e-7 of it), far below the scheme's error; the cells near threshold
// are integrated again in double (vn_fine_substeps). One sub-step per pass: a pass of two
// sub-steps per cell doubles the dependency chain of an iteration and ran 1.2x slower.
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

// After the fast sub-steps, sorts the cells (one vectorised pass; fused into the last fast
// sub-step it ran slower): a cell is on the slow path (flag kSlowBit) if it is refractory for
// part of the step, or if its voltage may cross threshold in the step (it ends above
// threshold, or ends within the margin of it on the way down: a maximum inside the step;
// rising cells below threshold are done). A cell refractory for the whole step is held at E_L
// here and stays off the slow list. The conductances of the cells off the slow path decay over
// the step here; the slow path decays its own cells' after reading them.
[[gnu::noinline]] void vn_sort_cells(const VnClassify c, int n, const double* __restrict v0,
                                     const double* __restrict refractory_until,
                                     double* __restrict v1, double* __restrict dv_last,
                                     double* __restrict ga, double* __restrict gn,
                                     double* __restrict gg, int* __restrict flag) {
  for (int i = 0; i < n; ++i) {
    // Every operand loaded unconditionally and the conditions combined with bitwise operators
    // (no short-circuit): the loop vectorises.
    const double r = refractory_until[i], v_end = v1[i], dv_end = dv_last[i], ga_i = ga[i],
                 gn_i = gn[i], gg_i = gg[i];
    const bool held = r >= c.t_end;
    const bool refractory = r > c.t_ms;
    const double v_hi = v0[i] > v_end ? v0[i] : v_end;
    const bool may_cross = (v_end >= c.v_th) | ((v_hi >= c.v_near) & (dv_end < 0.0));
    const bool slow = (r < c.t_end) & (refractory | may_cross);  // not held
    flag[i] = slow;                                              // kSlowBit
    v1[i] = held ? c.e_leak : v_end;
    dv_last[i] = held ? 0.0 : dv_end;
    ga[i] = slow ? ga_i : ga_i * c.decay_a;
    gn[i] = slow ? gn_i : gn_i * c.decay_n;
    gg[i] = slow ? gg_i : gg_i * c.decay_g;
  }
}

// The whole-step constants of the slow path's gather.
struct FineConstants {
  double t_ms, e_leak, to_fine, from_fine, hf;  // to_fine = hf / hs, from_fine = hs / hf
  SynapseStep a, n, g;                          // per fine sub-step of the whole step
};

// Gathers `count` slow cells (structure of arrays, vectorised) for their fine sub-steps over the
// whole step from their start-of-step state (v_start, dv_start) or, refractory (partial = 1), at
// E_L, with the whole step's factors; the refractory ones take their own afterwards.
[[gnu::noinline]] void vn_gather(
    const FineConstants c, int count, const int* __restrict cells,
    const double* __restrict refractory_until, const double* __restrict v_start,
    const double* __restrict dv_start, const double* __restrict g_a, const double* __restrict g_n,
    const double* __restrict g_g, int* __restrict partial, double* __restrict segment_start,
    double* __restrict v, double* __restrict slope, double* __restrict ga, double* __restrict gn,
    double* __restrict gg, double* __restrict fa, double* __restrict fn, double* __restrict fg,
    double* __restrict da, double* __restrict dn, double* __restrict dg, double* __restrict hf,
    double* __restrict back) {
  for (int q = 0; q < count; ++q) {  // the loads first: conditional ones would not vectorise
    const int i = cells[q];
    segment_start[q] = refractory_until[i];
    v[q] = v_start[i];
    slope[q] = dv_start[i];
    ga[q] = g_a[i];
    gn[q] = g_n[i];
    gg[q] = g_g[i];
  }
  for (int q = 0; q < count; ++q) {
    const bool refractory = segment_start[q] > c.t_ms;
    partial[q] = refractory;
    segment_start[q] = refractory ? segment_start[q] : c.t_ms;
    v[q] = refractory ? c.e_leak : v[q];
    slope[q] = refractory ? 0.0 : slope[q] * c.to_fine;  // the previous step's
    fa[q] = c.a.average;
    fn[q] = c.n.average;
    fg[q] = c.g.average;
    da[q] = c.a.decay;
    dn[q] = c.n.decay;
    dg[q] = c.g.decay;
    hf[q] = c.hf;
    back[q] = c.from_fine;
  }
}

// The slow cells refractory for part of the step integrate [segment_start, t_end] from E_L:
// their conductances decayed over the skipped time, and the factors of their fine sub-step
// hf. Vectorised across the cells, each with the arithmetic of one cell alone.
struct PartialConstants {
  double t_ms, t_end, hs, tau_a, tau_n, tau_g;
};
[[gnu::noinline]] void vn_partial_factors(
    const PartialConstants c, int count, const double* __restrict segment_start,
    double* __restrict ga, double* __restrict gn, double* __restrict gg, double* __restrict fa,
    double* __restrict fn, double* __restrict fg, double* __restrict da, double* __restrict dn,
    double* __restrict dg, double* __restrict hf, double* __restrict back) {
  for (int q = 0; q < count; ++q) {
    const double skip = segment_start[q] - c.t_ms;
    const double h = (c.t_end - segment_start[q]) / VnLayer::kFineSubsteps;
    ga[q] *= exp_fast(-skip / c.tau_a);
    gn[q] *= exp_fast(-skip / c.tau_n);
    gg[q] *= exp_fast(-skip / c.tau_g);
    const SynapseStep sa = synapse_step_fast(h, c.tau_a);
    const SynapseStep sn = synapse_step_fast(h, c.tau_n);
    const SynapseStep sg = synapse_step_fast(h, c.tau_g);
    fa[q] = sa.average;
    fn[q] = sn.average;
    fg[q] = sg.average;
    da[q] = sa.decay;
    dn[q] = sn.decay;
    dg[q] = sg.decay;
    hf[q] = h;
    back[q] = c.hs / h;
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
  const double t_end = t_ms + h;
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
  const VnClassify classify{
      t_ms,        t_end,       p.v_threshold_mV, p.v_threshold_mV - kCrossingMarginMv,
      p.e_leak_mV, ampa_.decay, nmda_.decay,      gaba_.decay};
  vn_sort_cells(classify, n, v_mV.data(), refractory_until_ms.data(), v_next_mV_.data(),
                dv_next_mV_.data(), g_ampa_nS.data(), g_nmda_nS.data(), g_gaba_nS.data(),
                slow_flag_.data());
  // Slow path for the few cells that are refractory for part of the step, or whose voltage
  // comes within kCrossingMarginMv of threshold in this step: the step is integrated again
  // with kFineSubsteps sub-steps, and a crossing is solved for exactly inside its sub-step.
  // This is the "bi-fixed" idea of the authors' simulator (fine steps only near threshold).
  const int count = compact_flagged(n, slow_flag_.data(), kSlowBit, slow_.data());
  // Every cell takes the fast path's result; the slow cells overwrite it.
  v_mV.swap(v_next_mV_);
  dv_prev_mV_.swap(dv_next_mV_);
  if (count == 0) return;
  const VoltageTableView block = nmda_block_table_.view();
  // Gather the slow cells (structure of arrays) in whole vectors: the padding lanes repeat the
  // first cell (results unread). A cell integrates [segment_start, t_end] finely from its state
  // at segment_start: the whole step from its start-of-step state (swapped into v_next_mV_,
  // dv_next_mV_ above), or, refractory, from the end of its refractory period at E_L; the
  // latter are few and take their partial-step factors in a second pass over them alone.
  FineBatch& f = fine_;
  const int padded = padded_batch_size(count);
  int* __restrict cells = slow_.data();
  for (int q = count; q < padded; ++q) cells[q] = cells[0];
  const double hf_step = (t_end - t_ms) / kFineSubsteps;  // as a partial segment's, from t_ms
  const double to_fine = hf_step / hs, from_fine = hs / hf_step;
  vn_gather(FineConstants{t_ms, p.e_leak_mV, to_fine, from_fine, hf_step, ampa_fine_, nmda_fine_,
                          gaba_fine_},
            padded, cells, refractory_until_ms.data(), v_next_mV_.data(), dv_next_mV_.data(),
            g_ampa_nS.data(), g_nmda_nS.data(), g_gaba_nS.data(), f.partial.data(),
            f.segment_start.data(), f.v.data(), f.slope.data(), f.ga.data(), f.gn.data(),
            f.gg.data(), f.fa.data(), f.fn.data(), f.fg.data(), f.da.data(), f.dn.data(),
            f.dg.data(), f.hf.data(), f.back.data());
  const int partial_count = compact_flagged(count, f.partial.data(), 1, f.partial_at.data());
  if (partial_count > 0) {
    // Their segment's factors, vectorised across them: staged in rows of whole vectors
    // (padding lanes repeat the first), computed, and put back in place.
    const int stride = padded_batch_size(partial_count);
    double* row[kPartialRows];
    for (int k = 0; k < kPartialRows; ++k) row[k] = f.staged.data() + k * stride;
    for (int k = 0; k < stride; ++k) {
      const int q = f.partial_at[k < partial_count ? k : 0];
      row[0][k] = f.segment_start[q];
      row[1][k] = f.ga[q];
      row[2][k] = f.gn[q];
      row[3][k] = f.gg[q];
    }
    vn_partial_factors({t_ms, t_end, hs, p.tau_ampa_ms, p.tau_nmda_ms, p.tau_gaba_ms}, stride,
                       row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8],
                       row[9], row[10], row[11]);
    for (int k = 0; k < partial_count; ++k) {
      const int q = f.partial_at[k];
      f.ga[q] = row[1][k];
      f.gn[q] = row[2][k];
      f.gg[q] = row[3][k];
      f.fa[q] = row[4][k];
      f.fn[q] = row[5][k];
      f.fg[q] = row[6][k];
      f.da[q] = row[7][k];
      f.dn[q] = row[8][k];
      f.dg[q] = row[9][k];
      f.hf[q] = row[10][k];
      f.back[q] = row[11][k];
    }
  }
  vn_fine_substeps(p, block, padded, kFineSubsteps, f.v.data(), f.slope.data(), f.ga.data(),
                   f.gn.data(), f.gg.data(), f.fa.data(), f.fn.data(), f.fg.data(), f.da.data(),
                   f.dn.data(), f.dg.data(), f.hf.data(), f.crossed.data(), f.sub.data(),
                   f.v0.data(), f.v1.data(), f.v_inf.data(), f.rate.data(), f.block.data());
  // Every slow cell takes its fine result; the cells that crossed threshold overwrite it.
  for (int q = 0; q < count; ++q) {
    const int i = cells[q];
    v_mV[i] = f.v[q];
    dv_prev_mV_[i] = f.slope[q] * f.back[q];
    f.partial[q] = f.crossed[q] != 0.0;
  }
  const int crossed_count = compact_flagged(count, f.partial.data(), 1, f.partial_at.data());
  for (int k = 0; k < crossed_count; ++k) {
    const int q = f.partial_at[k], i = cells[q];
    const double hf = f.hf[q];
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
  // The slow cells' conductances decay over the step (the others' in the fast pass).
  for (int q = 0; q < count; ++q) {
    const int i = cells[q];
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
