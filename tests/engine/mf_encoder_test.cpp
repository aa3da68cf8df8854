// The mossy-fibre encoder against its own definition: rate r_max exp(-(h - v_j)^2 / (2 sigma^2))
// (checked by counting spikes), recruitment with amplitude, and the two kinds of spike train.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/mf_encoder.h"

namespace vorbench {
namespace {

constexpr double kDtMs = 0.25;

// Spike counts per fibre over `steps` steps at a constant head velocity; also the spike steps of
// one fibre.
std::vector<int> counts(MfEncoder* mf, double h, int steps, int watched = -1,
                        std::vector<int>* watched_steps = nullptr) {
  std::vector<int> n(mf->params.fibres, 0);
  std::vector<int> fired;
  for (int k = 0; k < steps; ++k) {
    fired.clear();
    mf->spikes(h, kDtMs, &fired);
    for (int j : fired) {
      ++n[j];
      if (j == watched && watched_steps) watched_steps->push_back(k);
    }
  }
  return n;
}

TEST(MfEncoder, RatesFollowTheGaussianTuningCurve) {
  MfParams p;
  const double seconds = 40.0, h = 37.0;
  MfEncoder mf(p, Rng(3));
  const auto n = counts(&mf, h, static_cast<int>(seconds * 1000 / kDtMs));
  for (int j = 0; j < p.fibres; ++j) {
    const double d = (h - mf.preferred_velocity_deg_s(j)) / p.band_sigma_deg_s;
    const double expected = p.peak_rate_hz * std::exp(-0.5 * d * d) * seconds;
    // Bernoulli counts: binomial spread, 5 standard deviations (plus one for rates near 0).
    EXPECT_NEAR(n[j], expected, 5.0 * std::sqrt(expected) + 1.0) << "fibre " << j;
  }
}

TEST(MfEncoder, LargerAmplitudesRecruitMoreFibres) {
  MfParams p;
  auto recruited = [&](double peak) {
    MfEncoder mf(p, Rng(5));
    std::vector<int> any(p.fibres, 0), fired;
    for (int k = 0; k < 4000; ++k) {  // one 1 Hz period
      fired.clear();
      mf.spikes(peak * std::sin(2 * M_PI * k * kDtMs * 1e-3), kDtMs, &fired);
      for (int j : fired) any[j] = 1;
    }
    int total = 0;
    for (int a : any) total += a;
    return total;
  };
  const int n30 = recruited(30), n90 = recruited(90), n150 = recruited(150);
  EXPECT_LT(n30, n90);
  EXPECT_LT(n90, n150);
}

TEST(MfEncoder, RegularTrainsKeepTheRateWithConstantIntervals) {
  MfParams p;
  p.regular = true;
  MfEncoder mf(p, Rng(7));
  const int fibre = 55;
  const double h = mf.preferred_velocity_deg_s(fibre) + 4.0;
  const double seconds = 10.0;
  std::vector<int> steps;
  const auto n = counts(&mf, h, static_cast<int>(seconds * 1000 / kDtMs), fibre, &steps);
  for (int j = 0; j < p.fibres; ++j) {
    const double expected = mf.rate_hz(j, h) * seconds;
    EXPECT_LE(std::abs(n[j] - expected), 1.0) << "fibre " << j;  // the integral, to one spike
  }
  // Intervals on the step grid differ by at most one step (rate x dt is not a whole fraction).
  ASSERT_GT(steps.size(), 100u);
  int lo = 1 << 30, hi = 0;
  for (size_t k = 1; k < steps.size(); ++k) {
    lo = std::min(lo, steps[k] - steps[k - 1]);
    hi = std::max(hi, steps[k] - steps[k - 1]);
  }
  EXPECT_LE(hi - lo, 1);
}

TEST(MfEncoder, SameSeedSameSpikesOtherSeedOther) {
  for (const bool regular : {false, true}) {
    MfParams p;
    p.regular = regular;
    MfEncoder a(p, Rng(11)), b(p, Rng(11)), c(p, Rng(12));
    std::vector<int> sa, sb, sc;
    for (int k = 0; k < 8000; ++k) {
      const double h = 90 * std::sin(2 * M_PI * k * kDtMs * 1e-3);
      a.spikes(h, kDtMs, &sa);
      b.spikes(h, kDtMs, &sb);
      c.spikes(h, kDtMs, &sc);
    }
    EXPECT_EQ(sa, sb) << (regular ? "regular" : "bernoulli");
    EXPECT_NE(sa, sc) << (regular ? "regular" : "bernoulli");
  }
}

}  // namespace
}  // namespace vorbench
