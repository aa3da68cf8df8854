// `vorbench bench --against OTHER` on the built binary (VORBENCH_BINARY): against itself the
// results are bit for bit the same and the summary's speed-ups are the ratios of the rounds'
// printed figures; against an engine with another parameter the results are reported different;
// a path that is no executable, or a program that is no vorbench, exits non-zero naming it.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

class BenchAgainstTest : public test::ScratchDirTest {
 protected:
  // Runs `vorbench bench ARGS` (stdout and stderr into DIR/log.txt); returns the exit code.
  int bench(const std::string& args) const { return run_logged(VORBENCH_BINARY, "bench " + args); }
  std::string log() const { return slurp(dir("log.txt")); }
  // An executable shell script NAME with BODY.
  std::string script(const std::string& name, const std::string& body) const {
    const std::string path = dir(name);
    rewrite(path, "#!/bin/sh\n" + body + "\n");
    ::chmod(path.c_str(), 0755);
    return path;
  }
  static constexpr const char* kShort = "--seconds 0.5 --repeat 1 --rounds 2 ";
};

TEST_F(BenchAgainstTest, AgainstItselfTheSameBitsAndTheRatiosOfTheRounds) {
  ASSERT_EQ(bench(std::string(kShort) + "--against " + VORBENCH_BINARY), 0) << log();
  const std::string out = log();
  EXPECT_NE(out.find("same spike counts and mean weights as the other: yes"), std::string::npos)
      << out;
  // The speed-ups again from the rounds' printed least CPU and wall of each side.
  std::vector<double> cpu, wall;
  std::istringstream in(out);
  std::string cpu_line, wall_line;
  for (std::string line; std::getline(in, line);) {
    double oc, ow, tc, tw;
    if (line.rfind("round ", 0) == 0) {
      ASSERT_EQ(
          std::sscanf(line.c_str() + line.find("other cpu"),
                      "other cpu %lf s wall %lf s | this cpu %lf s wall %lf s", &oc, &ow, &tc, &tw),
          4)
          << line;
      cpu.push_back(oc / tc);
      wall.push_back(ow / tw);
    }
    if (line.rfind("cpu_speedup: ", 0) == 0) cpu_line = line;
    if (line.rfind("wall_speedup: ", 0) == 0) wall_line = line;
  }
  ASSERT_EQ(cpu.size(), 2u) << out;
  auto expected = [](const char* name, const std::vector<double>& x) {
    char buf[100];
    std::snprintf(buf, sizeof buf, "%s: %.2f-%.2f (2 of 2 rounds)", name,
                  *std::min_element(x.begin(), x.end()), *std::max_element(x.begin(), x.end()));
    return std::string(buf);
  };
  EXPECT_EQ(cpu_line, expected("cpu_speedup", cpu));
  EXPECT_EQ(wall_line, expected("wall_speedup", wall));
}

TEST_F(BenchAgainstTest, AnEngineWithAnotherInitialWeightIsNotTheSame) {
  const std::string other = script("other.sh", std::string("exec '") + VORBENCH_BINARY +
                                                   "' \"$@\" --set network.pfpc_w_initial_nS=3.5");
  ASSERT_EQ(bench(std::string(kShort) + "--against " + other), 0) << log();
  EXPECT_NE(log().find("same spike counts and mean weights as the other: NO (other: spikes"),
            std::string::npos)
      << log();
}

TEST_F(BenchAgainstTest, APathThatIsNoExecutableIsNamed) {
  EXPECT_NE(bench(std::string(kShort) + "--against " + dir("missing")), 0);
  EXPECT_NE(log().find(dir("missing") + " is not an executable file"), std::string::npos) << log();
}

TEST_F(BenchAgainstTest, AProgramThatIsNoVorbenchIsNamedWithItsOutput) {
  const std::string other = script("other.sh", "echo 'hello from another program'");
  EXPECT_NE(bench(std::string(kShort) + "--against " + other), 0);
  const std::string out = log();
  EXPECT_NE(out.find("the output of " + other + " has no 'wall of N unprofiled passes'"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("hello from another program"), std::string::npos) << out;
}

TEST_F(BenchAgainstTest, RealtimeIsRefused) {
  EXPECT_NE(bench(std::string("--realtime --against ") + VORBENCH_BINARY), 0);
  EXPECT_NE(log().find("--against compares the engine benchmark, not --realtime"),
            std::string::npos)
      << log();
}

}  // namespace
}  // namespace vorbench::experiment
