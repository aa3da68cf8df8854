// Scenario motion: blocks (experiment/scenario.h): parsing each kind, every validation error
// (file, line, key, fix), recorded CSVs, the neck's limits over the whole trajectory, and what a
// run directory says about a motion (trials.csv's motion columns, summary.json's motion).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "experiment/recorded_motion.h"
#include "experiment/run_dir.h"
#include "experiment/scenario.h"

namespace vorbench::experiment {
namespace {

namespace fs = std::filesystem;

class MotionScenario : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("motion_scenario_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    registry_.add("plasticity.pfpc", &pfpc_, "test", "PF-PC STDP on");
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }

  // Lines 1-3, the motion block from line 4, then trials, seed, backend.
  static std::string scenario(const std::string& motion, int trials = 3) {
    return "name: m\nplane: horizontal\nseed: 1\n" + motion + "trials: " + std::to_string(trials) +
           "\nbackend: kinematic\n";
  }

  Scenario load(const std::string& text) {
    return load_scenario(write("s.yaml", text), dir_.string(), registry_);
  }

  void expect_error(const std::string& text, const std::string& file, int line,
                    const std::string& key, const std::string& fragment) {
    const std::string path = write("s.yaml", text);
    const std::string expected_file = file.empty() ? path : (dir_ / file).string();
    try {
      load_scenario(path, dir_.string(), registry_);
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.file(), expected_file) << what;
      EXPECT_EQ(e.line(), line) << what;
      EXPECT_EQ(e.key(), key) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
      EXPECT_NE(what.find("Fix:"), std::string::npos) << what;
    }
  }

  fs::path dir_;
  bool pfpc_ = true;
  ParamRegistry registry_;
};

const std::string kSum3 =
    "motion:\n"                                                            // 4
    "  type: sum_of_sines\n"                                               // 5
    "  components:\n"                                                      // 6
    "    - {peak_velocity_deg_s: 30, frequency_hz: 0.5}\n"                 // 7
    "    - {peak_velocity_deg_s: 30, frequency_hz: 1.1, phase_deg: 90}\n"  // 8
    "    - peak_velocity_deg_s: 30\n"  // 9 (a block map works too)
    "      frequency_hz: 2.3\n"        // 10
    "  trial_s: 10\n";                 // 11

TEST_F(MotionScenario, ParsesEachKind) {
  const Scenario s = load(scenario(kSum3));
  ASSERT_TRUE(s.has_motion_block);
  const HeadMotion m = s.motion();
  EXPECT_EQ(m.kind, MotionKind::kSumOfSines);
  ASSERT_EQ(m.sines.size(), 3u);
  EXPECT_EQ(m.sines[1].phase_deg, 90.0);
  EXPECT_EQ(m.trial_s(), 10.0);
  EXPECT_EQ(s.summary_frequency_hz(), 0.5);

  const Scenario sine =
      load(scenario("motion:\n  type: sinusoid\n  peak_velocity_deg_s: 90\n  frequency_hz: 0.5\n"));
  EXPECT_EQ(sine.motion().kind, MotionKind::kSinusoid);
  EXPECT_EQ(sine.motion().trial_s(), 2.0);

  const Scenario noise = load(
      scenario("motion:\n  type: noise\n  low_hz: 0.2\n  high_hz: 2\n  rms_velocity_deg_s: 30\n"
               "  trial_s: 5\n"));
  EXPECT_EQ(noise.motion().kind, MotionKind::kNoise);
  EXPECT_EQ(noise.motion().noise.period_s, 100.0);
  EXPECT_EQ(noise.motion().noise.seed, 1u);
  EXPECT_EQ(noise.summary_frequency_hz(), 0.2);  // 1 / trial_s

  const Scenario trap =
      load(scenario("motion:\n  type: trapezoid\n  segments:\n"
                    "    - {velocity_deg_s: 40, ramp_s: 0.2, hold_s: 0.3}\n"
                    "    - {velocity_deg_s: -40, ramp_s: 0.4, hold_s: 0.3}\n"
                    "    - {velocity_deg_s: 0, ramp_s: 0.2}\n"));
  EXPECT_EQ(trap.motion().kind, MotionKind::kTrapezoid);
  EXPECT_NEAR(trap.motion().trial_s(), 1.4, 1e-12);
}

TEST_F(MotionScenario, TopLevelSinusoidStaysAsItWas) {
  const Scenario s = load(
      "name: m\nplane: horizontal\npeak_velocity_deg_s: 30\nfrequency_hz: 1\ntrials: 3\n"
      "seed: 1\nbackend: kinematic\n");
  EXPECT_FALSE(s.has_motion_block);
  EXPECT_EQ(s.motion().kind, MotionKind::kSinusoid);
  EXPECT_EQ(s.motion().sines.front().peak_velocity_deg_s, 30.0);
  // config.yaml keeps the top-level keys (no motion: block).
  const std::string yaml = scenario_config_yaml(s, registry_);
  EXPECT_NE(yaml.find("\npeak_velocity_deg_s: 30\nfrequency_hz: 1\n"), std::string::npos);
  EXPECT_EQ(yaml.find("motion:"), std::string::npos);
}

TEST_F(MotionScenario, ConfigYamlRepeatsTheMotion) {
  const Scenario s = load(scenario(kSum3));
  const std::string path = write("config.yaml", scenario_config_yaml(s, registry_));
  const Scenario again = load_scenario(path, dir_.string(), registry_);
  ASSERT_TRUE(again.has_motion_block);
  ASSERT_EQ(again.motion().sines.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(again.motion().sines[i].frequency_hz, s.motion().sines[i].frequency_hz);
    EXPECT_EQ(again.motion().sines[i].phase_deg, s.motion().sines[i].phase_deg);
  }
  EXPECT_EQ(again.motion().trial_s(), 10.0);
}

TEST_F(MotionScenario, EveryValidationErrorNamesFileLineKeyAndFix) {
  const std::string s4 = "motion:\n  type: ";
  expect_error(scenario(s4 + "spiral\n"), "", 5, "motion.type", "sinusoid | sum_of_sines");
  expect_error(scenario("motion: 3\n"), "", 4, "motion", "must be a map");
  expect_error(scenario(s4 + "sum_of_sines\n"), "", 5, "motion.components", "missing");
  expect_error(scenario(s4 + "sum_of_sines\n  components:\n    - {peak_velocity_deg_s: 30, "
                             "frequency_hz: 6}\n"),
               "", 7, "motion.components[1].frequency_hz", "[0.05, 5]");
  expect_error(scenario(s4 + "sum_of_sines\n  components:\n    - {peak_velocity_deg_s: 30, "
                             "frequency_hz: 0.01}\n"),
               "", 7, "motion.components[1].frequency_hz", "[0.05, 5]");
  expect_error(scenario(s4 + "sum_of_sines\n  components:\n    - {peak_velocity_deg_s: -3, "
                             "frequency_hz: 1}\n"),
               "", 7, "motion.components[1].peak_velocity_deg_s", "> 0");
  expect_error(scenario(s4 + "sum_of_sines\n  components:\n    - {peak_velocity_deg_s: 30, "
                             "frequency_hz: 1, phaze_deg: 3}\n"),
               "", 7, "motion.components[1].phaze_deg", "did you mean 'phase_deg'");
  expect_error(scenario(s4 + "sum_of_sines\n  components:\n    - {peak_velocity_deg_s: 30}\n"), "",
               7, "motion.components[1].frequency_hz", "missing");
  // No common period: trial_s is needed.
  expect_error(scenario(s4 + "sum_of_sines\n  components:\n    - {peak_velocity_deg_s: 30, "
                             "frequency_hz: 0.5}\n    - {peak_velocity_deg_s: 30, "
                             "frequency_hz: 0.707106781}\n"),
               "", 4, "motion.trial_s", "add `trial_s");
  expect_error(scenario(s4 + "sinusoid\n  peak_velocity_deg_s: 30\n  frequency_hz: 1\n"
                             "  trial_s: 0.1\n"),
               "", 8, "motion.trial_s", "[0.2, 1000]");
  expect_error(scenario(s4 + "noise\n  low_hz: 2\n  high_hz: 1\n  rms_velocity_deg_s: 30\n"), "", 7,
               "motion.high_hz", "above low_hz");
  expect_error(scenario(s4 + "noise\n  low_hz: 0.2\n  high_hz: 1\n"), "", 5,
               "motion.rms_velocity_deg_s", "missing");
  expect_error(scenario(s4 + "trapezoid\n  segments: []\n"), "", 6, "motion.segments",
               "non-empty list");
  expect_error(scenario(s4 + "trapezoid\n  segments:\n    - {velocity_deg_s: 10, ramp_s: -1}\n"),
               "", 7, "motion.segments[1].ramp_s", "[0, 1000]");
  expect_error(scenario(s4 + "recorded\n  file: none.csv\n  trial_s: 1\n"), "", 6, "motion.file",
               "no such file");
  // The top-level sinusoid and a motion: block at once.
  expect_error("name: m\nplane: horizontal\npeak_velocity_deg_s: 30\n" + s4 +
                   "sinusoid\n  peak_velocity_deg_s: 30\n  frequency_hz: 1\ntrials: 3\nseed: 1\n"
                   "backend: kinematic\n",
               "", 3, "peak_velocity_deg_s", "given with a motion: block");
}

TEST_F(MotionScenario, SetRefusesTheTopLevelSinusoidKeysWithABlock) {
  Scenario s = load(scenario(kSum3));
  try {
    apply_set(s, "frequency_hz=2", registry_);
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "frequency_hz");
    EXPECT_NE(std::string(e.what()).find("Fix: change the motion: block"), std::string::npos);
  }
}

TEST_F(MotionScenario, NeckLimitsCoverTheWholeTrajectory) {
  // A trapezoid whose cycle moves the head 10 deg further each time: 4 cycles fit the 45-deg
  // neck_yaw, 5 do not (the amplitude of no sine would say so).
  const std::string drift =
      "motion:\n  type: trapezoid\n  segments:\n    - {velocity_deg_s: 10, ramp_s: 0, "
      "hold_s: 1}\n";
  EXPECT_NO_THROW(load(scenario(drift, 4)));
  expect_error(scenario(drift, 5), "", 4, "motion", "outside neck_yaw's range -45 .. 45");
  // --set trials goes through the same check.
  Scenario s = load(scenario(drift, 4));
  try {
    apply_set(s, "trials=6", registry_);
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "trials");
    EXPECT_NE(std::string(e.what()).find("outside neck_yaw's range"), std::string::npos);
  }
  EXPECT_EQ(s.trials, 4);
  // Vertical: neck_pitch -30 .. 22; a sum of sines whose extent passes 22 deg.
  const std::string vertical = "name: m\nplane: vertical\nseed: 1\n" +
                               std::string("motion:\n  type: sum_of_sines\n  components:\n") +
                               "    - {peak_velocity_deg_s: 60, frequency_hz: 0.4}\n" +
                               "trials: 1\nbackend: kinematic\n";
  expect_error(vertical, "", 4, "motion", "outside neck_pitch's range");
}

TEST_F(MotionScenario, RecordedCsvRoundTrip) {
  std::vector<RecordedSample> samples;
  for (int k = 0; k <= 200; ++k)
    samples.push_back({0.5 + k * 0.01, 20 * std::sin(2 * 3.14159265358979 * 1.3 * k * 0.01)});
  write("head.csv", motion_csv(samples));
  const std::vector<RecordedSample> back = read_motion_csv((dir_ / "head.csv").string(), "k");
  ASSERT_EQ(back.size(), samples.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_NEAR(back[i].t_s, samples[i].t_s - 0.5, 1e-12);  // times from the first sample
    EXPECT_EQ(back[i].velocity_deg_s, samples[i].velocity_deg_s);
  }
  const Scenario s =
      load(scenario("motion:\n  type: recorded\n  file: head.csv\n  trial_s: 0.5\n", 4));
  EXPECT_EQ(s.motion().kind, MotionKind::kRecorded);
  EXPECT_EQ(s.recorded_format, "csv");
  EXPECT_EQ(s.motion().samples.size(), samples.size());
  EXPECT_NEAR(s.motion().velocity_deg_s(back[10].t_s), back[10].velocity_deg_s, 1e-12);
  // A run longer than the recording is refused; so is a recording without trial_s.
  expect_error(scenario("motion:\n  type: recorded\n  file: head.csv\n  trial_s: 0.5\n", 5), "", 4,
               "motion.trial_s", "longer than the recording");
  expect_error(scenario("motion:\n  type: recorded\n  file: head.csv\n"), "", 4, "motion.trial_s",
               "a recording does not repeat");
}

TEST_F(MotionScenario, MalformedRecordingsNameTheirFileAndLine) {
  const std::string block = "motion:\n  type: recorded\n  file: bad.csv\n  trial_s: 0.5\n";
  write("bad.csv", "time,velocity\n0,1\n");
  expect_error(scenario(block), "bad.csv", 1, "motion.file", "`t_s,velocity_deg_s`");
  write("bad.csv", "t_s,velocity_deg_s\n0,1\n0.5,fast\n");
  expect_error(scenario(block), "bad.csv", 3, "motion.file", "not two finite numbers");
  write("bad.csv", "t_s,velocity_deg_s\n0,1\n0.5,2\n0.4,2\n");
  expect_error(scenario(block), "bad.csv", 4, "motion.file", "does not increase");
  write("bad.csv", "t_s,velocity_deg_s\n0,1\n");
  expect_error(scenario(block), "bad.csv", 0, "motion.file", "fewer than two samples");
  write("bad.csv", "t_s,velocity_deg_s\n0,1\n1,2,3\n");
  expect_error(scenario(block), "bad.csv", 3, "motion.file", "not two finite numbers");
}

TEST_F(MotionScenario, TrialsCsvMotionColumnsAndSummaryMotionRoundTrip) {
  std::vector<TrialSummary> rows(2);
  for (int i = 0; i < 2; ++i) {
    rows[i].trial = i + 1;
    rows[i].mae_deg_s = 3;
    rows[i].gain = 0.5;
    rows[i].phase_deg = 180;
    rows[i].cf_rate_hz = rows[i].pc_rate_hz = rows[i].vn_rate_hz = 1;
    rows[i].mean_pfpc_nS = rows[i].mean_mfvn_nS = 1;
    rows[i].slip_ratio = 0.25 + i;
    rows[i].components = {{0.5, 0.5, 180}, {1.1, 0.7, 170}};
  }
  // A sinusoid's trials.csv is as it was; other motions append the columns.
  EXPECT_EQ(trials_csv(rows, nullptr).find("slip_ratio"), std::string::npos);
  const std::string csv = trials_csv(rows, nullptr, true);
  EXPECT_NE(csv.find(",mean_mfvn_nS,slip_ratio,gain_c1,phase_c1_deg,gain_c2,phase_c2_deg\n"),
            std::string::npos);
  write("trials.csv", csv);
  bool slip = true;
  const auto back = read_trials((dir_ / "trials.csv").string(), &slip);
  EXPECT_FALSE(slip);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].slip_ratio, 1.25);
  ASSERT_EQ(back[1].components.size(), 2u);
  EXPECT_EQ(back[1].components[1].first, 0.7);
  EXPECT_EQ(back[1].components[1].second, 170);
  // With the optical-flow column too.
  const std::vector<double> slips = {1.0, 2.0};
  write("trials.csv", trials_csv(rows, &slips, true));
  const auto both = read_trials((dir_ / "trials.csv").string(), &slip);
  EXPECT_TRUE(slip);
  EXPECT_EQ(both[0].slip_flow_deg_s, 1.0);
  EXPECT_EQ(both[0].slip_ratio, 0.25);

  RunSummary s;
  s.scenario = "m";
  s.plane = "horizontal";
  s.peak_velocity_deg_s = 60;
  s.frequency_hz = 0.5;
  s.trials = 2;
  s.seed = "1";
  s.backend = "kinematic";
  s.motion =
      motion_json(HeadMotion::sum_of_sines(Plane::kHorizontal, {{30, 0.5, 0}, {30, 1.1, 90}}));
  write("summary.json", summary_json(s));
  const RunSummary read = read_summary((dir_ / "summary.json").string());
  EXPECT_EQ(read.motion, s.motion);
  EXPECT_NE(s.motion->find("\"kind\": \"sum_of_sines\""), std::string::npos);
}

}  // namespace
}  // namespace vorbench::experiment
