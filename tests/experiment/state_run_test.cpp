// Runs that save and load the learned state (--save-state, --load-state; engine/state_io.h): a
// run of 5 trials continued by another of 5 writes trials 6-10 and end weights identical to an
// uninterrupted 10-trial run, its config.yaml reproduces it, and a refused state writes nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "experiment/run.h"
#include "experiment/run_dir.h"
#include "tests/experiment/same_run.h"
#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

namespace fs = std::filesystem;

class StateRunTest : public test::ScratchDirTest {
 protected:
  static RunOptions options(const std::string& scenario, const std::string& out, int trials) {
    RunOptions o;
    o.scenario = scenario;
    o.scenarios_dir = std::string(VORBENCH_SOURCE_DIR) + "/scenarios";
    o.source_dir = VORBENCH_SOURCE_DIR;
    o.trials = trials;
    o.plots = false;
    o.out_dir = out;
    return o;
  }
  static void run(const RunOptions& o) {
    const RunResult r = run_scenario(o, nullptr);
    ASSERT_TRUE(r.ok) << r.error;
  }
  static std::vector<std::string> lines(const std::string& path) {
    std::istringstream in(slurp(path));
    std::vector<std::string> out;
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
  }
  std::string file(const std::string& run, const char* name) const { return dir(run) + "/" + name; }
};

TEST_F(StateRunTest, FivePlusFiveTrialsEqualTenThroughTheRunDirectory) {
  run(options("h90", dir("whole"), 10));
  RunOptions first = options("h90", dir("first"), 5);
  first.save_state = true;
  run(first);
  ASSERT_TRUE(fs::exists(file("first", run_file::kStateEnd)));
  RunOptions second = options("h90", dir("second"), 5);
  second.load_state = dir("first");  // a run directory: its state_end.bin
  run(second);

  const auto whole = lines(file("whole", run_file::kTrials));
  const auto continued = lines(file("second", run_file::kTrials));
  ASSERT_EQ(whole.size(), 11u);
  ASSERT_EQ(continued.size(), 6u);
  EXPECT_EQ(continued[0], whole[0]);  // the header
  for (int n = 1; n <= 5; ++n) EXPECT_EQ(continued[n], whole[n + 5]) << "trial " << n + 5;
  for (const char* f : {run_file::kWeightsPfpcEnd, run_file::kWeightsMfvnEnd, run_file::kTraceLast})
    EXPECT_TRUE(slurp(file("second", f)) == slurp(file("whole", f))) << f;
  // The continued run starts from the weights the first one ended with.
  EXPECT_TRUE(slurp(file("second", run_file::kWeightsPfpcStart)) ==
              slurp(file("first", run_file::kWeightsPfpcEnd)));

  const RunSummary s = read_summary(file("second", run_file::kSummary));
  ASSERT_TRUE(s.state);
  EXPECT_EQ(s.state->loaded_from, file("first", run_file::kStateEnd));
  EXPECT_EQ(s.state->source_run, dir("first"));
  EXPECT_EQ(s.state->first_trial, 6);
  EXPECT_EQ(read_summary(file("first", run_file::kSummary)).state->saved, run_file::kStateEnd);
  // A continued run reads back, its trials numbered from 6.
  const RunData data = read_run(dir("second"));
  ASSERT_EQ(data.trials.size(), 5u);
  EXPECT_EQ(data.trials.front().trial, 6);
}

TEST_F(StateRunTest, ConfigYamlOfALoadedRunReproducesIt) {
  RunOptions first = options("h30", dir("first"), 2);
  first.save_state = true;
  run(first);
  RunOptions second = options("h30", dir("second"), 2);
  second.load_state = file("first", run_file::kStateEnd);
  second.sets = {"plasticity.pfpc=false"};
  run(second);
  EXPECT_NE(slurp(file("second", run_file::kConfig))
                .find("load_state: \"" + file("first", run_file::kStateEnd) + "\""),
            std::string::npos);
  RunOptions again = options(file("second", run_file::kConfig), dir("again"), 2);
  again.trials.reset();
  run(again);
  test::expect_same_run(dir("second"), dir("again"));
}

TEST_F(StateRunTest, ARefusedStateWritesNothing) {
  RunOptions first = options("h30", dir("first"), 1);
  first.save_state = true;
  run(first);
  const std::string bytes = slurp(file("first", run_file::kStateEnd));
  rewrite(dir("cut.bin"), bytes.substr(0, bytes.size() - 100));
  for (const std::string& bad : {dir("cut.bin"), dir("missing.bin"), dir("first") + "/.."}) {
    RunOptions o = options("h30", dir("out"), 1);
    o.load_state = bad;
    const RunResult r = run_scenario(o, nullptr);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("state file "), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("Fix:"), std::string::npos) << r.error;
    EXPECT_FALSE(fs::exists(dir("out"))) << bad;
  }
}

}  // namespace
}  // namespace vorbench::experiment
