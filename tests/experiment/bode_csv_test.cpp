// bode.csv (experiment/frequency_sweep.h): what bode_csv writes read_bode_csv reads back, and a
// damaged file refused with the file, the line and the fix.
#include <gtest/gtest.h>

#include <cmath>

#include "experiment/frequency_sweep.h"
#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

class BodeCsvTest : public test::ScratchDirTest {
 protected:
  static std::vector<BodePoint> points() {
    BodePoint a;
    a.condition = "untrained";
    a.frequency_hz = 0.1;
    a.peak_velocity_deg_s = 26.861944;
    a.peak_lowered = true;
    a.head_amplitude_deg = 42.75;
    a.settle_trials = 6;
    a.measured_trials = 3;
    a.gain = 0.0123456;
    a.gain_sd = 0.001;
    a.phase_deg = 181.5;
    a.eye_lead_deg = 1.5;
    a.gain_last = 0.0125;
    a.phase_last_deg = 179.25;
    a.run_dir = "untrained/f_0.1Hz";
    BodePoint b = a;
    b.condition = "h90_trained";
    b.state = "/tmp/a,b/h90_trained";  // a comma in the path: written as ';'
    b.frequency_hz = 2;
    b.peak_lowered = false;
    b.run_dir = "h90_trained/f_2Hz";
    return {a, b};
  }
  // The RunFileError reading `text` as bode.csv gives ("" if none).
  std::string error(const std::string& text, int* line = nullptr) {
    rewrite(dir("bode.csv"), text);
    try {
      read_bode_csv(dir("bode.csv"));
    } catch (const RunFileError& e) {
      if (line) *line = e.line();
      return e.what();
    }
    return "";
  }
};

TEST_F(BodeCsvTest, ReadsBackWhatTheSweepWrites) {
  const std::vector<BodePoint> written = points();
  rewrite(dir("bode.csv"), bode_csv(written));
  const std::vector<BodePoint> read = read_bode_csv(root().string());  // the folder also works
  ASSERT_EQ(read.size(), 2u);
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].condition, written[i].condition);
    EXPECT_EQ(read[i].run_dir, written[i].run_dir);
    EXPECT_EQ(read[i].peak_lowered, written[i].peak_lowered);
    EXPECT_EQ(read[i].settle_trials, 6);
    EXPECT_EQ(read[i].measured_trials, 3);
    EXPECT_EQ(read[i].frequency_hz, written[i].frequency_hz);
    EXPECT_NEAR(read[i].peak_velocity_deg_s, 26.8619, 1e-4);  // 6 significant digits
    EXPECT_EQ(read[i].gain, 0.0123456);
    EXPECT_EQ(read[i].phase_last_deg, 179.25);
  }
  EXPECT_EQ(read[0].state, "");
  EXPECT_EQ(read[1].state, "/tmp/a;b/h90_trained");
  rewrite(dir("header_only.csv"), bode_csv({}));  // a sweep stopped before its first point
  EXPECT_TRUE(read_bode_csv(dir("header_only.csv")).empty());
}

TEST_F(BodeCsvTest, ADamagedFileNamesTheFileLineAndFix) {
  const std::string good = bode_csv(points());
  const std::string file = dir("bode.csv");
  int line = 0;
  std::string e = error(good.substr(0, good.size() - 1), &line);
  EXPECT_NE(e.find(file + ":3: truncated"), std::string::npos) << e;
  EXPECT_NE(e.find("vorbench sweep-frequency"), std::string::npos) << e;
  std::string bad = good;
  bad.replace(bad.find("0.0123456"), 9, "abc");
  e = error(bad, &line);
  EXPECT_EQ(line, 2);
  EXPECT_NE(e.find(":2: column 'gain' has 'abc', not a number. Fix:"), std::string::npos) << e;
  e = error("condition,state\nx,y\n");
  EXPECT_NE(e.find(file + ":1: header is 'condition,state'"), std::string::npos) << e;
  bad = good;
  bad.replace(bad.find(",1,42.75,"), 9, ",2,42.75,");
  e = error(bad);
  EXPECT_NE(e.find(":2: peak_lowered is 2, not 0 or 1. Fix:"), std::string::npos) << e;
  bad = good;
  bad.replace(bad.find(",6,3,"), 5, ",6,0,");
  e = error(bad);
  EXPECT_NE(e.find(":2: column 'measured_trials' is '0', not a whole number >= 1"),
            std::string::npos)
      << e;
  e = error("");
  EXPECT_NE(e.find(file + ": empty file"), std::string::npos) << e;
}

}  // namespace
}  // namespace vorbench::experiment
