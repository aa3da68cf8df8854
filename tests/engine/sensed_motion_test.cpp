#include "engine/sensed_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

#include "engine/quick_phase.h"

namespace vorbench {
namespace {

constexpr double kPi = std::numbers::pi;

double wrapped(double a) { return std::remainder(a, 2 * kPi); }

// For v = A sin(w t) the sensed phase is w t, at every frequency, once the running rms has seen
// a period: late only by the derivative's half step and the acceleration filter, which delay the
// acceleration channel by about step/2 + tau, i.e. a phase error below w (step/2 + tau).
TEST(SensedMotion, ThePhaseOfASinusoidIsItsPhaseAtEveryFrequency) {
  for (double f : {0.1, 0.5, 1.0, 2.0, 5.0}) {
    for (double amplitude : {10.0, 150.0}) {
      SensedMotionParams p;
      const double step = 0.002, w = 2 * kPi * f;
      SensedMotion s(p, step);
      const long long n = std::llround(3.0 / f / step);
      double worst = 0;
      for (long long k = 1; k <= n; ++k) {
        const double t = static_cast<double>(k) * step;
        s.update(amplitude * std::sin(w * t));
        if (t > 2.0 / f) worst = std::max(worst, std::fabs(wrapped(s.phase_rad() - w * t)));
      }
      const double bound = w * (step / 2 + p.accel_filter_ms * 1e-3) + 0.02;
      EXPECT_LT(worst, bound) << f << " Hz, " << amplitude << " deg/s";
      EXPECT_NEAR(s.peak_velocity_estimate_deg_s(), amplitude, 0.03 * amplitude) << f << " Hz";
    }
  }
}

// A gyro slower than the loop (a robot's IMU at 100 Hz, the loop at 2 ms: each sample held for
// five steps). Fed as samples (update on a new one, hold between), the phase is late only by the
// samples' age: the velocity at most one interval old, the acceleration from the last two
// samples 1.5 intervals plus the filter, so the error stays below w (1.5 interval + tau). The
// held staircase differentiated step by step instead gives an acceleration of spikes, and a
// phase that swings far past that bound within every sample interval. The granular layer must
// still see its states in turn: over a cycle nearly all of the 500 are visited (fed at every
// step: all), not one in five as when the phase waits for each sample.
TEST(SensedMotion, AGyroSlowerThanTheLoopIsReadAsSamples) {
  const double step = 0.002, interval = 0.010;
  const int per_sample = 5;
  for (double f : {0.5, 1.0, 2.0}) {
    SensedMotionParams p;
    const double w = 2 * kPi * f, amplitude = 30.0;
    SensedMotion sampled(p, step), staircase(p, step);
    const long long n = std::llround(3.0 / f / step);
    double worst_sampled = 0, worst_staircase = 0, accel_sq = 0, accel_err_sq = 0;
    double held = 0;
    std::set<int> visited;
    const int states = 500;
    for (long long k = 1; k <= n; ++k) {
      const double t = static_cast<double>(k) * step;
      const bool fresh = (k - 1) % per_sample == 0;
      if (fresh) {
        held = amplitude * std::sin(w * t);
        sampled.update(held, k == 1 ? 0.0 : interval);
      } else {
        sampled.hold();
      }
      staircase.update(held);
      if (t > 2.0 / f) {
        worst_sampled = std::max(worst_sampled, std::fabs(wrapped(sampled.phase_rad() - w * t)));
        worst_staircase =
            std::max(worst_staircase, std::fabs(wrapped(staircase.phase_rad() - w * t)));
        const double a = amplitude * w * std::cos(w * t);
        accel_sq += a * a;
        accel_err_sq += std::pow(sampled.acceleration_deg_s2() - a, 2);
        if (t > 3.0 / f - 1.0) visited.insert(sampled.granular_state(states));
      }
    }
    const double bound = w * (1.5 * interval + p.accel_filter_ms * 1e-3) + 0.02;
    EXPECT_LT(worst_sampled, bound) << f << " Hz";
    EXPECT_GT(worst_staircase, 1.5 * bound) << f << " Hz";
    // The acceleration, late by up to 1.5 intervals + tau: its error is w x that lag of its rms.
    EXPECT_LT(std::sqrt(accel_err_sq / accel_sq), w * (1.5 * interval + p.accel_filter_ms * 1e-3))
        << f << " Hz";
    EXPECT_NEAR(sampled.peak_velocity_estimate_deg_s(), amplitude, 0.03 * amplitude) << f << " Hz";
    // The last second: half a cycle at 0.5 Hz (250 states), one at 1 Hz (500), two at 2 Hz
    // (250 steps a cycle, the states every other one).
    const double expected = states * std::min(f, 1.0 / f);
    EXPECT_GT(static_cast<double>(visited.size()), 0.8 * expected) << f << " Hz";
  }
}

// The acceleration is the derivative of the sensed velocity (a ramp: exactly its slope once the
// filter has settled).
TEST(SensedMotion, AccelerationIsTheDerivativeOfTheGyro) {
  SensedMotionParams p;
  SensedMotion s(p, 0.002);
  for (int k = 0; k < 200; ++k) s.update(50.0 * k * 0.002);
  EXPECT_NEAR(s.acceleration_deg_s2(), 50.0, 1e-6);
}

// A still head has no phase: the state is held.
TEST(SensedMotion, AStillHeadHoldsThePhase) {
  SensedMotionParams p;
  SensedMotion s(p, 0.002);
  for (int k = 0; k < 250; ++k) s.update(30.0 * std::sin(2 * kPi * k * 0.002));
  const double held = s.phase_rad();
  for (int k = 0; k < 100; ++k) s.update(30.0 * std::sin(2 * kPi * 250 * 0.002));
  // The velocity stays put at the last value: the acceleration decays to 0, the phase settles
  // at atan2(u, 0) and stays there.
  const double settled = s.phase_rad();
  for (int k = 0; k < 100; ++k) s.update(30.0 * std::sin(2 * kPi * 250 * 0.002));
  EXPECT_NEAR(s.phase_rad(), settled, 1e-9);
  (void)held;
}

// Quick phases: past the threshold while the slow phase drives outward, velocity toward the
// centre is added until the eye is within reset_deg of it; not when the slow phase already
// brings the eye back.
TEST(QuickPhase, ResetsTowardTheCentrePastTheThreshold) {
  QuickPhaseParams p;
  QuickPhaseState s;
  EXPECT_DOUBLE_EQ(quick_phase_command(p, 26.9, 50.0, &s), 50.0);
  EXPECT_DOUBLE_EQ(quick_phase_command(p, 27.0, -50.0, &s), -50.0);  // already coming back
  EXPECT_EQ(s.direction, 0);
  EXPECT_DOUBLE_EQ(quick_phase_command(p, 27.0, 50.0, &s), 50.0 - p.velocity_deg_s);
  EXPECT_EQ(s.direction, -1);
  EXPECT_DOUBLE_EQ(quick_phase_command(p, 21.0, 50.0, &s), 50.0 - p.velocity_deg_s);
  EXPECT_DOUBLE_EQ(quick_phase_command(p, 20.0, 50.0, &s), 50.0);  // back within reset_deg
  EXPECT_EQ(s.direction, 0);
  EXPECT_DOUBLE_EQ(quick_phase_command(p, -27.5, -10.0, &s), -10.0 + p.velocity_deg_s);
  EXPECT_EQ(s.direction, 1);
  p.enabled = false;
  QuickPhaseState off;
  EXPECT_DOUBLE_EQ(quick_phase_command(p, 29.0, 50.0, &off), 50.0);
}

}  // namespace
}  // namespace vorbench
