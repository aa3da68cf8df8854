// The incremental PF-PC and MF-VN rules against a brute-force sum over stored spike times.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/rng.h"
#include "engine/stdp_mfvn.h"
#include "engine/stdp_pfpc.h"

namespace vorbench {
namespace {

TEST(PfPcKernel, PeaksOneHundredMillisecondsBeforeTheClimbingFibreSpike) {
  PfPcRuleParams p;
  p.kernel_peak_ms = 100.0;  // the paper's (the default is calibrated: engine/calibration.h)
  double best_ms = 0, best = -1;
  for (double d = 0; d <= 400; d += 0.01) {
    const double k = pfpc_kernel(p, d);
    if (k > best) best = k, best_ms = d;
  }
  EXPECT_NEAR(best_ms, 100.0, 0.01);
  EXPECT_NEAR(best, 1.0, 1e-12);
  EXPECT_EQ(pfpc_kernel(p, -5.0), 0.0);  // PF spikes after the CF do not count
  // The incremental trace of a single PF spike peaks there too.
  PfPcPlasticity rule(p, 1, 1, 4.0);
  rule.on_pf_spikes(0.0, {0}, false);
  double trace_best_ms = 0, trace_best = -1;
  for (double t = 0; t <= 400; t += 0.25) {
    const double tr = rule.trace(0, t);
    EXPECT_NEAR(tr, pfpc_kernel(p, t), 1e-12);
    if (tr > trace_best) trace_best = tr, trace_best_ms = t;
  }
  EXPECT_NEAR(trace_best_ms, 100.0, 0.25);
}

TEST(PfPcPlasticity, IncrementalUpdatesEqualBruteForceOverSpikeHistories) {
  const int n_pf = 40, n_pc = 6;
  PfPcRuleParams p;
  p.ltp_cf_window_s = 0.0;  // eq. (20) as published (the balanced LTP: below)
  Rng rng(7);
  // PF spikes on the 2 ms state grid, CF spikes on a 0.25 ms grid, over 3 s.
  std::vector<std::vector<double>> pf_times(n_pf), cf_times(n_pc);
  struct Event {
    double t;
    bool pf;
    int index;
  };
  std::vector<Event> events;
  for (double t = 0; t < 3000; t += 2.0)
    for (int j = 0; j < n_pf; ++j)
      if (rng.uniform() < 0.01) pf_times[j].push_back(t), events.push_back({t, true, j});
  for (double t = 0; t < 3000; t += 0.25)
    for (int i = 0; i < n_pc; ++i)
      if (rng.uniform() < 0.002) cf_times[i].push_back(t), events.push_back({t, false, i});
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
    return a.t < b.t || (a.t == b.t && a.pf && !b.pf);
  });
  PfPcPlasticity rule(p, n_pf, n_pc, 5.0);
  for (size_t k = 0; k < events.size();) {
    const double t = events[k].t;
    std::vector<int> pfs, cfs;
    for (; k < events.size() && events[k].t == t; ++k)
      (events[k].pf ? pfs : cfs).push_back(events[k].index);
    if (!pfs.empty()) rule.on_pf_spikes(t, pfs, true);
    rule.on_cf_spikes(t, cfs);
  }
  int compared = 0;
  for (int i = 0; i < n_pc; ++i) {
    for (int j = 0; j < n_pf; ++j) {
      double change = p.beta_nS * static_cast<double>(pf_times[j].size());
      for (double tc : cf_times[i])
        for (double ts : pf_times[j])
          if (ts <= tc) change += p.alpha_nS * pfpc_kernel(p, tc - ts);
      const double w = 5.0 + change;
      ASSERT_GT(w, 0.0);  // the test stays away from the clipping bounds
      ASSERT_LT(w, 10.0);
      EXPECT_LE(std::fabs((rule.weight(j, i) - 5.0) - change), 1e-9 * std::fabs(change) + 1e-15)
          << "PF " << j << " PC " << i;
      ++compared;
    }
  }
  EXPECT_EQ(compared, n_pf * n_pc);
}

TEST(PfPcPlasticity, WeightsAreClippedToTheirRange) {
  PfPcRuleParams p;
  PfPcPlasticity rule(p, 1, 1, 9.99);
  for (int k = 0; k < 10; ++k) rule.on_pf_spikes(2.0 * k, {0}, true);
  EXPECT_DOUBLE_EQ(rule.weight(0, 0), 10.0);
  for (int k = 0; k < 2000; ++k) rule.on_cf_spikes(20.0 + 100.0, {0});
  EXPECT_DOUBLE_EQ(rule.weight(0, 0), 0.0);
}

TEST(MfVnPlasticity, IncrementalUpdatesEqualBruteForceOverSpikeHistories) {
  const int n_mf = 12, n_vn = 5;
  MfVnRuleParams p;
  const double dt = 0.25;
  Rng rng(11);
  std::vector<std::vector<double>> mf_times(n_mf), pc_times(n_vn);
  MfVnPlasticity rule(p, n_mf, n_vn, 0.5);
  for (int step = 0; step < 8000; ++step) {
    const double t = step * dt;
    std::vector<int> mfs, pcs;
    for (int j = 0; j < n_mf; ++j)
      if (rng.uniform() < 0.01) mfs.push_back(j), mf_times[j].push_back(t);
    for (int i = 0; i < n_vn; ++i)
      if (rng.uniform() < 0.02) pcs.push_back(i), pc_times[i].push_back(t);
    rule.on_mf_spikes(mfs, true);
    rule.on_pc_spikes(pcs, true);
    rule.advance(dt);
  }
  for (int j = 0; j < n_mf; ++j) {
    for (int i = 0; i < n_vn; ++i) {
      double change = p.beta_nS * static_cast<double>(mf_times[j].size());
      // At a PC spike: past (and simultaneous) MF spikes; at an MF spike: strictly past PC spikes.
      for (double tp : pc_times[i])
        for (double tm : mf_times[j])
          if (tm <= tp) change += p.alpha_nS * mfvn_kernel(p, tp - tm);
      for (double tm : mf_times[j])
        for (double tp : pc_times[i])
          if (tp < tm) change += p.alpha_nS * mfvn_kernel(p, tm - tp);
      const double w = 0.5 + change;
      ASSERT_GT(w, 0.0);
      ASSERT_LT(w, 1.0);
      EXPECT_LE(std::fabs((rule.weight(j, i) - 0.5) - change), 1e-9 * std::fabs(change) + 1e-15)
          << "MF " << j << " VN " << i;
    }
  }
}

TEST(MfVnKernel, IsSymmetricAndMatchesEquation24) {
  MfVnRuleParams p;
  for (double d : {0.0, 1.0, 2.5, 5.0, 12.0}) {
    EXPECT_DOUBLE_EQ(mfvn_kernel(p, d), mfvn_kernel(p, -d));
    const double x = d / p.sigma_ms;
    EXPECT_NEAR(mfvn_kernel(p, d), std::exp(-x) * std::cos(x) * std::cos(x), 1e-15);
  }
}

// Where LTD balances LTP: a PF firing once per trial onto a PC whose CF fires at rate r drifts by
// beta - |alpha| K r per trial, K = integral of the kernel = tau F 10! / prod_{k=1..5}(1 + 4k^2)
// (the Laplace transform of sin^10 at 1). With the paper's amplitudes the weights stand still
// only at r = beta / (|alpha| K) = 11.07 Hz of climbing-fibre activity; below it they creep up.
// (This is why the paper's values cannot hold a learned state at CF rates of 1-2 Hz, and why
// beta and the kernel peak are calibrated: engine/calibration.h, README "Calibration".)
double kernel_integral_s(const PfPcRuleParams& p) {
  const double x_peak = std::atan(10.0);
  const double peak_factor = 1.0 / (std::exp(-x_peak) * std::pow(std::sin(x_peak), 10));
  double laplace_sin10 = 3628800.0;  // 10!
  for (int k = 1; k <= 5; ++k) laplace_sin10 /= 1.0 + 4.0 * k * k;
  return p.tau_ms() * 1e-3 * peak_factor * laplace_sin10;
}

double balance_hz(const PfPcRuleParams& p) {
  return p.beta_nS / (-p.alpha_nS * kernel_integral_s(p));
}

TEST(PfPcPlasticity, BalanceRateOfThePaperAndOfTheCalibratedDefaults) {
  PfPcRuleParams paper;
  paper.beta_nS = 0.0184;
  paper.kernel_peak_ms = 100.0;
  EXPECT_NEAR(balance_hz(paper), 11.07, 0.01);
  EXPECT_NEAR(balance_hz(PfPcRuleParams{}), 4.81, 0.01);  // engine/calibration.h
}

// The drift is checked at the paper's values and at the defaults.
class PfPcBalance : public ::testing::TestWithParam<bool> {};

TEST_P(PfPcBalance, WeightsStandStillAtTheAnalyticClimbingFibreRate) {
  PfPcRuleParams p;
  if (GetParam()) {
    p.beta_nS = 0.0184;
    p.kernel_peak_ms = 100.0;
  }
  p.w_max_nS = 1e6;         // no clipping: the drift is measured, not bounded
  p.ltp_cf_window_s = 0.0;  // eq. (20) as published (the balanced LTP: below)
  const double k_s = kernel_integral_s(p), r_hz = balance_hz(p);

  for (const double cf_hz : {0.5 * r_hz, r_hz, 2.0 * r_hz}) {
    PfPcPlasticity rule(p, 1, 1, 500.0);
    const int trials = 400;
    // The PF fires 200 ms into each 1 s trial; the CF fires regularly at a period that does not
    // divide 1 s, so that over the trials it samples every phase of the kernel.
    const double cf_period_ms = 1000.0 / cf_hz;
    double next_cf_ms = 0.37 * cf_period_ms;
    for (int trial = 0; trial < trials; ++trial) {
      const double pf_ms = 1000.0 * trial + 200.0;
      while (next_cf_ms < pf_ms) {
        rule.on_cf_spikes(next_cf_ms, {0});
        next_cf_ms += cf_period_ms;
      }
      rule.on_pf_spikes(pf_ms, {0}, true);
    }
    while (next_cf_ms < 1000.0 * trials) {
      rule.on_cf_spikes(next_cf_ms, {0});
      next_cf_ms += cf_period_ms;
    }
    const double drift_per_trial = (rule.weight(0, 0) - 500.0) / trials;
    const double expected = p.beta_nS + p.alpha_nS * k_s * cf_hz;
    EXPECT_NEAR(drift_per_trial, expected, 0.01 * p.beta_nS) << "CF at " << cf_hz << " Hz";
  }
}

INSTANTIATE_TEST_SUITE_P(PaperAndDefaults, PfPcBalance, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? "Paper" : "CalibratedDefaults";
                         });

// The rule's own kernel integral (the sum of its six modes) against the Laplace transform.
TEST(PfPcPlasticity, KernelIntegralAndBalanceRateOfTheRule) {
  for (const double peak_ms : {100.0, 125.0}) {
    PfPcRuleParams p;
    p.kernel_peak_ms = peak_ms;
    EXPECT_NEAR(p.kernel_integral_ms(), 1e3 * kernel_integral_s(p), 1e-9) << peak_ms;
    EXPECT_NEAR(p.balance_rate_hz(), balance_hz(p), 1e-9) << peak_ms;
  }
}

// Balanced LTP (plasticity.pfpc_ltp_cf_window_s): PFs and a CF firing as independent Poisson
// trains. Eq. (20)'s LTP drifts a weight by beta - |alpha| K r per PF spike (the analytic
// expectation above); with the window the LTP is min(beta, |alpha| K r_hat), r_hat the PC's
// running CF rate, so below the balance rate an uncorrelated PF does not drift at all and above
// it the rule is eq. (20)'s. The running rate converges to the CF's rate.
TEST(PfPcPlasticity, BalancedLtpCancelsTheDriftOfPoissonTrainsUncorrelatedWithTheClimbingFibre) {
  PfPcRuleParams eq20;
  eq20.ltp_cf_window_s = 0.0;
  eq20.w_max_nS = 1e6;  // no clipping
  PfPcRuleParams balanced = eq20;
  balanced.ltp_cf_window_s = 20.0;
  const double k_s = kernel_integral_s(eq20), r_balance = balance_hz(eq20);
  const int n_pf = 200;
  const double pf_hz = 1.0, burn_in_s = 200.0, measure_s = 3000.0, w0 = 500.0;
  for (const double cf_hz : {0.25 * r_balance, 0.6 * r_balance, 1.5 * r_balance}) {
    for (const bool use_balance : {false, true}) {
      PfPcPlasticity rule(use_balance ? balanced : eq20, n_pf, 1, w0);
      Rng rng(static_cast<std::uint64_t>(1000 * cf_hz) + use_balance);
      auto next = [&rng](double t_ms, double hz) {
        return t_ms - 1e3 * std::log(1.0 - rng.uniform()) / hz;
      };
      // The merged trains: the next PF spike of each fibre and the next CF spike.
      std::vector<double> next_pf(n_pf);
      for (double& t : next_pf) t = next(0.0, pf_hz);
      double next_cf = next(0.0, cf_hz);
      std::vector<double> w_start(n_pf, w0);
      long long pf_spikes = 0;
      const double end_ms = 1e3 * (burn_in_s + measure_s);
      bool measuring = false;
      for (;;) {
        const auto first = std::min_element(next_pf.begin(), next_pf.end());
        const double t = std::min(*first, next_cf);
        if (t >= end_ms) break;
        if (!measuring && t >= 1e3 * burn_in_s) {
          measuring = true;
          for (int j = 0; j < n_pf; ++j) w_start[j] = rule.weight(j, 0);
        }
        if (next_cf <= *first) {
          rule.on_cf_spikes(t, {0});
          next_cf = next(t, cf_hz);
        } else {
          const int j = static_cast<int>(first - next_pf.begin());
          rule.on_pf_spikes(t, {j}, true);
          if (measuring) ++pf_spikes;
          *first = next(t, pf_hz);
        }
      }
      double drift = 0;
      for (int j = 0; j < n_pf; ++j) drift += rule.weight(j, 0) - w_start[j];
      // PF spikes shortly before the end of the measurement have not met all their CF spikes:
      // a bias of under 0.2 % at these durations.
      const double per_spike = drift / static_cast<double>(pf_spikes);
      const double eq20_drift = eq20.beta_nS + eq20.alpha_nS * k_s * cf_hz;
      const double expected = use_balance && cf_hz < r_balance ? 0.0 : eq20_drift;
      EXPECT_NEAR(per_spike, expected, 0.03 * eq20.beta_nS)
          << "CF " << cf_hz << " Hz, balanced " << use_balance;
      if (use_balance) {
        EXPECT_NEAR(rule.cf_rate_hz(0), cf_hz, 4.0 * std::sqrt(cf_hz / 40.0));
      }
    }
  }
}

}  // namespace
}  // namespace vorbench
