// `vorbench paradigm` and `vorbench sweep-frequency` on the built binary (VORBENCH_BINARY): a
// short two-block paradigm writes a run directory per block and its table and figure; with both
// plasticity rules off the gain stays near zero; a 3-frequency, 1-trial sweep writes its table
// and figure.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

namespace fs = std::filesystem;

class ParadigmCliTest : public test::ScratchDirTest {
 protected:
  int vorbench(const std::string& args) const { return run_logged(VORBENCH_BINARY, args); }
  std::vector<std::vector<std::string>> csv(const std::string& path) const {
    return csv_rows(slurp(path));
  }
  static bool is_png(const std::string& path) { return slurp(path).rfind("\x89PNG", 0) == 0; }
};

TEST_F(ParadigmCliTest, AShortParadigmWritesEveryFile) {
  rewrite(dir("p.yaml"),
          "name: short\nscenario: h90\nblocks:\n  - trials: 20\n    visual_gain: 1\n"
          "  - trials: 20\n    visual_gain: 0.5\n    name: down\n");
  ASSERT_EQ(vorbench("paradigm " + dir("p.yaml") + " --out " + dir("out")), 0)
      << slurp(dir("log.txt"));
  for (const char* f : {"paradigm.csv", "paradigm.md", "paradigm.png", "01_block1/trials.csv",
                        "01_block1/state_end.bin", "02_down/trials.csv", "02_down/state_end.bin",
                        "02_down/mae.png", "02_down/summary.json"})
    EXPECT_TRUE(fs::exists(dir("out/") + f)) << f;
  EXPECT_TRUE(is_png(dir("out/paradigm.png")));
  const auto rows = csv(dir("out/paradigm.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0][0], "block");
  EXPECT_EQ(rows[2][1], "down");
  EXPECT_EQ(rows[2][3], "21");  // the second block's trials go on from the first's
  EXPECT_EQ(rows[2][5], "0.5");
  // The second block continued the first's state: its trials.csv counts on.
  EXPECT_EQ(slurp(dir("out/02_down/trials.csv")).find("\n21,") != std::string::npos, true);
  EXPECT_NE(slurp(dir("log.txt")).find("ETA"), std::string::npos);
  // The same folder again is refused without --force.
  EXPECT_NE(vorbench("paradigm " + dir("p.yaml") + " --no-plots --out " + dir("out")), 0);
  EXPECT_NE(slurp(dir("log.txt")).find("Fix: give another --out, or --force"), std::string::npos);
}

TEST_F(ParadigmCliTest, WithoutPlasticityTheGainStaysNearZero) {
  rewrite(dir("p.yaml"),
          "name: off\nscenario: h90\nblocks:\n  - trials: 15\n    learning: false\n"
          "  - trials: 15\n    visual_gain: 2\n    learning: false\n");
  ASSERT_EQ(vorbench("paradigm " + dir("p.yaml") + " --no-plots --out " + dir("out")), 0)
      << slurp(dir("log.txt"));
  for (const std::string block : {"01_block1", "02_block2"}) {
    const auto rows = csv(dir("out/" + block + "/trials.csv"));
    ASSERT_EQ(rows.size(), 16u);
    for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_LE(std::stod(rows[i][2]), 0.1) << block;
  }
}

TEST_F(ParadigmCliTest, AThreeFrequencySweepWritesTheBodeTableAndFigure) {
  ASSERT_EQ(vorbench("run h90 --trials 10 --no-plots --save-state --out " + dir("trained")), 0)
      << slurp(dir("log.txt"));
  ASSERT_EQ(vorbench("sweep-frequency --state " + dir("trained") +
                     " --compare-untrained --frequencies 0.2,1,3 --trials-per-frequency 1 "
                     "--settle-s 2 --out " +
                     dir("bode")),
            0)
      << slurp(dir("log.txt"));
  for (const char* f : {"bode.csv", "bode.md", "bode.png"})
    EXPECT_TRUE(fs::exists(dir("bode/") + f)) << f;
  EXPECT_TRUE(is_png(dir("bode/bode.png")));
  const auto rows = csv(dir("bode/bode.csv"));
  ASSERT_EQ(rows.size(), 7u);  // header + 2 conditions x 3 frequencies
  EXPECT_EQ(rows[1][0], "untrained");
  EXPECT_EQ(rows[4][0], "trained");
  // 30 deg/s at 0.2 Hz swings the head +-23.9 deg: within the neck; 1 trial measured.
  EXPECT_EQ(rows[1][2], "0.2");
  EXPECT_EQ(rows[1][4], "0");
  EXPECT_EQ(rows[1][7], "1");
  EXPECT_NE(slurp(dir("bode/bode.md")).find("| trained | 3 |"), std::string::npos);
}

TEST_F(ParadigmCliTest, TheSweepLowersThePeakWhereTheNeckNeedsIt) {
  ASSERT_EQ(vorbench("sweep-frequency --frequencies 0.1 --trials-per-frequency 1 --settle-s 0 "
                     "--no-plots --out " +
                     dir("bode")),
            0)
      << slurp(dir("log.txt"));
  const auto rows = csv(dir("bode/bode.csv"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1][4], "1");  // lowered
  EXPECT_NEAR(std::stod(rows[1][3]), 0.95 * 45 * 2 * 3.14159265 * 0.1, 1e-3);
  EXPECT_NE(slurp(dir("bode/bode.md")).find(" *"), std::string::npos);
}

}  // namespace
}  // namespace vorbench::experiment
