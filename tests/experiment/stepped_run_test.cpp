// The stepped run (experiment/stepped_run.h, the Python package's Experiment) against
// run_scenario: the same options give the same files byte for byte; the readers of spikes_*.csv
// and realtime.csv read what the writer wrote and name the file and line of a bad row.
#include "experiment/stepped_run.h"

#include <gtest/gtest.h>

#include <string>

#include "experiment/run.h"
#include "experiment/run_dir.h"
#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

class SteppedRunTest : public test::ScratchDirTest {
 protected:
  static RunOptions options(const std::string& out, int trials) {
    RunOptions o;
    o.scenario = "h30";
    o.scenarios_dir = std::string(VORBENCH_SOURCE_DIR) + "/scenarios";
    o.source_dir = VORBENCH_SOURCE_DIR;
    o.trials = trials;
    o.plots = false;
    o.out_dir = out;
    o.sets = {"calibration.teaching_w_nS=0.3"};
    return o;
  }
};

TEST_F(SteppedRunTest, WritesWhatRunScenarioWritesByteForByte) {
  const RunResult r = run_scenario(options(dir("cli"), 3), nullptr);
  ASSERT_TRUE(r.ok) << r.error;
  SteppedRun stepped(options("", 3));
  for (int n = 1; n <= 3; ++n) EXPECT_EQ(stepped.run_trial().trial, n);
  EXPECT_EQ(stepped.trials_csv(), slurp(dir("cli") + "/" + run_file::kTrials));
  stepped.write(dir("stepped"));
  for (const char* f :
       {run_file::kTrials, run_file::kTraceFirst, run_file::kTraceLast, run_file::kSpikesFirst,
        run_file::kSpikesLast, run_file::kWeightsPfpcStart, run_file::kWeightsPfpcEnd,
        run_file::kWeightsMfvnStart, run_file::kWeightsMfvnEnd, run_file::kConfig})
    EXPECT_EQ(slurp(dir("stepped") + "/" + f), slurp(dir("cli") + "/" + f)) << f;
  const RunData read = read_run(dir("stepped"));
  EXPECT_EQ(read.status, RunStatus::kComplete);
  ASSERT_TRUE(read.summary.last.has_value());
  EXPECT_NEAR(read.summary.last->gain, r.last.gain, 1e-9);  // 10 significant digits
  // Its spikes, read back, are the loop's.
  const auto spikes = read_spikes(dir("stepped") + "/" + run_file::kSpikesLast);
  const auto& raster = stepped.loop().raster_last();
  ASSERT_EQ(spikes.size(), raster.size());
  ASSERT_FALSE(spikes.empty());
  for (std::size_t i = 0; i < spikes.size(); i += 97) {
    EXPECT_EQ(spikes[i].population, raster[i].population);
    EXPECT_EQ(spikes[i].neuron, raster[i].neuron);
    EXPECT_NEAR(spikes[i].t_s, raster[i].t_ms * 1e-3, 1e-10);  // written to 10 digits
  }
}

TEST_F(SteppedRunTest, WriteRefusesAnotherNumberOfTrials) {
  SteppedRun stepped(options("", 2));
  stepped.run_trial();
  EXPECT_THROW(stepped.write(dir("short")), std::invalid_argument);
}

TEST_F(SteppedRunTest, BadSpikesAndRealtimeRowsNameTheFileAndLine) {
  const std::string spikes = dir("spikes.csv");
  rewrite(spikes, "t_s,population,neuron\n0.001,PC,3\n0.002,XY,3\n");
  try {
    read_spikes(spikes);
    FAIL() << "accepted an unknown population";
  } catch (const RunFileError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find(spikes + ":3: unknown population 'XY'"), std::string::npos)
        << e.what();
  }
  rewrite(spikes, "t_s,population,neuron\n0.001,PC,200\n");
  EXPECT_THROW(read_spikes(spikes), RunFileError);  // PC has 200 cells: 0..199
  const std::string realtime = dir("realtime.csv");
  rewrite(realtime, "wall_s,st_net_minus_rt_ms,level,speed\n0.5,3,0,1\n0.6,4,5,1\n");
  try {
    read_realtime(realtime);
    FAIL() << "accepted level 5";
  } catch (const RunFileError& e) {
    EXPECT_EQ(e.line(), 3);
  }
  rewrite(realtime, "wall_s,st_net_minus_rt_ms,level,speed\n0.5,3,0,1\n0.6,4,1");
  EXPECT_THROW(read_realtime(realtime), RunFileError);  // truncated: no line end
  rewrite(realtime, "wall_s,st_net_minus_rt_ms,level,speed\n0.5,3,0,1\n0.6,4,1,2\n");
  const auto rows = read_realtime(realtime);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].level, 1);
  EXPECT_EQ(rows[1].speed, 2.0);
}

}  // namespace
}  // namespace vorbench::experiment
