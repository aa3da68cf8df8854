// The robot's side of a real-time run, recorded by the yarp backend in yarpdatadumper's layout
// and imported again, measures the trials as the loop itself measured them: the loop drives the
// YARP-speaking emulator (kinematic head) over loopback for three one-second trials. On the wall
// clock (label realtime), but load cannot fail it: a loaded machine runs the loop's robot steps
// late, while its trace puts each at its due time, and the tolerances grow by what that lateness,
// measured here, can do to the loop's own measurement.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <numbers>

#include "engine/vor_loop.h"
#include "experiment/compare.h"
#include "experiment/import_dumper.h"
#include "robot/yarp_backend.h"
#include "tests/experiment/loopback_robot.h"
#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

class RecordedSession : public test::ScratchDirTest {};

TEST_F(RecordedSession, ImportedTrialsMatchTheLoopsOwnMeasurements) {
  test::LoopbackRobot loopback;
  std::vector<TrialSummary> loop_trials;
  std::vector<double> step_wall_s[3];  // when each robot step of each trial ran
  const HeadMotion motion = HeadMotion::sinusoid(Plane::kHorizontal, 30.0, 1.0);
  ExperimentConfig config;
  {
    robot::YarpBackendOptions bo;
    bo.server = loopback.server();
    bo.homing_speed_deg_s = 100.0;
    bo.record_dir = dir("session");
    robot::YarpBackend backend(bo);
    VorLoop loop(config, motion, backend, 1, true, 3);
    loop.slip_hook = [&](long long, int trial, const HeadState&, double slip) {
      step_wall_s[trial].push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
              .count());
      return slip;
    };
    for (int k = 0; k < 3; ++k) loop_trials.push_back(loop.run_trial(nullptr));
    loop.stop();
  }
  ImportOptions o;
  o.session_dir = dir("session");
  o.scenario = "h30";
  o.scenarios_dir = std::string(VORBENCH_SOURCE_DIR) + "/scenarios";
  o.out_dir = dir("imported");
  const ImportResult r = import_dumper_session(o);
  EXPECT_EQ(r.head_velocity_source, "imu");
  EXPECT_FALSE(r.command_dir.empty());
  // The recording may end just before the last trial's period is complete (left out, said).
  ASSERT_GE(r.trials.size(), 2u);
  // Robot step n (from the run's start) is due (n + 1) steps after RT = 0; the step least behind
  // its time places RT = 0 on the wall clock.
  const double step_s = config.loop.step_ms * 1e-3;
  double origin = 1e300;
  long long n = 0;
  for (const auto& trial : step_wall_s) {
    for (double t : trial) origin = std::min(origin, t - static_cast<double>(++n) * step_s);
  }
  double mean_late_s[3] = {}, max_late_s[3] = {};
  n = 0;
  for (int k = 0; k < 3; ++k) {
    for (double t : step_wall_s[k]) {
      const double late = t - origin - static_cast<double>(++n) * step_s;
      mean_late_s[k] += late / static_cast<double>(step_wall_s[k].size());
      max_late_s[k] = std::max(max_late_s[k], late);
    }
  }
  const double f = motion.sines.front().frequency_hz;
  for (std::size_t k = 0; k < std::min<std::size_t>(r.trials.size(), 3); ++k) {
    const TrialSummary& a = loop_trials[k];
    const TrialSummary& b = r.trials[k];
    const std::string where = "trial " + std::to_string(k + 1) + ", robot steps " +
                              std::to_string(mean_late_s[k] * 1e3) + " ms late on average, " +
                              std::to_string(max_late_s[k] * 1e3) + " ms at most";
    EXPECT_NEAR(b.gain, a.gain, 0.02) << where;
    // A sample taken d late differs by at most |d slip/dt| d, the slip's rate being at most
    // 2 pi f (head + eye amplitude).
    const double slip_rate =
        2.0 * std::numbers::pi * f * motion.sines.front().peak_velocity_deg_s * (1.0 + a.gain);
    EXPECT_NEAR(b.mae_deg_s, a.mae_deg_s, 1.0 + slip_rate * mean_late_s[k]) << where;
    if (std::min(a.gain, b.gain) >= kMinGainForPhase) {
      // Samples placed up to d from their time shift the fitted phase by up to 360 f d.
      EXPECT_NEAR(wrap_phase_deg(b.phase_deg - a.phase_deg), 0.0, 5.0 + 360.0 * f * max_late_s[k])
          << where;
    }
  }
}

}  // namespace
}  // namespace vorbench::experiment
