#include "engine/head_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "engine/vor_metrics.h"

namespace vorbench {
namespace {

constexpr double kPi = std::numbers::pi;

HeadMotion sum3() {
  return HeadMotion::sum_of_sines(Plane::kHorizontal,
                                  {{30, 0.5, 0}, {30, 1.1, 90}, {30, 2.3, -45}});
}

HeadMotion trapezoid() {
  // A velocity step to 40 deg/s, then ramps; the cycle's displacement is zero (+20, -20 deg).
  return HeadMotion::trapezoid(Plane::kHorizontal,
                               {{40, 0.0, 0.4}, {0, 0.2, 0.3}, {-40, 0.2, 0.3}, {0, 0.2, 0.3}});
}

HeadMotion noise(std::uint64_t seed = 3) {
  NoiseSpec n;
  n.low_hz = 0.2;
  n.high_hz = 2.0;
  n.rms_velocity_deg_s = 30;
  n.period_s = 20;
  n.seed = seed;
  return HeadMotion::band_noise(Plane::kHorizontal, n);
}

HeadMotion recorded() {
  std::vector<RecordedSample> s;
  for (int k = 0; k <= 300; ++k) {
    const double t = k * 0.01;
    s.push_back({t, 20 * std::sin(2 * kPi * 0.8 * t) + 5 * std::cos(2 * kPi * 2.1 * t)});
  }
  return HeadMotion::recorded(Plane::kVertical, s, "test");
}

// Position(t) - position(0) against a fine trapezoidal integration of the velocity.
void expect_position_is_the_integral(const HeadMotion& m, double duration_s, double tol_deg) {
  const double dt = 1e-5;
  double integral = 0, v_prev = m.velocity_deg_s(0);
  const double p0 = m.position_deg(0);
  const long n = std::lround(duration_s / dt);
  for (long k = 1; k <= n; ++k) {
    const double t = k * dt;
    const double v = m.velocity_deg_s(t);
    integral += 0.5 * (v + v_prev) * dt;
    v_prev = v;
    if (k % 1000 == 0) {
      ASSERT_NEAR(m.position_deg(t) - p0, integral, tol_deg) << "t " << t;
    }
  }
}

// Acceleration against a central difference of the velocity (away from velocity steps).
void expect_acceleration_is_the_derivative(const HeadMotion& m, double duration_s, double tol) {
  const double h = 1e-6;
  for (double t = 0.0123; t < duration_s; t += 0.0371) {
    const double d = (m.velocity_deg_s(t + h) - m.velocity_deg_s(t - h)) / (2 * h);
    if (std::fabs(d - m.acceleration_deg_s2(t)) > tol) {
      // A velocity step or a ramp's corner within h of t: the difference quotient is not the
      // derivative there.
      const double left = (m.velocity_deg_s(t) - m.velocity_deg_s(t - h)) / h;
      const double right = (m.velocity_deg_s(t + h) - m.velocity_deg_s(t)) / h;
      if (std::fabs(left - right) > tol) continue;
    }
    EXPECT_NEAR(m.acceleration_deg_s2(t), d, tol) << "t " << t;
  }
}

TEST(HeadMotion, SinusoidIsTodaysExpressionsBitForBit) {
  const HeadMotion m = HeadMotion::sinusoid(Plane::kHorizontal, 30.0, 1.0);
  for (double t : {0.0, 0.1, 0.25, 0.77, 3.002}) {
    EXPECT_EQ(m.velocity_deg_s(t), 30.0 * std::sin(2.0 * kPi * 1.0 * t));
    EXPECT_EQ(m.position_deg(t), -(30.0 / (2.0 * kPi * 1.0)) * std::cos(2.0 * kPi * 1.0 * t));
    const double w = 2.0 * kPi * 1.0;
    EXPECT_EQ(m.acceleration_deg_s2(t), 30.0 * w * std::cos(w * t));
  }
  EXPECT_EQ(m.period_s(), 1.0);
  EXPECT_EQ(m.trial_s(), 1.0);
  EXPECT_EQ(m.peak_abs_velocity_deg_s(), 30.0);
  EXPECT_EQ(m.component_frequencies_hz(), std::vector<double>{1.0});
  // At rest at an extreme at t = 0.
  EXPECT_EQ(m.velocity_deg_s(0.0), 0.0);
  const PositionExtent e = m.position_extent_deg(10.0);
  EXPECT_NEAR(e.min_deg, -30.0 / (2 * kPi), 1e-12);
  EXPECT_NEAR(e.max_deg, 30.0 / (2 * kPi), 1e-6);
}

TEST(HeadMotion, SinusoidPhaseShiftsTheVelocity) {
  const HeadMotion m = HeadMotion::sinusoid(Plane::kVertical, 20.0, 0.5, 90.0);
  EXPECT_NEAR(m.velocity_deg_s(0.0), 20.0, 1e-12);
  expect_position_is_the_integral(m, 4.0, 1e-6);
  expect_acceleration_is_the_derivative(m, 4.0, 1e-3);
}

TEST(HeadMotion, PositionIsTheIntegralOfVelocityForEveryKind) {
  expect_position_is_the_integral(sum3(), 10.0, 1e-6);
  // The numerical integral errs by up to |step| dt / 2 at each velocity step.
  expect_position_is_the_integral(trapezoid(), 7.0, 1e-3);
  expect_position_is_the_integral(noise(), 5.0, 1e-5);
  expect_position_is_the_integral(recorded(), 2.9, 1e-6);
}

TEST(HeadMotion, AccelerationIsTheDerivativeOfVelocityForEveryKind) {
  expect_acceleration_is_the_derivative(sum3(), 10.0, 1e-3);
  expect_acceleration_is_the_derivative(trapezoid(), 7.0, 1e-3);
  expect_acceleration_is_the_derivative(noise(), 5.0, 1e-3);
  expect_acceleration_is_the_derivative(recorded(), 2.9, 1e-3);
}

TEST(HeadMotion, PeriodDetection) {
  EXPECT_NEAR(sum3().period_s(), 10.0, 1e-9);  // base 0.1 Hz
  EXPECT_NEAR(HeadMotion::sum_of_sines(Plane::kHorizontal, {{1, 0.5}, {1, 1.5}}).period_s(), 2.0,
              1e-12);
  // 0.5 and 0.5 * sqrt(2): no common base >= 0.05 Hz.
  const HeadMotion irrational =
      HeadMotion::sum_of_sines(Plane::kHorizontal, {{1, 0.5}, {1, 0.5 * std::sqrt(2.0)}});
  EXPECT_EQ(irrational.period_s(), 0.0);
  EXPECT_THROW(irrational.trial_s(), std::invalid_argument);
  HeadMotion given = irrational;
  given.trial_s_given = 7.5;
  EXPECT_EQ(given.trial_s(), 7.5);
  // A base below 0.05 Hz does not count (0.5 and 0.53: base 0.01 Hz).
  EXPECT_EQ(HeadMotion::sum_of_sines(Plane::kHorizontal, {{1, 0.5}, {1, 0.53}}).period_s(), 0.0);
  EXPECT_NEAR(trapezoid().period_s(), 1.9, 1e-12);
  EXPECT_EQ(noise().period_s(), 20.0);
  EXPECT_EQ(recorded().period_s(), 0.0);
  EXPECT_THROW(recorded().trial_s(), std::invalid_argument);
  // The motion repeats after its period.
  for (double t : {0.3, 1.7, 4.2}) {
    EXPECT_NEAR(sum3().velocity_deg_s(t), sum3().velocity_deg_s(t + 10.0), 1e-9);
    EXPECT_NEAR(trapezoid().velocity_deg_s(t), trapezoid().velocity_deg_s(t + 1.9), 1e-9);
    EXPECT_NEAR(noise().velocity_deg_s(t), noise().velocity_deg_s(t + 20.0), 1e-9);
  }
}

TEST(HeadMotion, ComponentFrequenciesOnlyForSines) {
  EXPECT_EQ(sum3().component_frequencies_hz(), (std::vector<double>{0.5, 1.1, 2.3}));
  EXPECT_TRUE(trapezoid().component_frequencies_hz().empty());
  EXPECT_TRUE(noise().component_frequencies_hz().empty());
  EXPECT_TRUE(recorded().component_frequencies_hz().empty());
}

TEST(HeadMotion, NoiseRmsIsTheRequestedRms) {
  const HeadMotion m = noise();
  double sum_sq = 0;
  const int n = 200000;  // the whole period, 0.1 ms apart
  for (int k = 0; k < n; ++k) sum_sq += std::pow(m.velocity_deg_s(k * 20.0 / n), 2);
  EXPECT_NEAR(std::sqrt(sum_sq / n), 30.0, 1e-6);
}

TEST(HeadMotion, NoiseIsReproducibleFromItsSeed) {
  const HeadMotion a = noise(3), b = noise(3), c = noise(4);
  bool differs = false;
  for (double t = 0; t < 5; t += 0.01) {
    EXPECT_EQ(a.velocity_deg_s(t), b.velocity_deg_s(t));
    differs = differs || std::fabs(a.velocity_deg_s(t) - c.velocity_deg_s(t)) > 1e-6;
  }
  EXPECT_TRUE(differs);
}

TEST(HeadMotion, NoiseHasNoPowerOutsideItsBand) {
  const HeadMotion m = noise();
  // DFT over one period (20 s, 0.01-s samples): bins k / 20 s.
  const int n = 2000;
  std::vector<double> v(n);
  for (int j = 0; j < n; ++j) v[j] = m.velocity_deg_s(j * 0.01);
  double inside = 0, outside = 0;
  for (int k = 1; k < n / 2; ++k) {
    std::complex<double> x = 0;
    for (int j = 0; j < n; ++j) x += v[j] * std::polar(1.0, -2 * kPi * k * j / n);
    const double f = k / 20.0, power = std::norm(x);
    (f >= 0.2 - 1e-9 && f <= 2.0 + 1e-9 ? inside : outside) += power;
  }
  EXPECT_GT(inside, 0);
  EXPECT_LT(outside, 1e-12 * inside);
}

TEST(HeadMotion, PeakAndExtent) {
  const HeadMotion t = trapezoid();
  EXPECT_EQ(t.peak_abs_velocity_deg_s(), 40.0);
  const PositionExtent e = t.position_extent_deg(100.0);
  EXPECT_NEAR(e.min_deg, 0.0, 1e-9);
  EXPECT_NEAR(e.max_deg, 16 + 4, 1e-9);  // the step's hold, the ramp down
  // A cycle that does not come back drifts: the extent grows with the run.
  const HeadMotion drift = HeadMotion::trapezoid(Plane::kHorizontal, {{10, 0.0, 1.0}});
  EXPECT_NEAR(drift.position_extent_deg(3.0).max_deg, 30.0, 1e-9);
  EXPECT_NEAR(drift.position_extent_deg(30.0).max_deg, 300.0, 1e-9);
  const HeadMotion r = recorded();
  EXPECT_NEAR(r.peak_abs_velocity_deg_s(), 25.0, 1.0);
  EXPECT_GT(sum3().peak_abs_velocity_deg_s(), 60.0);
  EXPECT_LE(sum3().peak_abs_velocity_deg_s(), 90.0);
}

TEST(HeadMotion, RecordedInterpolatesAndRestsOutside) {
  const HeadMotion m =
      HeadMotion::recorded(Plane::kHorizontal, {{0.0, 0.0}, {1.0, 10.0}, {2.0, 10.0}});
  EXPECT_DOUBLE_EQ(m.velocity_deg_s(0.5), 5.0);
  EXPECT_DOUBLE_EQ(m.position_deg(1.0), 5.0);
  EXPECT_DOUBLE_EQ(m.position_deg(2.0), 15.0);
  EXPECT_EQ(m.velocity_deg_s(3.0), 0.0);
  EXPECT_DOUBLE_EQ(m.position_deg(3.0), 15.0);
  EXPECT_THROW(HeadMotion::recorded(Plane::kHorizontal, {{0.0, 0.0}, {0.0, 1.0}}),
               std::invalid_argument);
}

TEST(HeadMotion, DescribeSaysTheKind) {
  EXPECT_EQ(HeadMotion::sinusoid(Plane::kHorizontal, 30, 1).describe(),
            "horizontal sinusoid 30 deg/s at 1 Hz");
  EXPECT_NE(sum3().describe().find("sum of sines"), std::string::npos);
  EXPECT_NE(noise().describe().find("noise 0.2-2 Hz"), std::string::npos);
  EXPECT_NE(trapezoid().describe().find("trapezoid"), std::string::npos);
  EXPECT_NE(recorded().describe().find("recorded 301 samples"), std::string::npos);
}

TEST(VorMetrics, PerComponentGainAndPhaseAndSlipRatio) {
  // The eye counter-rotates with gain 0.5 at 0.5 Hz and 0.8 at 1.1 Hz (phase 180).
  const HeadMotion m = HeadMotion::sum_of_sines(Plane::kHorizontal, {{30, 0.5}, {30, 1.1}});
  TrialTrace tr;
  for (int k = 0; k < 5000; ++k) {
    const double t = k * 0.002;
    const double h = m.velocity_deg_s(t);
    const double e =
        -(0.5 * 30 * std::sin(2 * kPi * 0.5 * t) + 0.8 * 30 * std::sin(2 * kPi * 1.1 * t));
    tr.t_s.push_back(t);
    tr.head_vel_deg_s.push_back(h);
    tr.eye_vel_deg_s.push_back(e);
    tr.error_deg_s.push_back(h + e);
  }
  const VorMeasures v = measure_trial(tr, m.component_frequencies_hz());
  ASSERT_EQ(v.components.size(), 2u);
  EXPECT_NEAR(v.components[0].gain, 0.5, 1e-9);
  EXPECT_NEAR(v.components[1].gain, 0.8, 1e-9);
  EXPECT_NEAR(v.components[0].phase_deg, 180.0, 1e-6);
  EXPECT_NEAR(v.components[1].phase_deg, 180.0, 1e-6);
  EXPECT_EQ(v.gain, v.components[0].gain);
  // Slip = 0.5 * c1 + 0.2 * c2: rms ratio sqrt((0.25 + 0.04) / 2).
  EXPECT_NEAR(v.slip_ratio, std::sqrt((0.25 + 0.04) / 2), 1e-9);
  // Without sines: the zero-lag fit eye = b head.
  const VorMeasures b = measure_trial(tr, {});
  EXPECT_TRUE(b.components.empty());
  EXPECT_NEAR(b.gain, 0.65, 1e-6);
  EXPECT_EQ(b.phase_deg, 180.0);
}

}  // namespace
}  // namespace vorbench
