// The RT supervisor's logic on a simulated clock (engine/loop_clock.h): each network step costs a
// chosen simulated time (a load profile), halts advance the clock by their sleep, and nothing
// reads the wall clock, so these tests do not depend on the machine's load. The wall-clock figure
// is `vorbench bench --realtime` (docs/benchmarks.md).
#include "engine/rt_supervisor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "engine/kinematic_backend.h"
#include "engine/loop_clock.h"
#include "engine/vor_loop.h"

namespace vorbench {
namespace {

constexpr double kStepS = 0.002;  // loop.step_ms
constexpr double kRtGapMs = 85.0;
constexpr double kStartS = 100.0;  // the simulated clock's origin (RT = 0 there)
// Table III with the defaults rt1 0.70, rt2 0.90, rt3 0.95: the gap (ms) below which each level
// begins, written out here independently of contingency_level().
constexpr double kLevel2Below = 85.0 * 0.30;  // 25.5
constexpr double kLevel3Below = 85.0 * 0.10;  // 8.5
constexpr double kLevel4Below = 85.0 * 0.05;  // 4.25

int expected_level(double gap_ms) {
  if (gap_ms >= kRtGapMs) return 0;
  if (gap_ms >= kLevel2Below) return 1;
  if (gap_ms >= kLevel3Below) return 2;
  if (gap_ms >= kLevel4Below) return 3;
  return 4;
}

// The level a step ran at, read back from the switches the network had on (level 0 never steps).
int level_of(const NetworkSwitches& s) {
  if (s.learning) return s.propagation && s.generation ? 1 : -1;
  if (s.propagation) return s.generation ? 2 : -1;
  return s.generation ? 3 : 4;
}

using StepCost = std::function<double(long long step, const NetworkSwitches&)>;

struct StepRecord {
  long long step;
  double gap_ms;  // ST_net - RT when the step began
  double cost_s;
  int level;  // from the switches the network ran the step with
  bool weights_unchanged;
  int new_input_spikes;  // MF and GC spikes the step added to the first trial's raster (-1: none)
};

struct SimulatedRun {
  SupervisorLog log;
  std::vector<StepRecord> steps;
  std::vector<TrialSummary> trials;
  double elapsed_s = 0;  // simulated time from the first trial's start to the last's end
};

SimulatedRun simulated_run(const StepCost& cost, bool supervisor_on = true, int trials = 3,
                           bool paper_inputs = true) {
  ExperimentConfig config;
  // The paper's inputs: the MF pattern needs no sensed data, so the network may run ahead of the
  // robot by up to rtgap, which is what most tests here measure (sensed inputs: the last test).
  config.loop.paper_inputs = paper_inputs;
  config.supervisor.enabled = supervisor_on;
  config.network.cells_per_group = 25;  // small: the network's real cost does not matter here
  KinematicBackend head;
  ManualClock clock(kStartS);
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 150.0, 1.0), head, 1, true, trials,
               &clock);
  SimulatedRun run;
  double last_pfpc = loop.network().pfpc().mean_weight();
  double last_mfvn = loop.network().mfvn().mean_weight();
  std::size_t last_raster = 0;
  clock.on_step = [&](long long k, const NetworkSwitches& s) {
    StepRecord r;
    r.step = k;
    r.gap_ms = (static_cast<double>(k) * kStepS - (clock.now_s() - kStartS)) * 1e3;
    r.cost_s = cost(k, s);
    r.level = level_of(s);
    const double pfpc = loop.network().pfpc().mean_weight();
    const double mfvn = loop.network().mfvn().mean_weight();
    r.weights_unchanged = pfpc == last_pfpc && mfvn == last_mfvn;
    last_pfpc = pfpc;
    last_mfvn = mfvn;
    r.new_input_spikes = -1;
    if (k < static_cast<long long>(loop.steps_per_trial())) {
      const auto& raster = loop.raster_first();
      r.new_input_spikes = static_cast<int>(std::count_if(
          raster.begin() + static_cast<long>(last_raster), raster.end(), [](const SpikeEvent& e) {
            return e.population == Population::kMf || e.population == Population::kGc;
          }));
      last_raster = raster.size();
    }
    run.steps.push_back(r);
  };
  clock.step_cost_s = [&](long long k, const NetworkSwitches& s) { return cost(k, s); };
  for (int n = 0; n < trials; ++n) run.trials.push_back(loop.run_trial(nullptr));
  run.log = loop.supervisor_log();
  run.elapsed_s = clock.now_s() - kStartS;
  return run;
}

bool within_bounds(const StepRecord& r) {
  return r.gap_ms >= 0 && r.gap_ms + kStepS * 1e3 <= kRtGapMs;
}

// This file's Table III (expected_level, level_of) against the engine's, at each threshold.
TEST(RtSupervisor, TheTestsTableThreeIsTheEngines) {
  const SupervisorParams p;
  for (double gap : {-10.0, 0.0, 4.24, 4.26, 8.49, 8.51, 25.49, 25.51, 84.99, 85.0, 100.0})
    EXPECT_EQ(contingency_level(p, gap), expected_level(gap)) << "gap " << gap;
  NetworkSwitches s;
  for (int level = 1; level <= 4; ++level) {
    apply_contingency_level(level, &s);
    EXPECT_EQ(level_of(s), level);
  }
}

// (a) A network faster than real time (0.65 ms per 2 ms step): from gap 0 it climbs through the
// levels by h - c = 1.35 ms per step, as computed here in closed form until it first halts, then
// stays within [0, rtgap], mostly halted (level 0) or at level 1.
TEST(RtSupervisor, AFastNetworkStaysWithinTheBoundsAndHaltsWhenAhead) {
  const double c = 0.65e-3;
  const SimulatedRun run = simulated_run([c](long long, const NetworkSwitches&) { return c; });
  ASSERT_GT(run.steps.size(), 100u);
  // Until the first halt step k begins at k c, at gap k (h - c): the first step that would end
  // past rtgap is the first k with k (h - c) + h > rtgap.
  long long first_halt = 0;
  while (static_cast<double>(first_halt) * (kStepS - c) * 1e3 + kStepS * 1e3 <= kRtGapMs)
    ++first_halt;
  EXPECT_EQ(first_halt, 62);
  for (long long k = 0; k < first_halt; ++k) {
    const StepRecord& r = run.steps[static_cast<std::size_t>(k)];
    ASSERT_EQ(r.step, k);
    const double gap_ms = static_cast<double>(k) * (kStepS - c) * 1e3;
    EXPECT_NEAR(r.gap_ms, gap_ms, 1e-9) << "step " << k;
    EXPECT_EQ(r.level, expected_level(gap_ms)) << "step " << k;
  }
  // Levels 4 (gap 0-4.05 ms), 3 (5.4-8.1), 2 (9.45-24.3) then 1.
  EXPECT_EQ(run.steps[3].level, 4);
  EXPECT_EQ(run.steps[4].level, 3);
  EXPECT_EQ(run.steps[6].level, 3);
  EXPECT_EQ(run.steps[7].level, 2);
  EXPECT_EQ(run.steps[18].level, 2);
  EXPECT_EQ(run.steps[19].level, 1);
  // The first halt waits whole 200 us sleeps until one more step ends within rtgap.
  const double gap_at_halt = static_cast<double>(first_halt) * (kStepS - c) * 1e3;
  const int sleeps = static_cast<int>(std::ceil((gap_at_halt + kStepS * 1e3 - kRtGapMs) / 0.2));
  EXPECT_NEAR(run.steps[static_cast<std::size_t>(first_halt)].gap_ms, gap_at_halt - 0.2 * sleeps,
              1e-9);
  for (const StepRecord& r : run.steps) {
    EXPECT_TRUE(within_bounds(r)) << "step " << r.step << " gap " << r.gap_ms;
    if (r.step >= first_halt) {
      EXPECT_EQ(r.level, 1) << "step " << r.step;
    }
  }
  EXPECT_EQ(run.log.steps_within_bounds, run.log.steps);
  const auto pct = run.log.percent_at_level();
  EXPECT_GT(pct[0] + pct[1], 98.0);
  EXPECT_GT(pct[0], 50.0);  // the network computes 0.65 of each 2 ms and waits the rest
}

// A load profile: 0.65 ms per step, 3 ms (slower than real time, whatever the level) for the
// steps [200, 300) of the first trial, then 0.65 ms again.
double burst_cost(long long k, const NetworkSwitches&) {
  return k >= 200 && k < 300 ? 3e-3 : 0.65e-3;
}

// (b) The burst: the gap falls by c - h = 1 ms per step, the supervisor escalates 1 -> 2 -> 3 ->
// 4 as it crosses Table III's thresholds, and returns to 1 (and halts) once the burst is over.
TEST(RtSupervisor, ALoadBurstEscalatesTheLevelsAndTheGapRecovers) {
  const SimulatedRun run = simulated_run(burst_cost);
  const StepRecord& first = run.steps[200];
  ASSERT_EQ(first.step, 200);
  EXPECT_EQ(first.level, 1);
  EXPECT_GT(first.gap_ms, kRtGapMs - 3.0);  // it was halting just before
  int previous_level = 1;
  std::vector<int> order;
  for (long long k = 200; k < 300; ++k) {
    const StepRecord& r = run.steps[static_cast<std::size_t>(k)];
    ASSERT_EQ(r.step, k);
    // No halts while the gap falls: the closed form holds over the burst.
    EXPECT_NEAR(r.gap_ms, first.gap_ms - static_cast<double>(k - 200) * 1.0, 1e-9);
    EXPECT_EQ(r.level, expected_level(r.gap_ms)) << "step " << k;
    EXPECT_GE(r.level, previous_level) << "step " << k;
    if (r.level != previous_level) order.push_back(r.level);
    previous_level = r.level;
  }
  EXPECT_EQ(order, (std::vector<int>{2, 3, 4}));
  // After the burst the gap climbs by 1.35 ms per step, down the levels, back within bounds.
  previous_level = 4;
  order.clear();
  long long recovered = -1;
  for (std::size_t i = 300; i < run.steps.size(); ++i) {
    const StepRecord& r = run.steps[i];
    EXPECT_EQ(r.level, expected_level(r.gap_ms)) << "step " << r.step;
    EXPECT_LE(r.level, previous_level) << "step " << r.step;
    if (r.level != previous_level) order.push_back(r.level);
    previous_level = r.level;
    if (recovered < 0 && r.gap_ms >= 0) recovered = r.step;
    if (recovered >= 0) {
      EXPECT_TRUE(within_bounds(r)) << "step " << r.step;
    }
  }
  EXPECT_EQ(order, (std::vector<int>{3, 2, 1}));
  // The gap fell to first.gap - 100 + 1 ms (below 0): it is back at 0 after ceil(-gap / 1.35).
  const double lowest = first.gap_ms - 99.0 - 1.0;
  ASSERT_LT(lowest, 0.0);
  EXPECT_EQ(recovered, 300 + static_cast<long long>(std::ceil(-lowest / 1.35)));
  EXPECT_EQ(run.steps.back().level, 1);
  EXPECT_GT(run.log.seconds_at_level[2], 0.0);
  EXPECT_GT(run.log.seconds_at_level[3], 0.0);
  EXPECT_GT(run.log.seconds_at_level[4], 0.0);
  // The last samples: halting or at level 1, within bounds.
  const auto& samples = run.log.samples;
  ASSERT_GT(samples.size(), 10u);
  for (std::size_t i = samples.size() - 10; i < samples.size(); ++i) {
    EXPECT_LE(samples[i].level, 1);
    EXPECT_GE(samples[i].gap_ms, 0.0);
    EXPECT_LE(samples[i].gap_ms, kRtGapMs);
  }
}

// A load that shedding work relieves (as the wall-clock benchmark injects): 0.3 ms always, 1.6 ms
// of learning and 0.8 ms of propagation per step, so 2.7 ms at level 1 and 1.1 ms at level 2.
double sheddable_cost(long long, const NetworkSwitches& s) {
  return 0.3e-3 + (s.learning ? 1.6e-3 : 0.0) + (s.propagation ? 0.8e-3 : 0.0);
}

TEST(RtSupervisor, SheddingWorkKeepsALoadedNetworkWithinTheBounds) {
  const SimulatedRun with = simulated_run(sheddable_cost);
  EXPECT_EQ(with.log.steps_within_bounds, with.log.steps);
  EXPECT_GT(with.log.seconds_at_level[2], 0.0);
  // It settles at the level 1 / 2 boundary (25.5 ms): levels 3 and 4 only in the initial climb.
  for (const StepRecord& r : with.steps)
    if (r.step > 50) {
      EXPECT_LE(r.level, 2) << "step " << r.step;
    }
  const SimulatedRun without = simulated_run(sheddable_cost, false);
  EXPECT_LT(without.log.fraction_within_bounds(), 0.9) << "the load should break the bound";
  for (const StepRecord& r : without.steps) EXPECT_EQ(r.level, 1);
}

// (c) What the network sees at each level: no learning from level 2 (weights unchanged), no
// input spikes at level 4 (the first trial's raster gets no MF or GC spike).
TEST(RtSupervisor, TheNetworkSeesEachLevelsSwitches) {
  const SimulatedRun run = simulated_run(burst_cost);
  int input_spikes_below_4 = 0, steps_at[5] = {};
  for (const StepRecord& r : run.steps) {
    ASSERT_GE(r.level, 1) << "switches of no level at step " << r.step;
    ++steps_at[r.level];
    if (r.level >= 2) {
      EXPECT_TRUE(r.weights_unchanged) << "step " << r.step;
    }
    if (r.level == 4) {
      EXPECT_EQ(r.new_input_spikes, 0) << "step " << r.step;
    }
    if (r.level < 4 && r.new_input_spikes > 0) input_spikes_below_4 += r.new_input_spikes;
  }
  for (int level = 1; level <= 4; ++level) EXPECT_GT(steps_at[level], 0) << "level " << level;
  EXPECT_GT(input_spikes_below_4, 0);
  // Learning happens at level 1.
  EXPECT_TRUE(std::any_of(run.steps.begin(), run.steps.end(), [](const StepRecord& r) {
    return r.level == 1 && !r.weights_unchanged;
  }));
}

// (d) The log against the run: steps and steps within bounds as counted here, time per level as
// the sum of the costs of the steps at that level (the time after a trial's last look at the
// clock is not logged: at most one step or one sleep per trial), samples every 10 ms.
void expect_consistent_log(const SimulatedRun& run, int trials) {
  const SupervisorLog& log = run.log;
  EXPECT_EQ(log.steps, static_cast<long long>(run.steps.size()));
  EXPECT_EQ(log.steps_within_bounds,
            std::count_if(run.steps.begin(), run.steps.end(), within_bounds));
  double cost_at[5] = {}, max_cost = 200e-6;
  for (const StepRecord& r : run.steps) {
    ASSERT_GE(r.level, 1) << "switches of no level at step " << r.step;
    cost_at[r.level] += r.cost_s;
    max_cost = std::max(max_cost, r.cost_s);
  }
  const double slack = trials * max_cost + 1e-9;
  double logged = 0;
  for (int level = 1; level <= 4; ++level) {
    EXPECT_LE(log.seconds_at_level[level], cost_at[level] + 1e-9) << "level " << level;
    EXPECT_GE(log.seconds_at_level[level], cost_at[level] - slack) << "level " << level;
  }
  for (double s : log.seconds_at_level) logged += s;
  EXPECT_LE(logged, run.elapsed_s + 1e-9);
  EXPECT_GE(logged, run.elapsed_s - slack);
  double trial_s = 0;
  for (const TrialSummary& t : run.trials) trial_s += t.wall_s;
  EXPECT_NEAR(trial_s, run.elapsed_s, 1e-9);
  // One sample per >= 10 ms of clock, each within one step or sleep of the 10 ms.
  EXPECT_LE(static_cast<double>(log.samples.size()), run.elapsed_s / 0.01);
  EXPECT_GE(static_cast<double>(log.samples.size()), run.elapsed_s / (0.01 + max_cost) - trials);
  for (std::size_t i = 0; i < log.samples.size(); ++i) {
    const auto& s = log.samples[i];
    const int level = s.gap_ms + kStepS * 1e3 > kRtGapMs ? 0 : expected_level(s.gap_ms);
    EXPECT_EQ(s.level, level) << "sample " << i;
    EXPECT_GE(s.speed, 0.0);
    if (i > 0) {
      EXPECT_GT(s.wall_s, log.samples[i - 1].wall_s);
    }
  }
}

TEST(RtSupervisor, TheLogIsConsistentWithTheRun) {
  expect_consistent_log(simulated_run([](long long, const NetworkSwitches&) { return 0.65e-3; }),
                        3);
  expect_consistent_log(simulated_run(burst_cost), 3);
  expect_consistent_log(simulated_run(sheddable_cost), 3);
}

// Sensed inputs: network step k reads the gyro sample of robot step k - 1 - 8 (the 15 ms
// technological delay, rounded to 8 steps), so a fast network runs at most 8 steps (16 ms)
// ahead of the robot's clock: it never reads a sample the head has not sent yet.
TEST(RtSupervisor, WithSensedInputsTheNetworkWaitsForTheGyro) {
  const SimulatedRun run =
      simulated_run([](long long, const NetworkSwitches&) { return 0.65e-3; }, true, 2, false);
  ASSERT_GT(run.steps.size(), 400u);
  double largest = -1e9;
  for (const StepRecord& r : run.steps) largest = std::max(largest, r.gap_ms);
  EXPECT_LE(largest, 8 * kStepS * 1e3 + 1e-6);
  EXPECT_GT(largest, 6 * kStepS * 1e3);  // and it does run ahead, up to that bound
  // Table III's levels are fractions of that bound (8 steps = 16 ms, not the paper's 85 ms):
  // level 1 from 16 x 0.3 = 4.8 ms, so a fast network learns (with 85 ms it could never reach
  // level 1's 25.5 ms and would stay at level 2, learning off, for good).
  const double bound_ms = 8 * kStepS * 1e3;
  int learning_steps = 0, weight_changes = 0;
  for (const StepRecord& r : run.steps) {
    int expected = 4;
    if (r.gap_ms >= bound_ms)
      expected = 0;
    else if (r.gap_ms >= bound_ms * 0.30)
      expected = 1;
    else if (r.gap_ms >= bound_ms * 0.10)
      expected = 2;
    else if (r.gap_ms >= bound_ms * 0.05)
      expected = 3;
    EXPECT_EQ(r.level, expected) << "step " << r.step << " gap " << r.gap_ms;
    learning_steps += r.level == 1;
    weight_changes += !r.weights_unchanged;
  }
  EXPECT_GT(learning_steps, 0.95 * static_cast<double>(run.steps.size()));
  EXPECT_GT(weight_changes, 100);
}

}  // namespace
}  // namespace vorbench
