// The VN layer's vectorised step (whole-population passes, gathered slow cells, staged partial
// steps) against the same scheme written one cell at a time in plain scalar code: the results
// must agree bit for bit, cell by cell and step by step (the vector forms change no per-cell
// arithmetic). The parameters are drawn at run time so that no constant folding makes the two
// forms differ, and cover refractory periods shorter than a step (the remainder after a spike)
// and 1 to 4 fast sub-steps.
#include "engine/neuron_vn.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "engine/fast_math.h"
#include "engine/gate_table.h"
#include "engine/membrane.h"
#include "engine/rng.h"

namespace vorbench {
namespace {

// The scheme of docs/model.md (VN) and engine/neuron_vn.cpp, one cell at a time.
class ScalarVn {
 public:
  ScalarVn(const VnParams& p, int n, double dt, int substeps)
      : p_(p),
        dt_(dt),
        substeps_(substeps),
        v(n, p.e_leak_mV),
        ga(n, 0.0),
        gn(n, 0.0),
        gg(n, 0.0),
        refractory_until(n, -1e300),
        dv_(n, 0.0),
        table_(nmda_block) {}

  void step(double t_ms, std::vector<int>* spiking, std::vector<double>* times) {
    const VnParams& p = p_;
    const double h = dt_, hs = dt_ / substeps_, t_end = t_ms + h;
    const SynapseStep step_a(h, p.tau_ampa_ms), step_n(h, p.tau_nmda_ms), step_g(h, p.tau_gaba_ms);
    const SynapseStep sub_a(hs, p.tau_ampa_ms), sub_n(hs, p.tau_nmda_ms), sub_g(hs, p.tau_gaba_ms);
    const int k = VnLayer::kFineSubsteps;
    const SynapseStep fine_a(h / k, p.tau_ampa_ms), fine_n(h / k, p.tau_nmda_ms),
        fine_g(h / k, p.tau_gaba_ms);
    for (int i = 0; i < static_cast<int>(v.size()); ++i) {
      // Fast path: single-precision change added to the double voltage.
      double vs = v[i], dvs = dv_[i];
      double fa = sub_a.average, fn = sub_n.average, fg = sub_g.average;
      for (int s = 0; s < substeps_; ++s) {
        const float vf = static_cast<float>(vs);
        const float v_block = vf + 0.5f * static_cast<float>(dvs);
        const float block = 1.0f / (1.0f + exp_fast_f(-0.062f * v_block) * (1.2f / 3.57f));
        const float a = static_cast<float>(ga[i]) * static_cast<float>(fa);
        const float b = static_cast<float>(gn[i]) * static_cast<float>(fn) * block;
        const float g = static_cast<float>(gg[i]) * static_cast<float>(fg);
        const float g_total = static_cast<float>(p.g_leak_nS) + a + b + g;
        const float v_inf =
            (static_cast<float>(p.g_leak_nS * p.e_leak_mV) + a * static_cast<float>(p.e_ampa_mV) +
             b * static_cast<float>(p.e_nmda_mV) + g * static_cast<float>(p.e_gaba_mV)) /
            g_total;
        const float dv =
            (v_inf - vf) * one_minus_exp_neg_f(static_cast<float>(hs / p.c_pF) * g_total);
        dvs = dv;
        vs = vs + dv;
        fa *= sub_a.decay;
        fn *= sub_n.decay;
        fg *= sub_g.decay;
      }
      const double r = refractory_until[i];
      const bool refractory = r > t_ms;
      const bool may_cross =
          vs >= p.v_threshold_mV ||
          (std::max(v[i], vs) >= p.v_threshold_mV - VnLayer::kCrossingMarginMv && dvs < 0.0);
      if (r >= t_end) {  // held for the whole step
        v[i] = p.e_leak_mV;
        dv_[i] = 0.0;
      } else if (refractory || may_cross) {
        fine_cell(i, t_ms, t_end, hs, refractory, fine_a, fine_n, fine_g, spiking, times);
      } else {
        v[i] = vs;
        dv_[i] = dvs;
      }
      ga[i] *= step_a.decay;
      gn[i] *= step_n.decay;
      gg[i] *= step_g.decay;
    }
  }

  VnParams p_;
  double dt_;
  int substeps_;
  std::vector<double> v, ga, gn, gg, refractory_until;

 private:
  struct Update {
    double v, v_inf, rate;
  };
  Update update(double v0, double a, double n, double g, double block, double h) const {
    const double gn_eff = n * block;
    const double g_total = p_.g_leak_nS + a + gn_eff + g;
    const double drive =
        p_.g_leak_nS * p_.e_leak_mV + a * p_.e_ampa_mV + gn_eff * p_.e_nmda_mV + g * p_.e_gaba_mV;
    const double v_inf = drive / g_total;
    const double rate = g_total * (1.0 / p_.c_pF);
    return {v_inf + (v0 - v_inf) * exp_fast(-h * rate), v_inf, rate};
  }

  // The step again in kFineSubsteps sub-steps from the start of the step (or the end of the
  // refractory period), with the crossing solved for inside its sub-step.
  void fine_cell(int i, double t_ms, double t_end, double hs, bool refractory,
                 const SynapseStep& fine_a, const SynapseStep& fine_n, const SynapseStep& fine_g,
                 std::vector<int>* spiking, std::vector<double>* times) {
    const VnParams& p = p_;
    const VoltageTableView block = table_.view();
    const double segment_start = refractory ? refractory_until[i] : t_ms;
    const double skip = segment_start - t_ms;
    double a = ga[i], n = gn[i], g = gg[i];
    SynapseStep sa = fine_a, sn = fine_n, sg = fine_g;
    const double hf = (t_end - segment_start) / VnLayer::kFineSubsteps;
    if (refractory) {
      a *= exp_fast(-skip / p.tau_ampa_ms);
      n *= exp_fast(-skip / p.tau_nmda_ms);
      g *= exp_fast(-skip / p.tau_gaba_ms);
      sa = synapse_step_fast(hf, p.tau_ampa_ms);
      sn = synapse_step_fast(hf, p.tau_nmda_ms);
      sg = synapse_step_fast(hf, p.tau_gaba_ms);
    }
    double vf = refractory ? p.e_leak_mV : v[i];
    double slope = refractory ? 0.0 : dv_[i] * (hf / hs);
    for (int s = 0; s < VnLayer::kFineSubsteps; ++s) {
      const Update u = update(vf, a * sa.average, n * sn.average, g * sg.average,
                              block.at(vf + 0.5 * slope), hf);
      if (u.v >= p.v_threshold_mV) {
        const double t_spike =
            segment_start + s * hf +
            threshold_crossing_time_ms(vf, u.v, u.v_inf, u.rate, hf, p.v_threshold_mV);
        spiking->push_back(i);
        times->push_back(t_spike);
        refractory_until[i] = t_spike + p.t_refractory_ms;
        double v_reset = p.e_leak_mV;
        if (refractory_until[i] < t_end) {
          const double rest = t_end - refractory_until[i], skip2 = refractory_until[i] - t_ms;
          v_reset = update(p.e_leak_mV,
                           ga[i] * exp_fast(-skip2 / p.tau_ampa_ms) *
                               conductance_average_factor(rest, p.tau_ampa_ms),
                           gn[i] * exp_fast(-skip2 / p.tau_nmda_ms) *
                               conductance_average_factor(rest, p.tau_nmda_ms),
                           gg[i] * exp_fast(-skip2 / p.tau_gaba_ms) *
                               conductance_average_factor(rest, p.tau_gaba_ms),
                           block.at(p.e_leak_mV), rest)
                        .v;
        }
        v[i] = v_reset;
        dv_[i] = 0.0;
        return;
      }
      slope = u.v - vf;
      vf = u.v;
      a *= sa.decay;
      n *= sn.decay;
      g *= sg.decay;
    }
    v[i] = vf;
    dv_[i] = slope * (hs / hf);
  }

  std::vector<double> dv_;
  VoltageTable table_;
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same(const std::vector<double>& layer, const std::vector<double>& scalar,
                 const char* what, int step) {
  for (std::size_t i = 0; i < layer.size(); ++i)
    ASSERT_TRUE(same_bits(layer[i], scalar[i])) << what << " of cell " << i << " at step " << step
                                                << ": " << layer[i] << " vs " << scalar[i];
}

struct Case {
  double dt_ms;
  int substeps;
  double t_refractory_ms;
};

TEST(VnLayerVectorised, MatchesTheCellAtATimeSchemeBitForBit) {
  // 203 cells: whole vectors and a remainder; steps of 0.25 ms and others; a refractory
  // period shorter than a step exercises the reset-and-integrate remainder.
  const Case cases[] = {{0.25, 2, 1.0}, {0.25, 1, 1.0}, {0.25, 3, 0.6},
                        {0.1, 4, 0.05}, {0.5, 2, 0.3},  {0.25, 2, 0.1}};
  Rng rng(20261217);
  int total_spikes = 0, partial_steps = 0;
  for (const Case& c : cases) {
    VnParams p;
    // Drawn at run time (within the registered ranges): no constant folds into either form.
    p.c_pF = 1.5 + rng.uniform();
    p.g_leak_nS = 0.15 + 0.1 * rng.uniform();
    p.v_threshold_mV = -42.0 + 4.0 * rng.uniform();
    p.tau_nmda_ms = 12.0 + 4.0 * rng.uniform();
    p.t_refractory_ms = c.t_refractory_ms;
    const int cells = 203;
    VnLayer layer(p, cells, c.dt_ms);
    layer.set_substeps(c.substeps);
    ScalarVn scalar(p, cells, c.dt_ms, c.substeps);
    std::vector<int> li, si;
    std::vector<double> lt, st;
    const int steps = static_cast<int>(400.0 / c.dt_ms);
    for (int k = 0; k < steps; ++k) {
      // Poisson-like input: strong for a third of the cells (tens of Hz and more), weak for
      // the others (near threshold), GABA for all.
      for (int i = 0; i < cells; ++i) {
        const double pa = (i % 3 == 0 ? 0.6 : 0.25) * c.dt_ms / 0.25;
        const double a = rng.uniform() < pa ? 0.35 * (0.5 + rng.uniform()) : 0.0;
        const double n = rng.uniform() < 0.002 ? 5.0 * rng.uniform() : 0.0;
        const double g = rng.uniform() < 0.03 ? 1.5 * rng.uniform() : 0.0;
        layer.g_ampa_nS[i] += a;
        layer.g_nmda_nS[i] += n;
        layer.g_gaba_nS[i] += g;
        scalar.ga[i] += a;
        scalar.gn[i] += n;
        scalar.gg[i] += g;
      }
      const double t = k * c.dt_ms;
      for (int i = 0; i < cells; ++i)
        partial_steps +=
            layer.refractory_until_ms[i] > t && layer.refractory_until_ms[i] < t + c.dt_ms;
      li.clear();
      lt.clear();
      si.clear();
      st.clear();
      layer.step(t, &li, &lt);
      scalar.step(t, &si, &st);
      ASSERT_EQ(li, si) << "spiking cells at step " << k << " (dt " << c.dt_ms << ")";
      ASSERT_EQ(lt.size(), st.size());
      for (std::size_t q = 0; q < lt.size(); ++q)
        ASSERT_TRUE(same_bits(lt[q], st[q])) << "spike time at step " << k;
      total_spikes += static_cast<int>(li.size());
      expect_same(layer.v_mV, scalar.v, "V", k);
      expect_same(layer.g_ampa_nS, scalar.ga, "g_AMPA", k);
      expect_same(layer.g_nmda_nS, scalar.gn, "g_NMDA", k);
      expect_same(layer.g_gaba_nS, scalar.gg, "g_GABA", k);
      expect_same(layer.refractory_until_ms, scalar.refractory_until, "refractory end", k);
    }
  }
  // The comparison covered spikes and partial (refractory-ending) steps in numbers.
  EXPECT_GT(total_spikes, 5000);
  EXPECT_GT(partial_steps, 5000);
}

}  // namespace
}  // namespace vorbench
