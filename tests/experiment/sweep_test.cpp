// Sweeps (experiment/sweep.h, `vorbench sweep` on the built binary VORBENCH_BINARY): a SPEC of
// 2 scenarios x 3 values x 2 seeds (5 trials) expands into 12 runs in order, with readable
// unique directory names and each run's config hash equal to the FNV-1a of the config.yaml that
// `vorbench run` writes for the same options; the local executor runs them; started again it
// skips the complete runs and runs the failed, killed and missing ones again (to the same bytes);
// the report's rows and aggregates agree with the runs' own summary.json. A SPEC of a two-block
// paradigm x 2 values x 2 seeds runs a paradigm per line, resumes half-written ones, and reports
// a row per block that agrees with the block's own summary.json and trials.csv.
#include "experiment/sweep.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <thread>

#include "engine/state_io.h"
#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

namespace fs = std::filesystem;

const char* const kSpec =
    "name: small\nscenarios: [h30, h150]\ntrials: 5\nseeds: [1, 2]\n"
    "grid:\n  calibration.teaching_w_nS: [0.1, 0.2, 0.3]\n";

class SweepTest : public test::ScratchDirTest {
 protected:
  std::string scenarios() const { return std::string(VORBENCH_SOURCE_DIR) + "/scenarios"; }
  int vorbench(const std::string& args) const {
    const std::string cmd =
        std::string("'") + VORBENCH_BINARY + "' " + args + " > '" + dir("log.txt") + "' 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  static std::vector<std::vector<std::string>> csv(const std::string& text) {
    return csv_rows(text);
  }
  static std::string fnv_hex(const std::string& text) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx",
                  static_cast<unsigned long long>(vorbench::fnv1a(text.data(), text.size())));
    return buf;
  }
};

TEST_F(SweepTest, ExpandsScenariosTimesValuesTimesSeedsInOrder) {
  rewrite(dir("spec.yaml"), kSpec);
  const SweepSpec spec = load_sweep_spec(dir("spec.yaml"), scenarios());
  const std::vector<SweepRun> runs = expand_sweep(spec, scenarios());
  ASSERT_EQ(runs.size(), 12u);
  EXPECT_EQ(runs[0].dir, "0000_h30_teaching_w_nS=0.1_seed1");
  EXPECT_EQ(runs[1].dir, "0001_h30_teaching_w_nS=0.1_seed2");
  EXPECT_EQ(runs[2].dir, "0002_h30_teaching_w_nS=0.2_seed1");
  EXPECT_EQ(runs[11].dir, "0011_h150_teaching_w_nS=0.3_seed2");
  EXPECT_EQ(runs[7].scenario, "h150");
  EXPECT_EQ(runs[7].seed, 2u);
  EXPECT_EQ(runs[7].sets, (std::vector<std::string>{"trials=5", "calibration.teaching_w_nS=0.1"}));
  std::set<std::string> hashes, dirs;
  for (const auto& r : runs) hashes.insert(r.config_hash), dirs.insert(r.dir);
  EXPECT_EQ(hashes.size(), 12u);  // every run resolves to another configuration
  EXPECT_EQ(dirs.size(), 12u);

  // The hash is the one of the config.yaml a plain `vorbench run` writes for the same options.
  ASSERT_EQ(vorbench("run h150 --trials 5 --seed 2 --set calibration.teaching_w_nS=0.1 --no-plots "
                     "--out " +
                     dir("plain")),
            0)
      << slurp(dir("log.txt"));
  EXPECT_EQ(fnv_hex(slurp(dir("plain/config.yaml"))), runs[7].config_hash);

  // The manifest reads back to the same runs.
  fs::create_directories(dir("sweep"));
  const SweepManifest m = prepare_sweep(spec, scenarios(), dir("sweep"));
  ASSERT_EQ(m.runs.size(), 12u);
  EXPECT_EQ(m.keys, std::vector<std::string>{"calibration.teaching_w_nS"});
  EXPECT_EQ(m.runs[7].sets, runs[7].sets);
  EXPECT_EQ(m.runs[7].config_hash, runs[7].config_hash);
  EXPECT_EQ(m.runs[11].swept[0].second, "0.3");
}

TEST_F(SweepTest, ZipsVaryTogetherAndSharedLastPartsKeepTheirFullKey) {
  rewrite(dir("spec.yaml"),
          "scenarios: [h30]\nseeds: {first: 5, count: 2}\n"
          "grid:\n  calibration.teaching_w_nS: [0.1, 0.2]\n"
          "zip:\n  network.vn.v_threshold_mV: [-50, -52]\n  network.pc.v_threshold_mV: [-50, "
          "-51]\n");
  const SweepSpec spec = load_sweep_spec(dir("spec.yaml"), scenarios());
  const std::vector<SweepRun> runs = expand_sweep(spec, scenarios());
  ASSERT_EQ(runs.size(), 8u);  // 2 grid values x 2 zip pairs x 2 seeds
  EXPECT_EQ(runs[0].seed, 5u);
  EXPECT_EQ(runs[1].seed, 6u);
  EXPECT_EQ(
      runs[2].dir,
      "0002_h30_teaching_w_nS=0.1_network.vn.v_threshold_mV=-52_network.pc.v_threshold_mV=-51_"
      "seed5");
}

TEST_F(SweepTest, BadSpecsNameTheFileLineKeyAndFix) {
  struct Case {
    const char* text;
    const char* expect;
  } cases[] = {
      {"scenarios: [h30]\nseeds: [1]\ngrid:\n  calibration.teaching_w_nz: [1]\n", "spec.yaml:4"},
      {"scenarios: [h30]\nseeds: [1]\ngrid:\n  calibration.teaching_w_nS: [0.1, -3]\n",
       "calibration.teaching_w_nS"},
      {"scenarios: [h30]\nseeds: [1]\nzip:\n  calibration.teaching_w_nS: [0.1, 0.2]\n"
       "  calibration.pc_pf_gain_spread: [0.1]\n",
       "Fix: give every zip key as many values"},
      {"scenarios: [h31]\nseeds: [1]\n", "'h31' does not load"},
      {"scenarios: [h30]\nseeds: [1, 1]\n", "given twice"},
      {"scenarios: [h30]\nseeds: [1]\ngrid:\n  seed: [1, 2]\n", "seeds: gives the seeds"},
      {"scenarios: [h30]\nseed: [1]\n", "did you mean 'seeds'"},
  };
  for (const auto& c : cases) {
    rewrite(dir("spec.yaml"), c.text);
    try {
      load_sweep_spec(dir("spec.yaml"), scenarios());
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("spec.yaml"), std::string::npos) << e.what();
    }
  }
}

TEST_F(SweepTest, ResumeSkipsCompleteRunsAndRerunsTheOthersToTheSameBytes) {
  rewrite(dir("spec.yaml"), kSpec);
  const std::string out = dir("sweep");
  ASSERT_EQ(vorbench("sweep " + dir("spec.yaml") + " --out " + out + " --jobs 2"), 0)
      << slurp(dir("log.txt"));
  const SweepManifest m = read_manifest(out);
  ASSERT_EQ(m.runs.size(), 12u);
  for (const auto& r : m.runs)
    EXPECT_EQ(sweep_run_state(sweep_run_dir(out, r)), SweepRunState::kDone) << r.dir;
  const std::string first_csv = slurp(out + "/sweep.csv");
  const std::string d1 = sweep_run_dir(out, m.runs[1]), d4 = sweep_run_dir(out, m.runs[4]),
                    d9 = sweep_run_dir(out, m.runs[9]);
  const std::string trials4 = slurp(d4 + "/trials.csv"), trials9 = slurp(d9 + "/trials.csv");
  const std::string summary1 = slurp(d1 + "/summary.json");
  const auto mtime1 = fs::last_write_time(d1 + "/summary.json");

  // Run 4 killed mid-run (RUNNING back, no writer), run 9 never started, run 6 failed.
  rewrite(d4 + "/RUNNING", slurp(d4 + "/summary.json"));
  fs::remove_all(d9);
  const std::string d6 = sweep_run_dir(out, m.runs[6]);
  std::string s6 = slurp(d6 + "/summary.json");
  s6.insert(s6.rfind('}'), ",\n  \"error\": \"injected\"\n");
  rewrite(d6 + "/summary.json", s6);
  ASSERT_EQ(vorbench("sweep status " + out), 0);
  EXPECT_NE(slurp(dir("log.txt")).find("12 runs: done 9 running 0 failed 2 pending 1"),
            std::string::npos)
      << slurp(dir("log.txt"));
  ASSERT_EQ(vorbench("sweep report " + out), 0) << slurp(dir("log.txt"));
  const auto partial = csv(slurp(out + "/sweep.csv"));
  EXPECT_EQ(partial[5][2], "failed");
  EXPECT_EQ(partial[10][2], "pending");
  EXPECT_EQ(partial[10][5], "");  // no metrics of a run that is not complete
  EXPECT_NE(slurp(out + "/sweep.md").find("## Not complete (3)"), std::string::npos);

  ASSERT_EQ(vorbench("sweep " + dir("spec.yaml") + " --out " + out + " --jobs 2"), 0)
      << slurp(dir("log.txt"));
  EXPECT_NE(slurp(dir("log.txt")).find("12 runs, 9 complete (skipped), 3 to run"),
            std::string::npos)
      << slurp(dir("log.txt"));
  EXPECT_EQ(slurp(d1 + "/summary.json"), summary1);  // left as it was
  EXPECT_EQ(fs::last_write_time(d1 + "/summary.json"), mtime1);
  EXPECT_EQ(slurp(d4 + "/trials.csv"), trials4);  // same seed, same bytes
  EXPECT_EQ(slurp(d9 + "/trials.csv"), trials9);
  EXPECT_EQ(slurp(out + "/sweep.csv"), first_csv);

  // Another SPEC into the same folder is refused, naming the manifest's line.
  std::string other = kSpec;
  other.replace(other.find("0.3]"), 4, "0.4]");
  rewrite(dir("other.yaml"), other);
  EXPECT_EQ(vorbench("sweep " + dir("other.yaml") + " --out " + out), 1);
  EXPECT_NE(slurp(dir("log.txt")).find("manifest.tsv:6: holds another sweep"), std::string::npos)
      << slurp(dir("log.txt"));
}

TEST_F(SweepTest, TheReportAgreesWithTheRunsSummaries) {
  rewrite(dir("spec.yaml"), kSpec);
  const std::string out = dir("sweep");
  ASSERT_EQ(vorbench("sweep " + dir("spec.yaml") + " --out " + out + " --jobs 2"), 0)
      << slurp(dir("log.txt"));
  const SweepManifest m = read_manifest(out);
  const auto rows = csv(slurp(out + "/sweep.csv"));
  ASSERT_EQ(rows.size(), 13u);
  EXPECT_EQ(rows[0][4], "calibration.teaching_w_nS");
  double ratio_sum = 0;  // h150 at 0.2, over its two seeds
  for (std::size_t i = 0; i < m.runs.size(); ++i) {
    RunStatus status;
    const RunSummary s = read_run_summary(sweep_run_dir(out, m.runs[i]), &status);
    const auto& row = rows[i + 1];
    EXPECT_EQ(row[1], s.scenario);
    EXPECT_EQ(row[3], s.seed);
    EXPECT_NEAR(std::stod(row[5]), s.first->mae_deg_s, 1e-6 * s.first->mae_deg_s);
    EXPECT_NEAR(std::stod(row[8]), s.last->gain, 1e-8);
    const double ratio = s.last->mae_deg_s / s.first->mae_deg_s;
    EXPECT_NEAR(std::stod(row[7]), ratio, 1e-8);
    if (s.scenario == "h150" && row[4] == "0.2") ratio_sum += ratio;
  }
  // The reader of sweep.csv (what the Python package's Sweep.table() gives) gives the file's
  // fields; the text the report writes is the file's bytes; a file cut short names its line.
  const SweepTable table = read_sweep_table(out);
  ASSERT_EQ(table.rows.size(), m.runs.size());
  for (std::size_t i = 0; i < m.runs.size(); ++i) {
    const auto& row = rows[i + 1];
    EXPECT_EQ(table.rows[i].status, row[2]);
    EXPECT_EQ(table.rows[i].swept, std::vector<std::string>{row[4]});
    for (int k = 0; k < kSweepCsvMetricCount; ++k)
      EXPECT_EQ(table.rows[i].metrics[k], std::stod(row[5 + static_cast<std::size_t>(k)]));
    EXPECT_EQ(table.rows[i].run_dir, m.runs[i].dir);
  }
  EXPECT_EQ(sweep_csv(out), slurp(out + "/sweep.csv"));
  const std::string text = slurp(out + "/sweep.csv");
  try {
    parse_sweep_csv(text.substr(0, text.rfind('\n', text.size() - 2) + 1), "cut.csv", m);
    ADD_FAILURE() << "a sweep.csv without its last row was read";
  } catch (const RunFileError& e) {
    EXPECT_EQ(e.line(), 12) << e.what();
    EXPECT_NE(std::string(e.what()).find("has 11 rows, the manifest 12 runs"), std::string::npos)
        << e.what();
  }
  // sweep.md: 6 points (2 scenarios x 3 values) over 2 seeds; the mean of h150 at 0.2.
  const std::string md = slurp(out + "/sweep.md");
  char mean[64];
  std::snprintf(mean, sizeof mean, "| h150 | 0.2 | 2 | %.3g +- ", ratio_sum / 2);
  EXPECT_NE(md.find(mean), std::string::npos) << mean << "\n" << md;
  EXPECT_NE(md.find("12 of 12 runs complete"), std::string::npos);
  for (const char* png : {"sweep_mae_ratio.png", "sweep_gain_last.png", "sweep_cf_last_hz.png"})
    EXPECT_EQ(slurp(out + "/" + png).rfind("\x89PNG", 0), 0u) << png;
}

TEST_F(SweepTest, AnInterruptedLocalSweepStopsItsRunsAndResumes) {
  rewrite(dir("spec.yaml"), kSpec);
  const std::string out = dir("sweep");
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string log = dir("interrupted.txt");
    if (!std::freopen(log.c_str(), "w", stderr) || !std::freopen(log.c_str(), "a", stdout))
      ::_exit(126);
    ::execl(VORBENCH_BINARY, "vorbench", "sweep", dir("spec.yaml").c_str(), "--out", out.c_str(),
            "--jobs", "1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ASSERT_GT(pid, 0);
  // SIGINT once the second run is being written.
  const std::string second = out + "/runs/0001_h30_teaching_w_nS=0.1_seed2/RUNNING";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(second) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(fs::exists(second)) << slurp(dir("interrupted.txt"));
  ::kill(pid, SIGINT);
  int status = 0;
  pid_t done = 0;
  while ((done = ::waitpid(pid, &status, WNOHANG)) == 0 &&
         std::chrono::steady_clock::now() < deadline + std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (done == 0) ::kill(pid, SIGKILL), ::waitpid(pid, &status, 0);
  ASSERT_EQ(done, pid) << "the sweep did not end after SIGINT";
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGINT) << slurp(dir("interrupted.txt"));
  EXPECT_NE(slurp(dir("interrupted.txt")).find("to resume it"), std::string::npos);
  ASSERT_EQ(vorbench("sweep status " + out), 0);
  const std::string status_text = slurp(dir("log.txt"));
  EXPECT_NE(status_text.find("running 0"), std::string::npos) << status_text;
  EXPECT_EQ(status_text.find("pending 0"), std::string::npos) << status_text;  // not all started
  ASSERT_EQ(vorbench("sweep " + dir("spec.yaml") + " --out " + out + " --jobs 2"), 0)
      << slurp(dir("log.txt"));
  ASSERT_EQ(vorbench("sweep status " + out), 0);
  EXPECT_NE(slurp(dir("log.txt")).find("12 runs: done 12 running 0 failed 0 pending 0"),
            std::string::npos)
      << slurp(dir("log.txt"));
}

TEST_F(SweepTest, ATaskRefusesARunWhoseConfigurationChangedSinceTheExpansion) {
  fs::copy_file(std::string(VORBENCH_SOURCE_DIR) + "/scenarios/h30.yaml", dir("mine.yaml"));
  rewrite(dir("spec.yaml"), "scenarios: [mine.yaml]\ntrials: 3\nseeds: [1]\n");
  const std::string out = dir("sweep");
  fs::create_directories(out);
  const SweepSpec spec = load_sweep_spec(dir("spec.yaml"), scenarios());
  prepare_sweep(spec, scenarios(), out);
  std::string text = slurp(dir("mine.yaml"));
  text.replace(text.find("peak_velocity_deg_s: 30"), 23, "peak_velocity_deg_s: 20");
  rewrite(dir("mine.yaml"), text);
  EXPECT_EQ(vorbench("sweep task " + out + " 0"), 1);
  EXPECT_NE(slurp(dir("log.txt")).find("the manifest says"), std::string::npos)
      << slurp(dir("log.txt"));
  EXPECT_FALSE(fs::exists(out + "/runs/" + read_manifest(out).runs[0].dir + "/summary.json"));
}

TEST_F(SweepTest, SlurmArraySpecsAndDryRunScripts) {
  EXPECT_EQ(slurm_array_spec({0, 1, 2, 3}, 0), "0-3");
  EXPECT_EQ(slurm_array_spec({0, 1, 2, 3, 7, 9, 10, 11}, 2), "0-3,7,9-11%2");
  EXPECT_EQ(slurm_array_spec({5}, 1), "5%1");
  rewrite(dir("spec.yaml"),
          std::string(kSpec) +
              "slurm:\n  partition: short\n  mem: 1G\n  max_parallel: 3\n  extra: [--qos=low]\n");
  ASSERT_EQ(vorbench("sweep " + dir("spec.yaml") + " --out " + dir("s") +
                     " --executor slurm --dry-run --time 00:10:00 --account lab"),
            0)
      << slurp(dir("log.txt"));
  const std::string array = slurp(dir("s/slurm/array.sbatch"));
  for (const char* line :
       {"#SBATCH --array=0-11%3\n", "#SBATCH --partition=short\n", "#SBATCH --mem=1G\n",
        "#SBATCH --time=00:10:00\n", "#SBATCH --account=lab\n", "#SBATCH --qos=low\n",
        " sweep task '", "\"$SLURM_ARRAY_TASK_ID\""})
    EXPECT_NE(array.find(line), std::string::npos) << line << "\n" << array;
  EXPECT_NE(slurp(dir("s/slurm/submit.sh")).find("--dependency=afterany:"), std::string::npos);
  EXPECT_NE(slurp(dir("s/slurm/gather.sbatch")).find(" sweep report '"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir("s/slurm/jobs")));  // nothing submitted
}

// A paradigm of two 4-trial blocks (G = 1, then 0.5), from a fresh network.
const char* const kTinyParadigm =
    "name: tiny\nscenario: h90\ncriterion: 0.5\ncriterion_trials: 2\nblocks:\n"
    "  - trials: 4\n    name: train\n  - trials: 4\n    name: down\n    visual_gain: 0.5\n";
const char* const kParadigmSpec =
    "name: psmall\nparadigms: [tiny.yaml]\nseeds: [1, 2]\n"
    "grid:\n  calibration.teaching_w_nS: [0.1, 0.2]\n";

TEST_F(SweepTest, ExpandsAParadigmSpecIntoNamedHashedLines) {
  rewrite(dir("tiny.yaml"), kTinyParadigm);
  rewrite(dir("spec.yaml"), kParadigmSpec);
  const SweepSpec spec = load_sweep_spec(dir("spec.yaml"), scenarios());
  const std::vector<SweepRun> runs = expand_sweep(spec, scenarios());
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].dir, "0000_tiny_teaching_w_nS=0.1_seed1");
  EXPECT_EQ(runs[3].dir, "0003_tiny_teaching_w_nS=0.2_seed2");
  EXPECT_EQ(runs[2].paradigm, fs::absolute(dir("tiny.yaml")).lexically_normal().string());
  EXPECT_EQ(fs::path(runs[2].scenario).filename().string(), "h90.yaml");
  EXPECT_EQ(runs[3].sets, std::vector<std::string>{"calibration.teaching_w_nS=0.2"});
  std::set<std::string> hashes;
  for (const auto& r : runs) hashes.insert(r.config_hash);
  EXPECT_EQ(hashes.size(), 4u);  // each value and each seed: another paradigm run

  // The hash covers what the blocks run: another visual gain in block 2 changes it, the same
  // file again gives it back.
  std::string other = kTinyParadigm;
  other.replace(other.find("visual_gain: 0.5"), 16, "visual_gain: 0.6");
  rewrite(dir("tiny.yaml"), other);
  const auto changed = expand_sweep(load_sweep_spec(dir("spec.yaml"), scenarios()), scenarios());
  for (std::size_t i = 0; i < runs.size(); ++i)
    EXPECT_NE(changed[i].config_hash, runs[i].config_hash) << i;
  rewrite(dir("tiny.yaml"), kTinyParadigm);
  EXPECT_EQ(
      expand_sweep(load_sweep_spec(dir("spec.yaml"), scenarios()), scenarios())[1].config_hash,
      runs[1].config_hash);

  // Scenarios and paradigms together; a paradigm by name (paradigms/NAME.yaml).
  rewrite(dir("both.yaml"), "scenarios: [h30]\nparadigms: [train_down_up]\nseeds: [3]\n");
  const SweepSpec both = load_sweep_spec(dir("both.yaml"), scenarios());
  const auto lines = expand_sweep(both, scenarios());
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].dir, "0000_h30_seed3");
  EXPECT_EQ(lines[0].paradigm, "");
  EXPECT_EQ(lines[1].dir, "0001_train_down_up_seed3");
  EXPECT_EQ(
      lines[1].paradigm,
      (fs::path(VORBENCH_SOURCE_DIR) / "paradigms/train_down_up.yaml").lexically_normal().string());
  fs::create_directories(dir("sweep"));
  const SweepManifest m = prepare_sweep(both, scenarios(), dir("sweep"));
  EXPECT_TRUE(m.paradigms);
  EXPECT_EQ(slurp(dir("sweep/manifest.tsv")).substr(0, 31), "index\tscenario\tparadigm\tseed\tse");
  ASSERT_EQ(m.runs.size(), 2u);
  EXPECT_EQ(m.runs[1].paradigm, lines[1].paradigm);
  EXPECT_EQ(m.runs[1].config_hash, lines[1].config_hash);
  EXPECT_EQ(m.runs[0].paradigm, "");
  EXPECT_EQ(sweep_run_state(dir("sweep"), m.runs[1]), SweepRunState::kPending);
}

// The trials to criterion as paradigm.h defines them, counted here from the gains of trials.csv.
std::string first_run_within(const std::vector<double>& gains, double target, double criterion,
                             int run) {
  int streak = 0;
  for (std::size_t i = 0; i < gains.size(); ++i) {
    streak = std::fabs(gains[i] - target) <= criterion ? streak + 1 : 0;
    if (streak == run) return std::to_string(i + 2 - static_cast<std::size_t>(run));
  }
  return "";
}

TEST_F(SweepTest, AParadigmSweepRunsResumesAndReportsEveryBlock) {
  rewrite(dir("tiny.yaml"), kTinyParadigm);
  rewrite(dir("spec.yaml"), kParadigmSpec);
  const std::string out = dir("sweep");
  ASSERT_EQ(vorbench("sweep " + dir("spec.yaml") + " --out " + out + " --jobs 2"), 0)
      << slurp(dir("log.txt"));
  const SweepManifest m = read_manifest(out);
  ASSERT_EQ(m.runs.size(), 4u);
  ASSERT_EQ(vorbench("sweep status " + out), 0);
  EXPECT_NE(slurp(dir("log.txt")).find("4 runs: done 4 running 0 failed 0 pending 0"),
            std::string::npos)
      << slurp(dir("log.txt"));
  const auto line = [&](int i) { return sweep_run_dir(out, m.runs[static_cast<std::size_t>(i)]); };
  // Every block ran with the line's seed and value; the seed changes the fresh network.
  for (int i = 0; i < 4; ++i)
    for (const char* block : {"/01_train/config.yaml", "/02_down/config.yaml"}) {
      const std::string config = slurp(line(i) + block);
      EXPECT_NE(config.find("\nseed: " + std::to_string(1 + i % 2) + "\n"), std::string::npos)
          << line(i) << block;
      EXPECT_NE(config.find(i < 2 ? "teaching_w_nS: 0.1" : "teaching_w_nS: 0.2"), std::string::npos)
          << line(i) << block;
    }
  EXPECT_NE(slurp(line(0) + "/01_train/trials.csv"), slurp(line(1) + "/01_train/trials.csv"));
  // The block continued the one before it: its trials count on.
  EXPECT_NE(slurp(line(0) + "/02_down/trials.csv").find("\n5,"), std::string::npos);

  // The manifest's hash is the FNV-1a of what the blocks ran: their config.yaml as written,
  // less the second block's load_state (the first block's folder).
  std::string text = "paradigm: tiny\ncriterion: 0.5\ncriterion_trials: 2\n";
  for (const char* block : {"01_train", "02_down"}) {
    std::string config = slurp(line(0) + "/" + block + "/config.yaml");
    const std::size_t at = config.find("\nload_state: ");
    if (std::string(block) == "02_down") {
      ASSERT_NE(at, std::string::npos);
      config.erase(at + 1, config.find('\n', at + 1) - at);
    }
    text += std::string("block: ") + block + "\n" + config;
  }
  EXPECT_EQ(fnv_hex(text), m.runs[0].config_hash);

  // sweep_paradigms.csv: a row per block, against each block's own summary.json and trials.csv.
  const auto rows = csv(slurp(out + "/sweep_paradigms.csv"));
  ASSERT_EQ(rows.size(), 9u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{
                         "index", "paradigm", "seed", "calibration.teaching_w_nS", "block",
                         "block_name", "trials", "visual_gain", "gain_last", "mae_last_deg_s",
                         "trials_to_criterion", "criterion", "run_dir"}));
  double gain_sum = 0;  // block 2 at 0.1, over the two seeds
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    const int i = static_cast<int>((r - 1) / 2);
    const std::string block = r % 2 ? "01_train" : "02_down";
    EXPECT_EQ(row[0], std::to_string(i));
    EXPECT_EQ(row[1], "tiny");
    EXPECT_EQ(row[2], std::to_string(1 + i % 2));
    EXPECT_EQ(row[4], r % 2 ? "1" : "2");
    EXPECT_EQ(row[5], r % 2 ? "train" : "down");
    EXPECT_EQ(row[6], "4");
    EXPECT_EQ(row[7], r % 2 ? "1" : "0.5");
    EXPECT_EQ(row[12], m.runs[static_cast<std::size_t>(i)].dir + "/" + block);
    const YAML::Node summary = YAML::LoadFile(line(i) + "/" + block + "/summary.json");
    EXPECT_FALSE(summary["error"].IsDefined() || summary["status"].IsDefined());  // complete
    EXPECT_NEAR(std::stod(row[8]), summary["last"]["gain"].as<double>(), 1e-8);
    EXPECT_NEAR(std::stod(row[9]), summary["last"]["mae_deg_s"].as<double>(),
                1e-8 * summary["last"]["mae_deg_s"].as<double>());
    const auto trials = csv(slurp(line(i) + "/" + block + "/trials.csv"));
    const std::size_t gain_col =
        std::find(trials[0].begin(), trials[0].end(), "gain") - trials[0].begin();
    ASSERT_LT(gain_col, trials[0].size());
    std::vector<double> gains;
    for (std::size_t t = 1; t < trials.size(); ++t) gains.push_back(std::stod(trials[t][gain_col]));
    ASSERT_EQ(gains.size(), 4u);
    EXPECT_EQ(row[10], first_run_within(gains, r % 2 ? 1.0 : 0.5, 0.5, 2)) << r;
    if (i == 0 || i == 1)
      if (block == "02_down") gain_sum += summary["last"]["gain"].as<double>();
  }
  // sweep.csv: the paradigm lines, done, without metrics; sweep.md: the block's mean.
  const auto lines = csv(slurp(out + "/sweep.csv"));
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0][2], "paradigm");
  EXPECT_EQ(lines[1][1], "h90");
  EXPECT_EQ(lines[1][2], "tiny");
  EXPECT_EQ(lines[1][3], "done");
  EXPECT_EQ(lines[1][6], "");
  const SweepTable table = read_sweep_table(out);
  EXPECT_TRUE(table.paradigms);
  EXPECT_EQ(table.rows[3].paradigm, "tiny");
  const std::string md = slurp(out + "/sweep.md");
  char mean[96];
  std::snprintf(mean, sizeof mean, "| 0.1 | 2 down | 0.5 | 4 | 2 | %.3g +- ", gain_sum / 2);
  EXPECT_NE(md.find("## Paradigm tiny"), std::string::npos) << md;
  EXPECT_NE(md.find(mean), std::string::npos) << mean << "\n" << md;
  EXPECT_EQ(slurp(out + "/sweep_paradigm_gain.png").rfind("\x89PNG", 0), 0u);

  // Started again: nothing to run, the same bytes, nothing rewritten.
  const std::string csv1 = slurp(out + "/sweep.csv"), blocks1 = slurp(out + "/sweep_paradigms.csv");
  const std::string trials2 = slurp(line(2) + "/02_down/trials.csv");
  const std::string trials3 = slurp(line(3) + "/01_train/trials.csv");
  const auto mtime0 = fs::last_write_time(line(0) + "/paradigm.json");
  ASSERT_EQ(vorbench("sweep " + dir("spec.yaml") + " --out " + out + " --jobs 2"), 0)
      << slurp(dir("log.txt"));
  EXPECT_NE(slurp(dir("log.txt")).find("4 runs, 4 complete (skipped), 0 to run"), std::string::npos)
      << slurp(dir("log.txt"));
  EXPECT_EQ(slurp(out + "/sweep.csv"), csv1);
  EXPECT_EQ(slurp(out + "/sweep_paradigms.csv"), blocks1);
  EXPECT_EQ(fs::last_write_time(line(0) + "/paradigm.json"), mtime0);

  // Half written: line 1 without its paradigm.json (killed after its blocks), line 2 killed in
  // its second block (RUNNING back, no writer), line 3 never started.
  fs::remove(line(1) + "/paradigm.json");
  fs::remove(line(2) + "/paradigm.json");
  rewrite(line(2) + "/02_down/RUNNING", slurp(line(2) + "/02_down/summary.json"));
  fs::remove(line(2) + "/02_down/summary.json");
  fs::remove_all(line(3));
  ASSERT_EQ(vorbench("sweep status " + out), 0);
  EXPECT_NE(slurp(dir("log.txt")).find("4 runs: done 1 running 0 failed 2 pending 1"),
            std::string::npos)
      << slurp(dir("log.txt"));
  ASSERT_EQ(vorbench("sweep report " + out), 0) << slurp(dir("log.txt"));
  EXPECT_EQ(csv(slurp(out + "/sweep_paradigms.csv")).size(), 3u);  // line 0's blocks only
  EXPECT_NE(slurp(out + "/sweep.md").find("## Not complete (3)"), std::string::npos);

  // A paradigm that fails (its first block's folder holds a file that is no run's) fails alone.
  fs::create_directories(line(3) + "/01_train");
  rewrite(line(3) + "/01_train/notes.txt", "mine\n");
  EXPECT_EQ(vorbench("sweep " + dir("spec.yaml") + " --out " + out + " --jobs 2"), 1);
  EXPECT_NE(slurp(dir("log.txt")).find("4 runs, 1 complete (skipped), 3 to run"), std::string::npos)
      << slurp(dir("log.txt"));
  EXPECT_NE(slurp(dir("log.txt")).find("run 3 (" + m.runs[3].dir + ") failed"), std::string::npos)
      << slurp(dir("log.txt"));
  EXPECT_NE(slurp(out + "/logs/0003.log").find("notes.txt"), std::string::npos)
      << slurp(out + "/logs/0003.log");
  EXPECT_EQ(YAML::LoadFile(line(3) + "/paradigm.json")["status"].as<std::string>(), "failed");
  ASSERT_EQ(vorbench("sweep status " + out), 0);
  EXPECT_NE(slurp(dir("log.txt")).find("4 runs: done 3 running 0 failed 1 pending 0"),
            std::string::npos)
      << slurp(dir("log.txt"));
  fs::remove(line(3) + "/01_train/notes.txt");
  ASSERT_EQ(vorbench("sweep " + dir("spec.yaml") + " --out " + out + " --jobs 2"), 0)
      << slurp(dir("log.txt"));
  EXPECT_NE(slurp(dir("log.txt")).find("4 runs, 3 complete (skipped), 1 to run"), std::string::npos)
      << slurp(dir("log.txt"));
  EXPECT_EQ(slurp(line(2) + "/02_down/trials.csv"), trials2);  // same seed, same bytes
  EXPECT_EQ(slurp(line(3) + "/01_train/trials.csv"), trials3);
  EXPECT_EQ(slurp(out + "/sweep.csv"), csv1);
  EXPECT_EQ(slurp(out + "/sweep_paradigms.csv"), blocks1);
}

TEST_F(SweepTest, BadParadigmSpecsNameTheFileLineKeyAndFix) {
  rewrite(dir("tiny.yaml"), kTinyParadigm);
  rewrite(dir("bad.yaml"), "name: bad\nscenario: h90\nblocks:\n  - trials: 3\n    gain: 2\n");
  rewrite(dir("stateful.yaml"), std::string(kTinyParadigm) + "state: nowhere\n");
  struct Case {
    const char* text;
    const char* expect;
  } cases[] = {
      {"paradigms: [gain_down_upp]\nseeds: [1]\n", "no paradigm file"},
      {"paradigms: [bad.yaml]\nseeds: [1]\n", "bad.yaml:5"},
      {"paradigms: [tiny.yaml]\ntrials: 5\nseeds: [1]\n", "spec.yaml:2: key 'trials'"},
      {"paradigms: [tiny.yaml]\nseeds: [1]\ngrid:\n  loop.visual_gain: [0.5, 1]\n",
       "is set by paradigm 'tiny'"},
      {"paradigms: [stateful.yaml]\nseeds: [1, 2]\n", "every seed would run the same"},
      {"seeds: [1]\n", "Fix: add `scenarios:` or `paradigms:`"},
  };
  for (const auto& c : cases) {
    rewrite(dir("spec.yaml"), c.text);
    try {
      load_sweep_spec(dir("spec.yaml"), scenarios());
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("spec.yaml"), std::string::npos) << e.what();
    }
  }
  // A paradigm whose state does not exist is refused when the lines are expanded.
  rewrite(dir("spec.yaml"), "paradigms: [stateful.yaml]\nseeds: [1]\n");
  try {
    expand_sweep(load_sweep_spec(dir("spec.yaml"), scenarios()), scenarios());
    ADD_FAILURE() << "a paradigm without its state was expanded";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vorbench::experiment
