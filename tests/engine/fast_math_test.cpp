// The engine's cheap closed forms and tables against the library's exp and the exact rate
// functions they replace in the neuron loops.
#include "engine/fast_math.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/gate_table.h"
#include "engine/neuron_vn.h"
#include "engine/pc_gates.h"

namespace vorbench {
namespace {

TEST(FastMath, ExpFastMatchesStdExp) {
  double worst = 0.0;
  for (double x = -700.0; x <= 700.0; x += 0.0137) {
    const double exact = std::exp(x);
    worst = std::max(worst, std::fabs(exp_fast(x) - exact) / exact);
  }
  std::printf("[ exp_fast ] max relative error %.3g on [-700, 700]\n", worst);
  EXPECT_LT(worst, 1e-14);
  EXPECT_EQ(exp_fast(0.0), 1.0);
}

TEST(FastMath, SinglePrecisionExpAndRelaxedFraction) {
  double worst_exp = 0.0, worst_fraction = 0.0;
  for (float x = -87.0f; x <= 87.0f; x += 0.00731f) {
    const double exact = std::exp(static_cast<double>(x));
    worst_exp = std::max(worst_exp, std::fabs(exp_fast_f(x) - exact) / exact);
  }
  // 1 - e^-x from tiny steps (where 1 - exp(-x) in float would cancel) to large ones.
  for (double x = 1e-9; x <= 80.0; x *= 1.001) {
    const float xf = static_cast<float>(x);
    const double exact = -std::expm1(-static_cast<double>(xf));
    worst_fraction = std::max(worst_fraction, std::fabs(one_minus_exp_neg_f(xf) - exact) / exact);
  }
  std::printf("[ exp_fast_f ] max relative error %.3g; one_minus_exp_neg_f %.3g\n", worst_exp,
              worst_fraction);
  EXPECT_LT(worst_exp, 3e-7);
  EXPECT_LT(worst_fraction, 3e-7);
  EXPECT_EQ(exp_fast_f(0.0f), 1.0f);
  EXPECT_EQ(one_minus_exp_neg_f(0.0f), 0.0f);
}

// Relative error of a tabulated quantity against its exact value, over the voltages the
// models visit, with an absolute floor for quantities that pass through zero.
template <class Table, class Exact>
double worst_error(Table&& table, Exact&& exact, double floor) {
  double worst = 0.0;
  for (double v = -100.0; v <= 40.0; v += 0.00731) {
    const double e = exact(v);
    worst = std::max(worst, std::fabs(table(v) - e) / std::max(std::fabs(e), floor));
  }
  return worst;
}

TEST(GateTable, MatchesTheTableTwoRatesItReplaces) {
  const double h_ms = 0.25;
  for (auto rates : {pc_ca_rates, pc_m_rates}) {
    const GateTable table(rates, h_ms);
    const GateTableView t = table.view();
    auto x0 = [&](double v) {
      const GateRates r = rates(v);
      return r.alpha / (r.alpha + r.beta);
    };
    auto rate = [&](double v) {
      const GateRates r = rates(v);
      return r.alpha + r.beta;
    };
    const double e_x0 = worst_error([&](double v) { return t.at(v).x0; }, x0, 1e-3);
    const double e_rate = worst_error([&](double v) { return t.at(v).rate_per_ms; }, rate, 1e-3);
    const double e_decay = worst_error([&](double v) { return t.at(v).decay; },
                                       [&](double v) { return std::exp(-h_ms * rate(v)); }, 1e-3);
    std::printf("[ gate table ] max relative error x0 %.2g, rate %.2g, decay %.2g\n", e_x0, e_rate,
                e_decay);
    EXPECT_LT(e_x0, 1e-5);
    EXPECT_LT(e_rate, 1e-5);
    EXPECT_LT(e_decay, 1e-5);
    // Relaxation over the table's step equals x0 + (x - x0) exp(-h rate) with exact rates.
    for (double v : {-90.0, -65.3, -40.1, 0.7, 30.0}) {
      const double exact = x0(v) + (0.3 - x0(v)) * std::exp(-h_ms * rate(v));
      EXPECT_NEAR(t.relax_fixed_step(0.3, v), exact, 1e-6) << "V " << v;
      EXPECT_NEAR(t.relax(0.3, v, h_ms), exact, 1e-6) << "V " << v;
    }
  }
}

TEST(VoltageTable, NmdaBlockMatchesEquationNine) {
  const VoltageTable table(nmda_block);
  const VoltageTableView t = table.view();
  auto exact = [](double v) { return 1.0 / (1.0 + std::exp(-0.062 * v) * 1.2 / 3.57); };
  const double e = worst_error([&](double v) { return t.at(v); }, exact, 1e-9);
  std::printf("[ NMDA block table ] max relative error %.2g\n", e);
  EXPECT_LT(e, 1e-6);
  // Clamped at the table's ends, not extrapolated.
  EXPECT_DOUBLE_EQ(t.at(-500.0), t.at(-130.0));
  EXPECT_DOUBLE_EQ(t.at(500.0), t.at(60.0));
}

}  // namespace
}  // namespace vorbench
