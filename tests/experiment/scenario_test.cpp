#include "experiment/scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

namespace vorbench::experiment {
namespace {

namespace fs = std::filesystem;

const std::string kScenariosDir = std::string(VORBENCH_SOURCE_DIR) + "/scenarios";

// A registry like the model's: a few parameters of each kind, behind plain variables.
struct TestParams {
  bool pfpc = true;
  bool mfvn = true;
  double pc_tau_ampa_ms = 1.0;
  int gc_active_per_step = 4;
  vorbench::ParamRegistry registry;
  TestParams() {
    registry.add("plasticity.pfpc", &pfpc, "test", "PF-PC STDP on");
    registry.add("plasticity.mfvn", &mfvn, "test", "MF-VN STDP on");
    registry.add("network.pc.tau_ampa_ms", &pc_tau_ampa_ms,
                 {0.1, 100.0, "ms", "test", "PC AMPA tau"});
    registry.add("network.gc.active_per_step", &gc_active_per_step,
                 {1, 2000, "", "test", "active GCs per 2 ms"});
  }
};

class ScenarioFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("scenario_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / (name + ".yaml");
    std::ofstream(p) << text;
    return p.string();
  }

  // The text of a valid scenario (lines 1-7) followed by `extra`, with `replace` lines swapped in.
  static std::string valid(const std::string& extra = "") {
    return "name: test\n"               // 1
           "plane: horizontal\n"        // 2
           "peak_velocity_deg_s: 30\n"  // 3
           "frequency_hz: 1.0\n"        // 4
           "trials: 300\n"              // 5
           "seed: 7\n"                  // 6
           "backend: kinematic\n" +     // 7
           extra;                       // 8...
  }

  // Loads `text` and expects a ScenarioError at `line` naming `key` with `fragment` in it.
  void expect_error(const std::string& text, int line, const std::string& key,
                    const std::string& fragment) {
    const std::string path = write("bad", text);
    try {
      load_scenario(path, dir_.string(), params_.registry);
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.file(), path) << what;
      EXPECT_EQ(e.line(), line) << what;
      EXPECT_EQ(e.key(), key) << what;
      EXPECT_NE(what.find(path + ":" + std::to_string(line) + ":"), std::string::npos) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
      EXPECT_NE(what.find("Fix:"), std::string::npos) << what;
    }
  }

  static std::string replace_line(std::string text, int line, const std::string& with) {
    std::size_t begin = 0;
    for (int i = 1; i < line; ++i) begin = text.find('\n', begin) + 1;
    const std::size_t end = text.find('\n', begin);
    return text.replace(begin, end - begin, with);
  }

  fs::path dir_;
  TestParams params_;
};

TEST_F(ScenarioFiles, EveryShippedScenarioLoadsWithThePapersSettings) {
  const std::vector<std::string> names = list_scenarios(kScenariosDir);
  for (const char* expected : {"h30", "h90", "h150", "v30", "v60", "v90"})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  for (const auto& name : names) {
    SCOPED_TRACE(name);
    const Scenario s = load_scenario(name, kScenariosDir, params_.registry);
    EXPECT_EQ(s.name, name);
    EXPECT_EQ(s.file, kScenariosDir + "/" + name + ".yaml");
    EXPECT_EQ(s.plane, name[0] == 'h' ? Plane::kHorizontal : Plane::kVertical);
    EXPECT_EQ(s.peak_velocity_deg_s, std::stod(name.substr(1)));
    EXPECT_EQ(s.frequency_hz, 1.0);
    EXPECT_EQ(s.trials, 300);
    EXPECT_EQ(s.backend, "kinematic");
    EXPECT_TRUE(s.overrides.empty());
  }
}

TEST_F(ScenarioFiles, TheLongRunIsH150WithTwiceTheTrials) {
  // scenarios/long/ is outside the default batch; its file is h150 run for 600 trials.
  const Scenario h150 = load_scenario("h150", kScenariosDir, params_.registry);
  const Scenario longer =
      load_scenario(kScenariosDir + "/long/h150_600.yaml", "/nonexistent", params_.registry);
  EXPECT_EQ(longer.name, "h150_600");
  EXPECT_EQ(longer.trials, 2 * h150.trials);
  EXPECT_EQ(longer.plane, h150.plane);
  EXPECT_EQ(longer.peak_velocity_deg_s, h150.peak_velocity_deg_s);
  EXPECT_EQ(longer.frequency_hz, h150.frequency_hz);
  EXPECT_EQ(longer.seed, h150.seed);
  EXPECT_EQ(longer.backend, h150.backend);
  EXPECT_TRUE(longer.overrides.empty());
  const std::vector<std::string> names = list_scenarios(kScenariosDir);
  EXPECT_EQ(std::find(names.begin(), names.end(), "h150_600"), names.end());
}

TEST_F(ScenarioFiles, ANameOrAPathFindsTheFile) {
  const Scenario by_path =
      load_scenario(kScenariosDir + "/v60.yaml", "/nonexistent", params_.registry);
  EXPECT_EQ(by_path.name, "v60");
  EXPECT_EQ(-by_path.motion().position_deg(0.0), 60.0 / (2 * std::numbers::pi));
  try {
    load_scenario("h31", kScenariosDir, params_.registry);
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("no scenario named 'h31'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("h150, h30, h90"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_scenario("missing/h30.yaml", kScenariosDir, params_.registry), ScenarioError);
}

TEST_F(ScenarioFiles, OverridesAreFlattenedValidatedAndOnlyAppliedOnRequest) {
  const std::string path = write("ok", valid("plasticity:\n"                    // 8
                                             "  pfpc: false\n"                  // 9
                                             "network:\n"                       // 10
                                             "  pc:\n"                          // 11
                                             "    tau_ampa_ms: 2.5\n"           // 12
                                             "network.gc.active_per_step: 8\n"  // 13
                                             ));
  const Scenario s = load_scenario(path, dir_.string(), params_.registry);
  ASSERT_EQ(s.overrides.size(), 3u);
  EXPECT_EQ(s.overrides[0].key, "plasticity.pfpc");
  EXPECT_EQ(s.overrides[0].value, "false");
  EXPECT_EQ(s.overrides[0].line, 9);
  EXPECT_EQ(s.overrides[1].key, "network.pc.tau_ampa_ms");
  EXPECT_EQ(s.overrides[1].line, 12);
  EXPECT_EQ(s.overrides[2].key, "network.gc.active_per_step");
  EXPECT_EQ(s.overrides[2].file, path);
  // Loading only checks; the parameters change when the caller applies the overrides.
  EXPECT_TRUE(params_.pfpc);
  EXPECT_EQ(params_.pc_tau_ampa_ms, 1.0);
  EXPECT_EQ(params_.gc_active_per_step, 4);
  apply_overrides(s, params_.registry);
  EXPECT_FALSE(params_.pfpc);
  EXPECT_TRUE(params_.mfvn);
  EXPECT_EQ(params_.pc_tau_ampa_ms, 2.5);
  EXPECT_EQ(params_.gc_active_per_step, 8);
}

TEST_F(ScenarioFiles, UnknownKeysAreNamedWithTheirLineAndASuggestion) {
  expect_error(replace_line(valid(), 5, "trails: 300"), 5, "trails", "did you mean 'trials'?");
  expect_error(valid("plasticity:\n  pfcp: false\n"), 9, "plasticity.pfcp",
               "did you mean 'plasticity.pfpc'?");
  expect_error(valid("network:\n  io:\n    gap_nS: 1\n"), 10, "network.io.gap_nS",
               "known keys under 'network.': network.pc.tau_ampa_ms");
  expect_error(valid("colour: red\n"), 8, "colour", "unknown key");
}

TEST_F(ScenarioFiles, WrongTypesAreRefused) {
  expect_error(replace_line(valid(), 5, "trials: \"300\""), 5, "trials", "a quoted string");
  expect_error(replace_line(valid(), 5, "trials: 3.5"), 5, "trials", "invalid value '3.5'");
  expect_error(replace_line(valid(), 3, "peak_velocity_deg_s: fast"), 3, "peak_velocity_deg_s",
               "invalid value 'fast'");
  expect_error(replace_line(valid(), 6, "seed: -1"), 6, "seed", "unsigned 64-bit");
  expect_error(replace_line(valid(), 2, "plane: diagonal"), 2, "plane", "horizontal or vertical");
  expect_error(replace_line(valid(), 7, "backend: my sim"), 7, "backend", "letters, digits");
  expect_error(replace_line(valid(), 1, "name: my run"), 1, "name", "letters, digits, ");
  expect_error(valid("plasticity:\n  pfpc: maybe\n"), 9, "plasticity.pfpc", "true or false");
  expect_error(valid("plasticity:\n  pfpc: \"false\"\n"), 9, "plasticity.pfpc", "quoted string");
  expect_error(valid("network:\n  gc:\n    active_per_step: 2.5\n"), 10,
               "network.gc.active_per_step", "expects an integer");
  expect_error(valid("network.pc.tau_ampa_ms: [1, 2]\n"), 8, "network.pc.tau_ampa_ms", "a list");
  expect_error(valid("plasticity:\n  pfpc:\n    on: true\n"), 10, "plasticity.pfpc", "nested map");
  expect_error(replace_line(valid(), 4, "frequency_hz:"), 4, "frequency_hz", "has no value");
}

// A scenario names any backend; the run checks it against the backends the build registers
// (experiment/backend_registry.h), naming where it was set.
TEST_F(ScenarioFiles, AnyBackendNameLoadsAndIsCheckedAgainstTheRegisteredOnes) {
  const std::string path = write("gz", replace_line(valid(), 7, "backend: gazebo_2-1"));
  Scenario s = load_scenario(path, dir_.string(), params_.registry);
  EXPECT_EQ(s.backend, "gazebo_2-1");
  EXPECT_NO_THROW(check_backend(s, {"gazebo_2-1", "kinematic"}));
  try {
    check_backend(s, {"kinematic", "sim"});
    ADD_FAILURE() << "accepted an unregistered backend";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), path) << what;
    EXPECT_EQ(e.line(), 7) << what;
    EXPECT_EQ(e.key(), "backend") << what;
    EXPECT_NE(what.find("'gazebo_2-1'"), std::string::npos) << what;
    EXPECT_NE(what.find("kinematic, sim"), std::string::npos) << what;
    EXPECT_NE(what.find("Fix:"), std::string::npos) << what;
  }
  apply_set(s, "backend=yarp", params_.registry);
  try {
    check_backend(s, {"kinematic"});
    ADD_FAILURE() << "accepted an unregistered backend";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), "--set");
    EXPECT_EQ(e.line(), 0);
  }
}

TEST_F(ScenarioFiles, OutOfRangeValuesAreRefused) {
  expect_error(replace_line(valid(), 4, "frequency_hz: 6"), 4, "frequency_hz", "(0, 5]");
  expect_error(replace_line(valid(), 4, "frequency_hz: 0"), 4, "frequency_hz", "(0, 5]");
  expect_error(replace_line(valid(), 5, "trials: 0"), 5, "trials", "[1, 100000]");
  expect_error(replace_line(valid(), 5, "trials: 100001"), 5, "trials", "[1, 100000]");
  expect_error(replace_line(valid(), 3, "peak_velocity_deg_s: -30"), 3, "peak_velocity_deg_s",
               "> 0");
  expect_error(valid("network:\n  pc:\n    tau_ampa_ms: 1000\n"), 10, "network.pc.tau_ampa_ms",
               "a number in [0.1, 100]");
  expect_error(replace_line(valid(), 6, "seed: 18446744073709551616"), 6, "seed", "64-bit");
  const Scenario s =
      load_scenario(write("big_seed", replace_line(valid(), 6, "seed: 18446744073709551615")),
                    dir_.string(), params_.registry);
  EXPECT_EQ(s.seed, 18446744073709551615ull);
}

TEST_F(ScenarioFiles, MissingDuplicateAndMalformedInputIsRefused) {
  expect_error(replace_line(valid(), 6, "# no seed"), 1, "seed", "missing");
  expect_error(valid("trials: 10\n"), 8, "trials", "given twice (first at line 5)");
  expect_error(valid("plasticity:\n  pfpc: true\nplasticity.pfpc: false\n"), 10, "plasticity.pfpc",
               "given twice (first at line 9)");
  expect_error(valid("plasticity: [pfpc\n"), 9, "", "YAML syntax error");
  expect_error("- h30\n- h90\n", 1, "", "must be a map");
  expect_error("", 1, "", "must be a map");
}

TEST_F(ScenarioFiles, TheHeadAmplitudeMustFitTheNeckOnBothSides) {
  auto scenario = [&](const char* plane, double peak, double frequency) {
    return replace_line(replace_line(replace_line(valid(), 2, std::string("plane: ") + plane), 3,
                                     "peak_velocity_deg_s: " + std::to_string(peak)),
                        4, "frequency_hz: " + std::to_string(frequency));
  };
  auto loads = [&](const char* plane, double peak, double frequency) {
    try {
      load_scenario(write("amp", scenario(plane, peak, frequency)), dir_.string(),
                    params_.registry);
      return true;
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.line(), 3) << e.what();
      EXPECT_EQ(e.key(), "peak_velocity_deg_s");
      return false;
    }
  };
  const double two_pi = 2 * std::numbers::pi;
  // Horizontal: neck_yaw -45..45 deg -> amplitude <= 45 deg (282.7 deg/s at 1 Hz).
  EXPECT_TRUE(loads("horizontal", 45.0 * two_pi - 0.01, 1.0));
  EXPECT_FALSE(loads("horizontal", 45.0 * two_pi + 0.01, 1.0));
  // Vertical: neck_pitch -30..22 deg -> <= 22 deg on both sides (138.2 deg/s at 1 Hz).
  EXPECT_TRUE(loads("vertical", 22.0 * two_pi - 0.01, 1.0));
  EXPECT_FALSE(loads("vertical", 22.0 * two_pi + 0.01, 1.0));
  EXPECT_FALSE(loads("vertical", 150.0, 1.0));   // 23.9 deg: fits yaw, not pitch
  EXPECT_TRUE(loads("vertical", 150.0, 1.1));    // 21.7 deg at a faster swing
  EXPECT_FALSE(loads("horizontal", 30.0, 0.1));  // 47.7 deg at 0.1 Hz
  expect_error(scenario("vertical", 150.0, 1.0), 3, "peak_velocity_deg_s",
               "exceeds neck_pitch's range -30 .. 22 deg");
  expect_error(scenario("vertical", 150.0, 1.0), 3, "peak_velocity_deg_s",
               "lower peak_velocity_deg_s to at most 138.23");
}

// A name names the run's folder (results/NAME): a plain file name, never "." or ".." (which
// would write into results/ or the project root), no separators, at most 64 characters, and a
// huge value is not echoed whole.
TEST_F(ScenarioFiles, NamesAreFileNamesOfAtMost64Characters) {
  for (const std::string bad : {"\"..\"", "\".\"", "a/b", "\"a\\u0001b\"", "\"tab\\there\""})
    expect_error(replace_line(valid(), 1, "name: " + bad), 1, "name", "not '.' or '..'");
  expect_error(replace_line(valid(), 1, "name: " + std::string(65, 'a')), 1, "name",
               "1 to 64 letters");
  expect_error(replace_line(valid(), 1, "name: " + std::string(64, 'a')) + "colour: red\n", 8,
               "colour", "unknown key");  // 64 is fine
}

TEST_F(ScenarioFiles, SetNameGoesThroughTheSameChecks) {
  Scenario s = load_scenario("h30", kScenariosDir, params_.registry);
  for (const std::string& bad :
       std::vector<std::string>{"..", ".", "", "a/b", "../x", std::string("a\0b", 3), "a\x01"}) {
    try {
      apply_set(s, "name=" + bad, params_.registry);
      ADD_FAILURE() << "accepted name '" << bad << "'";
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find("not '.' or '..'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("Fix:"), std::string::npos) << e.what();
    }
  }
  const std::string huge(100 * 1000 * 1000, 'x');
  try {
    apply_set(s, "name=" + huge, params_.registry);
    ADD_FAILURE() << "accepted a 100 MB name";
  } catch (const ScenarioError& e) {
    EXPECT_LT(std::string(e.what()).size(), 1000u);
    EXPECT_NE(std::string(e.what()).find("(100000000 characters)"), std::string::npos);
  }
  EXPECT_EQ(s.name, "h30");
  apply_set(s, "name=h30.slow-2_b", params_.registry);
  EXPECT_EQ(s.name, "h30.slow-2_b");
}

TEST_F(ScenarioFiles, SetOverridesFixedAndRegistryKeysWithTheSameChecks) {
  Scenario s = load_scenario("h150", kScenariosDir, params_.registry);
  apply_set(s, "trials=5", params_.registry);
  apply_set(s, "seed=42", params_.registry);
  apply_set(s, "peak_velocity_deg_s=90", params_.registry);
  apply_set(s, "plasticity.pfpc=false", params_.registry);
  apply_set(s, "plasticity.mfvn=false", params_.registry);
  apply_set(s, "plasticity.pfpc=true", params_.registry);  // a later --set replaces the earlier
  EXPECT_EQ(s.trials, 5);
  EXPECT_EQ(s.seed, 42u);
  EXPECT_EQ(s.peak_velocity_deg_s, 90.0);
  ASSERT_EQ(s.overrides.size(), 2u);
  EXPECT_EQ(s.overrides[0].key, "plasticity.mfvn");
  EXPECT_EQ(s.overrides[1].key, "plasticity.pfpc");
  EXPECT_EQ(s.overrides[1].value, "true");
  EXPECT_EQ(s.overrides[1].file, "--set");
  EXPECT_TRUE(params_.mfvn);  // not applied yet
  apply_overrides(s, params_.registry);
  EXPECT_FALSE(params_.mfvn);
  EXPECT_TRUE(params_.pfpc);

  auto refused = [&](const std::string& arg, const std::string& fragment) {
    const Scenario before = s;
    try {
      apply_set(s, arg, params_.registry);
      ADD_FAILURE() << "accepted --set " << arg;
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.file(), "--set");
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("Fix:"), std::string::npos) << e.what();
    }
    EXPECT_EQ(s.trials, before.trials);
    EXPECT_EQ(s.plane, before.plane);
    EXPECT_EQ(s.overrides.size(), before.overrides.size());
  };
  refused("trials=0", "[1, 100000]");
  refused("trials", "expects KEY=VALUE");
  refused("=3", "expects KEY=VALUE");
  refused("plasticity.pfcp=false", "did you mean 'plasticity.pfpc'?");
  refused("network.pc.tau_ampa_ms=-1", "outside [0.1, 100]");
  refused("plasticity.pfpc=off", "true or false");
  refused("backend=mu/joco", "letters, digits");
  // 150 deg/s vertical does not fit neck_pitch: refused by the amplitude check, naming the key.
  apply_set(s, "peak_velocity_deg_s=150", params_.registry);
  refused("plane=vertical", "key 'plane': head amplitude");
}

}  // namespace
}  // namespace vorbench::experiment
