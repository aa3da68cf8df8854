// A realtime run on the wall clock (the production SteadyClock) under injected work: a smoke test
// that the run completes and its supervisor log is consistent. It asserts nothing about timing,
// which depends on the machine's load: the supervisor's logic is tested on a simulated clock
// (rt_supervisor_test.cpp), and the wall-clock figure is `vorbench bench --realtime`.
#include <gtest/gtest.h>

#include <chrono>

#include "engine/kinematic_backend.h"
#include "engine/vor_loop.h"

namespace vorbench {
namespace {

TEST(RtSupervisor, ARealtimeRunOnTheWallClockCompletesWithAConsistentLog) {
  ExperimentConfig config;
  config.loop.paper_inputs =
      true;  // the supervisor as the paper runs it (sensed: rt_supervisor_test)
  config.network.cells_per_group = 25;
  KinematicBackend head;
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 150.0, 1.0), head, 1, true, 2);
  loop.network().injected_load = {0.0, 200.0, 100.0, 0.0};
  double trial_s = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int n = 0; n < 2; ++n) {
    const TrialSummary s = loop.run_trial(nullptr);
    EXPECT_EQ(s.trial, n + 1);
    trial_s += s.wall_s;
  }
  // RT paces the robot: two one-second trials take at least two seconds (a load only adds).
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  EXPECT_EQ(loop.trials_done(), 2);
  const SupervisorLog& log = loop.supervisor_log();
  EXPECT_GT(log.steps, 0);
  EXPECT_LE(log.steps_within_bounds, log.steps);
  double logged = 0, pct = 0;
  for (double s : log.seconds_at_level) {
    EXPECT_GE(s, 0.0);
    logged += s;
  }
  for (double p : log.percent_at_level()) pct += p;
  EXPECT_NEAR(pct, 100.0, 1e-9);
  EXPECT_GT(logged, 0.0);
  EXPECT_LE(logged, trial_s + 1e-9);
  ASSERT_FALSE(log.samples.empty());
  const SupervisorParams& sp = config.supervisor;
  for (std::size_t i = 0; i < log.samples.size(); ++i) {
    const auto& s = log.samples[i];
    // The level is the one Table III gives the sample's gap (0 also when one more step would end
    // past rtgap).
    const int level =
        s.gap_ms + config.loop.step_ms > sp.rtgap_ms ? 0 : contingency_level(sp, s.gap_ms);
    EXPECT_EQ(s.level, level) << "sample " << i;
    EXPECT_GE(s.speed, 0.0);
    if (i > 0) {
      EXPECT_GE(s.wall_s - log.samples[i - 1].wall_s, 0.01 - 1e-12) << "sample " << i;
    }
  }
}

}  // namespace
}  // namespace vorbench
