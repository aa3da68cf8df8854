// Paradigm files (experiment/paradigm.h): parsing, the errors naming file, line and key, the
// blocks' --set options, trials to criterion and savings.
#include "experiment/paradigm.h"

#include <gtest/gtest.h>

#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

class ParadigmTest : public test::ScratchDirTest {
 protected:
  ParadigmTest() : registry_(make_registry(&config_)) {}
  std::string scenarios() const { return std::string(VORBENCH_SOURCE_DIR) + "/scenarios"; }
  Paradigm load(const std::string& text) {
    rewrite(dir("p.yaml"), text);
    return load_paradigm(dir("p.yaml"), scenarios(), registry_);
  }
  // The message of the ScenarioError loading `text` gives ("" if none).
  std::string error(const std::string& text) {
    try {
      load(text);
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "";
  }
  ExperimentConfig config_;
  ParamRegistry registry_;
};

TEST_F(ParadigmTest, ReadsBlocksWithTheirDefaults) {
  const Paradigm p = load(
      "name: t\nscenario: h90\ncriterion: 0.2\nblocks:\n  - trials: 3\n  - trials: 4\n"
      "    visual_gain: 0.5\n    name: down\n    dark: true\n    learning: false\n"
      "    frequency_hz: 2\n    peak_velocity_deg_s: 60\n");
  EXPECT_EQ(p.name, "t");
  EXPECT_EQ(p.criterion, 0.2);
  EXPECT_EQ(p.criterion_trials, 5);
  ASSERT_EQ(p.blocks.size(), 2u);
  EXPECT_EQ(p.blocks[0].name, "block1");
  EXPECT_EQ(p.blocks[0].visual_gain, 1.0);
  EXPECT_TRUE(p.blocks[0].learning);
  EXPECT_FALSE(p.blocks[0].frequency_hz);
  EXPECT_EQ(p.blocks[1].name, "down");
  EXPECT_EQ(p.blocks[1].trials, 4);
  EXPECT_EQ(p.blocks[1].visual_gain, 0.5);
  EXPECT_TRUE(p.blocks[1].dark);
  EXPECT_FALSE(p.blocks[1].learning);
  EXPECT_EQ(*p.blocks[1].frequency_hz, 2.0);
  EXPECT_EQ(p.blocks[1].line, 6);
  // The block's run: the visual world, learning off, the motion (the shrinking change first).
  Scenario base = load_scenario("h90", scenarios(), registry_);
  const auto sets = block_sets(p.blocks[1], base);
  const std::vector<std::string> want = {"loop.visual_gain=0.5",   "loop.dark=true",
                                         "plasticity.pfpc=false",  "plasticity.mfvn=false",
                                         "peak_velocity_deg_s=60", "frequency_hz=2"};
  EXPECT_EQ(sets, want);
  for (const auto& s : sets) apply_set(base, s, registry_);  // accepted
}

TEST_F(ParadigmTest, ErrorsNameTheFileLineKeyAndFix) {
  const std::string f = dir("p.yaml");
  struct Case {
    std::string text, want;
  };
  const std::vector<Case> cases = {
      {"name: t\nscenario: h90\nblocks:\n  - trials: 3\n    visual_gian: 2\n",
       f + ":5: key 'blocks[1].visual_gian': unknown key. Fix: did you mean "
           "'blocks[1].visual_gain'?"},
      {"name: t\nscenario: h90\nblocks:\n  - trials: 0\n", f + ":4: key 'blocks[1].trials'"},
      {"name: t\nscenario: h90\nblocks:\n  - visual_gain: 2\n",
       f + ":4: key 'blocks[1].trials': missing. Fix: add `trials: N`"},
      {"name: t\nscenario: nosuch\nblocks:\n  - trials: 1\n",
       f + ":2: key 'scenario': the base scenario is refused"},
      {"name: t\nscenario: h90\nblocks: []\n", f + ":3: key 'blocks': must be a list"},
      {"name: t\nscenario: h90\nblocks:\n  - trials: 1\n    dark: yes\n",
       f + ":5: key 'blocks[1].dark': invalid value 'yes'. Fix: write true or false"},
      {"name: t\nscenario: h90\nblocks:\n  - trials: 1\n    frequency_hz: 0.2\n",
       f + ":4: key 'blocks[1].frequency_hz': head amplitude"},
      {"name: t\nscenario: h90\nblocks:\n  - trials: 1\n    visual_gain: 9\n",
       f + ":5: key 'blocks[1].visual_gain': invalid value '9'. Fix: write"},
      {"scenario: h90\nblocks:\n  - trials: 1\n", f + ":1: key 'name': missing. Fix:"},
      {"name: t\nname: u\nscenario: h90\nblocks:\n  - trials: 1\n",
       f + ":2: key 'name': given twice"},
      {"name: t\nscenario: h90\nblocks:\n  - trials: 1\n    name: a\n  - trials: 1\n    name: a\n",
       f + ":7: key 'blocks[2].name': 'a' names an earlier block too"},
      {"name: t\nscenario: [h90\n", f + ":3: YAML syntax error"},
  };
  for (const Case& c : cases) {
    const std::string message = error(c.text);
    EXPECT_EQ(message.rfind(c.want, 0), 0u) << "got: " << message << "\nfor:\n" << c.text;
    EXPECT_NE(message.find("Fix:"), std::string::npos) << message;
  }
}

TEST(ParadigmMeasures, TrialsToCriterionIsTheStartOfTheFirstRun) {
  const std::vector<double> g = {0.2, 0.45, 0.52, 0.61, 0.55, 0.5, 0.49, 0.52, 0.51, 0.5};
  EXPECT_EQ(trials_to_criterion(g, 0.5, 0.1, 1), 2);
  EXPECT_EQ(trials_to_criterion(g, 0.5, 0.1, 3), 5);  // 0.61 breaks the first run
  EXPECT_EQ(trials_to_criterion(g, 0.5, 0.1, 7), std::nullopt);
}

TEST(ParadigmMeasures, SavingsCompareTheSecondExposureWithTheFirst) {
  Paradigm p;
  p.criterion = 0.1;
  p.criterion_trials = 2;
  for (double g : {1.0, 0.5, 1.0, 0.5}) p.blocks.push_back({"b", 4, g, false, true, {}, {}, 0});
  auto rows_of = [](int first, std::vector<double> gains) {
    std::vector<TrialSummary> rows;
    for (double g : gains) {
      TrialSummary s;
      s.trial = first++;
      s.gain = g;
      rows.push_back(s);
    }
    return rows;
  };
  const std::vector<std::vector<TrialSummary>> rows = {
      rows_of(1, {0.9, 1.0, 1.0, 1.0}), rows_of(5, {1.0, 0.8, 0.55, 0.5}),
      rows_of(9, {0.5, 0.8, 0.95, 1.0}), rows_of(13, {0.9, 0.55, 0.5, 0.5})};
  const auto m = measure_blocks(p, rows);
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[1].first_trial, 5);
  EXPECT_EQ(m[1].trials_to_criterion, 3);
  EXPECT_EQ(m[3].trials_to_criterion, 2);
  EXPECT_EQ(m[1].exposure_of, 0);  // the first exposure to 0.5
  EXPECT_EQ(m[2].exposure_of, 0);  // block 1 (G = 1, as before it) is no exposure
  EXPECT_EQ(m[3].exposure_of, 2);
  EXPECT_DOUBLE_EQ(*m[3].savings_ttc_ratio, 2.0 / 3.0);
  EXPECT_NEAR(*m[3].savings_error_ratio, m[3].mean_abs_error / m[1].mean_abs_error, 1e-15);
  const std::string csv = paradigm_csv(p, {"01_b", "02_b", "03_b", "04_b"}, m);
  EXPECT_NE(csv.find("\n4,b,04_b,13,4,0.5,0,1,,,0.9,0.5,2,"), std::string::npos) << csv;
}

}  // namespace
}  // namespace vorbench::experiment
