// `vorbench run --save-state` and `--load-state` on the built binary (VORBENCH_BINARY): 5 trials
// saved, then 5 more loaded from the run directory, equal trials 6-10 and the end weights of an
// uninterrupted 10-trial run; a bad state file exits non-zero naming it and writes nothing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

namespace fs = std::filesystem;

class StateCliTest : public test::ScratchDirTest {
 protected:
  // Runs `vorbench ARGS` (output into DIR/log.txt); returns the exit code.
  int vorbench(const std::string& args) const { return run_logged(VORBENCH_BINARY, args); }
  std::vector<std::string> lines(const std::string& path) const {
    std::istringstream in(slurp(path));
    std::vector<std::string> out;
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
  }
};

TEST_F(StateCliTest, FivePlusFiveTrialsEqualTen) {
  ASSERT_EQ(vorbench("run h90 --trials 10 --no-plots --out " + dir("whole")), 0)
      << slurp(dir("log.txt"));
  ASSERT_EQ(vorbench("run h90 --trials 5 --no-plots --save-state --out " + dir("first")), 0)
      << slurp(dir("log.txt"));
  ASSERT_EQ(vorbench("run h90 --trials 5 --no-plots --load-state " + dir("first") + " --out " +
                     dir("second")),
            0)
      << slurp(dir("log.txt"));
  const auto whole = lines(dir("whole/trials.csv")), continued = lines(dir("second/trials.csv"));
  ASSERT_EQ(whole.size(), 11u);
  ASSERT_EQ(continued.size(), 6u);
  for (int n = 1; n <= 5; ++n) EXPECT_EQ(continued[n], whole[n + 5]);
  for (const char* f : {"weights_pfpc_end.npy", "weights_mfvn_end.npy"})
    EXPECT_TRUE(slurp(dir("second/") + f) == slurp(dir("whole/") + f)) << f;
}

TEST_F(StateCliTest, ATruncatedStateIsRefusedNamingTheFile) {
  ASSERT_EQ(vorbench("run h30 --trials 1 --no-plots --save-state --out " + dir("first")), 0);
  const std::string bytes = slurp(dir("first/state_end.bin"));
  rewrite(dir("cut.bin"), bytes.substr(0, bytes.size() / 3));
  EXPECT_NE(vorbench("run h30 --trials 1 --no-plots --load-state " + dir("cut.bin") + " --out " +
                     dir("out")),
            0);
  const std::string log = slurp(dir("log.txt"));
  EXPECT_NE(log.find("state file " + dir("cut.bin")), std::string::npos) << log;
  EXPECT_NE(log.find("truncated"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir("out")));
}

}  // namespace
}  // namespace vorbench::experiment
