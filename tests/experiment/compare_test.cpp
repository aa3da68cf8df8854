// `vorbench compare` (experiment/compare.h): a run against itself, runs with a known injected gain
// error, delay and weight offset (synthetic, analytic), two real runs of the same seed, and the
// messages for bad input.
#include "experiment/compare.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "common/atomic_file.h"
#include "experiment/run.h"
#include "tests/experiment/synthetic_run.h"
#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

namespace fs = std::filesystem;

class CompareTest : public test::ScratchDirTest {
 protected:
  std::string error_of(const std::string& a, const std::string& b, CompareOptions o = {}) {
    try {
      compare_run_dirs(a, b, o);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(CompareTest, ARunComparedWithItselfHasNoDifferences) {
  test::SyntheticRun run;
  run.write(dir("a"));
  const Comparison c = compare_run_dirs(dir("a"), dir("a"), {});
  EXPECT_FALSE(c.partial);
  ASSERT_EQ(c.trials.size(), 12u);
  for (const DiffStats* s : {&c.mae, &c.gain, &c.phase, &c.cf_rate}) {
    EXPECT_EQ(s->n, 12);
    EXPECT_EQ(s->mean, 0.0);
    EXPECT_EQ(s->std, 0.0);
    EXPECT_EQ(s->max_abs, 0.0);
  }
  EXPECT_EQ(c.pfpc.end.mean, 0.0);
  EXPECT_EQ(c.pfpc.end.std, 0.0);
  EXPECT_EQ(c.mfvn.end.std, 0.0);
  ASSERT_TRUE(c.trace.available);
  EXPECT_EQ(c.trace.head_lag_ms, 0.0);
  EXPECT_EQ(c.trace.eye_lag_ms, 0.0);
  EXPECT_EQ(c.trace.rms_eye_deg_s, 0.0);
  EXPECT_DOUBLE_EQ(c.trace.eye_amplitude_ratio, 1.0);
  EXPECT_TRUE(c.all_pass());
  for (const Verdict& v : c.verdicts) EXPECT_EQ(v.status, "pass") << v.metric;
}

TEST_F(CompareTest, FindsAnInjectedGainErrorDelayAndWeightOffset) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.gain_error = 0.08;
  b.delay_s = 0.020;  // 10 steps of 2 ms
  b.weight_offset_nS = 0.05;
  b.write(dir("b"));
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), {});
  ASSERT_EQ(c.trials.size(), 12u);
  for (int k = 0; k < 12; ++k) {
    // The gain is the first-harmonic amplitude ratio: B's is exactly (1 + e) times A's; the
    // delay turns the phase by -360 f d.
    EXPECT_NEAR(c.trials[k].gain, 0.08 * a.gain(k), 1e-9) << "trial " << k + 1;
    EXPECT_NEAR(c.trials[k].phase_deg, -360.0 * 1.0 * 0.020, 1e-7) << "trial " << k + 1;
    EXPECT_EQ(c.trials[k].cf_rate_hz, 0.0);
  }
  EXPECT_EQ(c.trace.head_lag_ms, 0.0);
  EXPECT_NEAR(c.trace.eye_lag_ms, 20.0, 1e-9);
  EXPECT_NEAR(c.trace.eye_phase_lag_ms, 20.0, 1e-7);
  EXPECT_NEAR(c.trace.eye_amplitude_ratio, 1.08, 1e-9);
  // Half of the end weights moved by 0.05 nS: differences 0.05 or 0, mean 0.025, std 0.025.
  EXPECT_NEAR(c.pfpc.end.mean, 0.025, 1e-6);
  EXPECT_NEAR(c.pfpc.end.std, 0.025, 1e-6);
  EXPECT_NEAR(c.mfvn.end.mean, 0.025, 1e-6);
  EXPECT_EQ(c.pfpc.start.max_abs, 0.0);
  // The verdicts use the tolerances: 20 ms is outside the default 10 ms, inside 25 ms.
  auto status = [](const Comparison& x, const std::string& metric) {
    for (const Verdict& v : x.verdicts)
      if (v.metric == metric) return v.status;
    return std::string("missing");
  };
  EXPECT_EQ(status(c, "last-trial eye delay"), "FAIL");
  EXPECT_EQ(status(c, "CF rate per trial"), "pass");
  CompareOptions loose;
  loose.tolerances.delay_ms = 25.0;
  loose.tolerances.phase_deg = 8.0;
  loose.tolerances.trace_rms_deg_s = 100.0;
  const Comparison l = compare_run_dirs(dir("a"), dir("b"), loose);
  EXPECT_EQ(status(l, "last-trial eye delay"), "pass");
  EXPECT_EQ(status(l, "phase per trial"), "pass");
}

// --trials FROM-TO: the per-trial statistics over those trials only, against the injected
// error worked out for them; a range with no trial is refused with the fix.
TEST_F(CompareTest, ATrialRangeComparesOnlyThoseTrials) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.gain_error = 0.08;
  b.write(dir("b"));
  CompareOptions o;
  o.first_trial = 5;
  o.last_trial = 8;
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), o);
  ASSERT_EQ(c.trials.size(), 4u);
  EXPECT_EQ(c.trials.front().trial, 5);
  EXPECT_EQ(c.gain.n, 4);
  double expected = 0;
  for (int k = 4; k < 8; ++k) expected += 0.08 * a.gain(k) / 4;
  EXPECT_NEAR(c.gain.mean_abs, expected, 1e-9);
  EXPECT_NEAR(c.gain.last, 0.08 * a.gain(7), 1e-9);
  o.first_trial = 20;
  o.last_trial = 30;
  EXPECT_NE(error_of(dir("a"), dir("b"), o).find("selects no trial"), std::string::npos);
}

// A real-time run behind the robot's clock for most of its time says so; one that kept up does
// not (levels 0 and 1 are the network ahead or within its slack, learning on).
TEST(RealtimeWarning, SaysWhenMostOfTheRunWasAtLevelsTwoToFour) {
  EXPECT_EQ(realtime_behind_warning({85.2, 14.8, 0.0, 0.0, 0.009}), "");
  EXPECT_EQ(realtime_behind_warning({30, 25, 20, 20, 5}), "");  // 45 % behind
  const std::string w = realtime_behind_warning({0.001, 0.2, 0.0, 0.5, 99.3});
  EXPECT_NE(w.find("99.8 %"), std::string::npos) << w;
  EXPECT_NE(w.find("a core of its own"), std::string::npos) << w;
}

TEST_F(CompareTest, AFractionalDelayIsFoundWithinASmallPartOfAStep) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.delay_s = 0.0153;  // 7.65 steps
  b.write(dir("b"));
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), {});
  EXPECT_NEAR(c.trace.eye_lag_ms, 15.3, 0.2);
  EXPECT_NEAR(c.trace.eye_phase_lag_ms, 15.3, 1e-6);
}

TEST_F(CompareTest, TimeAlignmentRemovesAHeadDelay) {
  // Everything of B (head and eye) 30 ms late: aligned on the head, the eye has no lag of its own.
  test::SyntheticRun a;
  a.write(dir("a"));
  RunData ra = read_run(dir("a"));
  RunData rb = ra;
  const int shift = 15;
  for (auto* v :
       {&rb.trace_last.head_vel_deg_s, &rb.trace_last.eye_vel_deg_s, &rb.trace_last.error_deg_s}) {
    std::vector<double> d(v->size());
    for (std::size_t k = 0; k < v->size(); ++k) d[(k + shift) % v->size()] = (*v)[k];
    *v = d;
  }
  const Comparison c = compare_runs(ra, rb, {});
  EXPECT_NEAR(c.trace.head_lag_ms, 30.0, 1e-9);
  EXPECT_NEAR(c.trace.eye_lag_ms, 0.0, 1e-9);
  EXPECT_NEAR(c.trace.rms_eye_deg_s, 0.0, 1e-9);
  EXPECT_GT(c.trace.rms_eye_unaligned_deg_s, 1.0);
}

TEST_F(CompareTest, TracesOnDifferentGridsAreResampled) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.step_s = 0.005;  // 200 samples a trial instead of 500
  b.delay_s = 0.01;
  b.write(dir("b"));
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), {});
  EXPECT_TRUE(c.trace.resampled);
  EXPECT_EQ(c.trace.samples, 500);
  EXPECT_NEAR(c.trace.head_lag_ms, 0.0, 0.05);
  EXPECT_NEAR(c.trace.eye_lag_ms, 10.0, 0.3);
  EXPECT_NEAR(c.trace.eye_phase_lag_ms, 10.0, 0.05);
  EXPECT_NEAR(c.trace.eye_amplitude_ratio, 1.0, 1e-3);
  // The per-trial metrics do not depend on the grid: only the delay's phase remains.
  EXPECT_NEAR(c.gain.max_abs, 0.0, 1e-9);
  EXPECT_NEAR(c.phase.mean, -3.6, 1e-7);
}

TEST_F(CompareTest, RefusesDifferentScenariosAndSchemasUnlessForced) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.scenario = "h90";
  b.peak_deg_s = 90;
  b.write(dir("b"));
  const std::string e = error_of(dir("a"), dir("b"));
  EXPECT_NE(e.find("different scenarios"), std::string::npos) << e;
  EXPECT_NE(e.find("h90"), std::string::npos) << e;
  EXPECT_NE(e.find("--force"), std::string::npos) << e;
  CompareOptions force;
  force.force = true;
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), force);
  ASSERT_FALSE(c.notes.empty());
  EXPECT_NE(c.notes[0].find("forced"), std::string::npos);

  test::SyntheticRun v2 = a;
  v2.schema_version = 2;
  v2.write(dir("v2"));
  const std::string s = error_of(dir("a"), dir("v2"));
  EXPECT_NE(s.find("schema versions differ"), std::string::npos) << s;
  EXPECT_NE(s.find("--force"), std::string::npos) << s;
}

TEST_F(CompareTest, DifferentTrialCountsArePartialAndNotPadded) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.trials = 7;
  b.write(dir("b"));
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), {});
  EXPECT_TRUE(c.partial);
  EXPECT_EQ(c.trials.size(), 7u);
  EXPECT_EQ(c.mae.n, 7);
  ASSERT_FALSE(c.notes.empty());
  const std::string& note = c.notes.back();
  EXPECT_NE(note.find((fs::path(dir("b")) / "trials.csv").string() + " ends at line 8"),
            std::string::npos)
      << note;
  write_comparison(c, dir("out"));
  const std::string md = slurp(dir("out") + "/compare.md");
  EXPECT_NE(md.find("Partial comparison"), std::string::npos);
  const std::string csv = slurp(dir("out") + "/compare_trials.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 8);  // header + 7 trials
}

TEST_F(CompareTest, ARecordedSessionWithoutNetworkIsNotComparedOnNetworkMetrics) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.network = false;
  b.backend = "yarp";
  b.write(dir("b"));
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), {});
  EXPECT_TRUE(c.partial);
  EXPECT_EQ(c.cf_rate.n, 0);
  EXPECT_FALSE(c.pfpc.available);
  EXPECT_EQ(c.mae.mean, 0.0);
  for (const Verdict& v : c.verdicts) {
    if (v.metric.find("weights") != std::string::npos || v.metric.find("CF") != std::string::npos) {
      EXPECT_EQ(v.status, "n/a") << v.metric;
    }
  }
}

TEST_F(CompareTest, PhaseIsComparedOnlyWhereTheEyesMove) {
  test::SyntheticRun a;
  a.gain_first = 0.0;  // trial 1: a still eye, whose phase is undefined
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.delay_s = 0.01;
  b.write(dir("b"));
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), {});
  EXPECT_TRUE(std::isnan(c.trials[0].phase_deg));
  EXPECT_EQ(c.phase.n, 11);
  EXPECT_NEAR(c.phase.mean, -3.6, 1e-7);
  EXPECT_NE(comparison_markdown(c).find("leave out the 1 trials where a gain is below 0.02"),
            std::string::npos);
}

TEST_F(CompareTest, ARecordedSessionIsDrawnWithoutWeights) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.network = false;
  b.write(dir("b"));
  // A recording's trace has no cerebellar output or IO input.
  RunData rb = read_run(dir("b"));
  for (auto* v :
       {&rb.trace_last.output_deg_s, &rb.trace_last.io_ag_input, &rb.trace_last.io_ant_input})
    std::fill(v->begin(), v->end(), NAN);
  write_file_atomically(dir("b") + "/trace_last.csv", trace_csv(rb.trace_last));
  write_comparison(compare_run_dirs(dir("a"), dir("b"), {}), dir("out"));
  std::string message;
  ASSERT_TRUE(run_results_script(VORBENCH_SOURCE_DIR, "plot_compare.py", {dir("out")}, &message))
      << message;
  EXPECT_TRUE(fs::exists(dir("out") + "/compare_last_trial.png"));
  EXPECT_FALSE(fs::exists(dir("out") + "/compare_weights.png"));
}

TEST_F(CompareTest, OpticalFlowSlipIsComparedOnTheTrialsBothMeasured) {
  test::SyntheticRun a;
  a.slip_offset_deg_s = 0.0;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.slip_offset_deg_s = 0.3;
  b.write(dir("b"));
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), {});
  EXPECT_EQ(c.slip_flow.n, 6);  // trials 1, 3, ..., 11
  EXPECT_NEAR(c.slip_flow.mean, 0.3, 1e-6);
  EXPECT_NEAR(c.slip_flow.std, 0.0, 1e-6);
  EXPECT_EQ(c.verdicts.back().metric, "optical-flow slip per trial");
  EXPECT_EQ(c.verdicts.back().status, "pass");
  write_comparison(c, dir("out"));
  std::string message;
  ASSERT_TRUE(run_results_script(VORBENCH_SOURCE_DIR, "plot_compare.py", {dir("out")}, &message))
      << message;
  EXPECT_TRUE(fs::exists(dir("out") + "/compare_slip.png"));
}

TEST_F(CompareTest, BadInputNamesTheFileAndLine) {
  test::SyntheticRun a;
  a.write(dir("a"));
  auto fresh = [&](const std::string& name) {
    a.write(dir(name));
    return dir(name);
  };
  // Missing file.
  std::string d = fresh("missing");
  fs::remove(d + "/trace_last.csv");
  std::string e = error_of(dir("a"), d);
  EXPECT_NE(e.find(d + "/trace_last.csv: missing"), std::string::npos) << e;
  // Truncated trials.csv: the last line has no line end.
  d = fresh("truncated");
  std::string text = slurp(d + "/trials.csv");
  rewrite(d + "/trials.csv", text.substr(0, text.size() - 5));
  e = error_of(dir("a"), d);
  EXPECT_NE(e.find(d + "/trials.csv:13: truncated"), std::string::npos) << e;
  // A row cut short.
  d = fresh("short_row");
  text = slurp(d + "/trials.csv");
  const std::size_t third = text.find('\n', text.find('\n', text.find('\n') + 1) + 1);
  rewrite(d + "/trials.csv", text.substr(0, third - 8) + text.substr(third));
  e = error_of(dir("a"), d);
  EXPECT_NE(e.find(d + "/trials.csv:3:"), std::string::npos) << e;
  // NaN in a trace.
  d = fresh("nan");
  text = slurp(d + "/trace_last.csv");
  std::size_t line5 = 0;
  for (int i = 0; i < 4; ++i) line5 = text.find('\n', line5) + 1;
  const std::size_t comma = text.find(',', line5);
  rewrite(d + "/trace_last.csv",
          text.substr(0, comma + 1) + "nan" + text.substr(text.find(',', comma + 1)));
  e = error_of(dir("a"), d);
  EXPECT_NE(e.find(d + "/trace_last.csv:5: column 'head_vel_deg_s' is 'nan', not a finite number"),
            std::string::npos)
      << e;
  // Truncated weights.
  d = fresh("npy");
  text = slurp(d + "/weights_pfpc_end.npy");
  rewrite(d + "/weights_pfpc_end.npy", text.substr(0, text.size() / 2));
  e = error_of(dir("a"), d);
  EXPECT_NE(e.find(d + "/weights_pfpc_end.npy: not a readable .npy"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  // Damaged summary.json.
  d = fresh("json");
  rewrite(d + "/summary.json", "{\n  \"schema_version\": 1,\n  \"scenario\": \"h30\",\n");
  e = error_of(dir("a"), d);
  EXPECT_NE(e.find(d + "/summary.json"), std::string::npos) << e;
  // Not a directory.
  e = error_of(dir("a"), dir("nothing"));
  EXPECT_NE(e.find(dir("nothing") + ": not a directory"), std::string::npos) << e;
}

TEST_F(CompareTest, ASummaryWithAValueOfTheWrongTypeOrRangeIsRefusedNamingTheKey) {
  test::SyntheticRun a;
  a.write(dir("a"));
  const std::string good = slurp(dir("a") + "/summary.json");
  ASSERT_NE(good.find("\"trials\": 12"), std::string::npos) << good;
  // Each case: the text replaced in the good summary, its replacement, the key the message names.
  const struct {
    std::string from, to, key;
  } cases[] = {
      {"\"trials\": 12", "\"trials\": -5", "'trials' is -5; it must be an integer >= 1"},
      {"\"trials\": 12", "\"trials\": 0", "'trials' is 0"},
      {"\"trials\": 12", "\"trials\": 2.5", "'trials' is '2.5', not an integer"},
      {"\"trials\": 12", "\"trials\": \"12\"", "'trials' is '12', not an integer"},
      {"\"trials\": 12", "\"trials\": 12,\n  \"trials_done\": 13", "'trials_done' is 13"},
      {"\"trials\": 12", "\"trials\": 12,\n  \"trials_done\": -1", "'trials_done' is -1"},
      {"\"seed\": 1", "\"seed\": -1", "'seed' is '-1', not an unsigned 64-bit integer"},
      {"\"seed\": 1", "\"seed\": \"abc\"", "'seed' is 'abc', not an unsigned"},
      {"\"seed\": 1", "\"seed\": 18446744073709551616", "'seed' is '18446744073709551616'"},
      {"\"peak_velocity_deg_s\": 30", "\"peak_velocity_deg_s\": 0", "'peak_velocity_deg_s' is 0"},
      {"\"frequency_hz\": 1", "\"frequency_hz\": 6", "'frequency_hz' is 6; it must be in (0, 5]"},
      {"\"schema_version\": 1", "\"schema_version\": 0", "'schema_version' is 0"},
      {"\"schema_version\": 1", "\"schema_version\": \"1\"", "'schema_version' is '1', not an"},
      {"\"backend\": \"kinematic\"", "\"backend\": 3", "'backend' is '3', not a string"},
      {"\"realtime\": false", "\"realtime\": 0", "'realtime' is '0', not true or false"},
      {"\"realtime\": false", "\"realtime\": false,\n  \"status\": \"done\"",
       "'status' is 'done', not one of complete, incomplete, interrupted, failed"},
      {"\"realtime\": false", "\"realtime\": false,\n  \"source\": \"robot\"",
       "'source' is 'robot', not one of run, yarpdatadumper"},
      {"\"realtime\": false",
       "\"realtime\": false,\n  \"first\": {\"mae_deg_s\": -1, \"gain\": 1, "
       "\"phase_deg\": 0, \"cf_rate_hz\": null}",
       "'first.mae_deg_s' is -1"},
      {"\"realtime\": false", "\"realtime\": false,\n  \"contingency_percent\": [50, 150]",
       "'contingency_percent[1]' is 150"},
  };
  for (const auto& c : cases) {
    const std::string d = dir("bad");
    a.write(d);
    std::string text = good;
    text.replace(text.find(c.from), c.from.size(), c.to);
    rewrite(d + "/summary.json", text);
    const std::string e = error_of(dir("a"), d);
    EXPECT_NE(e.find(d + "/summary.json:"), std::string::npos) << c.to << ": " << e;
    EXPECT_NE(e.find("key " + c.key), std::string::npos) << c.to << ": " << e;
    EXPECT_NE(e.find("Fix:"), std::string::npos) << c.to << ": " << e;
  }
  // The good summary still compares, and so do a null seed and a failed run's trials_done.
  std::string text = good;
  text.replace(text.find("\"seed\": 1"), 9, "\"seed\": null");
  text.replace(text.find("\"trials\": 12"), 12, "\"trials\": 12,\n  \"trials_done\": 12");
  rewrite(dir("a") + "/summary.json", text);
  EXPECT_EQ(error_of(dir("a"), dir("a")), "");
}

// The table rows of a Markdown text whose cells do not all have `columns` cells (a '|' in a cell
// that is not escaped as '\|' splits it).
std::vector<std::string> broken_table_rows(const std::string& md, int columns) {
  std::vector<std::string> bad;
  std::istringstream in(md);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] != '|') continue;
    int bars = 0;
    for (std::size_t i = 0; i < line.size(); ++i)
      bars += line[i] == '|' && (i == 0 || line[i - 1] != '\\');
    if (bars != columns + 1) bad.push_back(line);
  }
  return bad;
}

const Verdict* find_verdict(const Comparison& c, const std::string& metric) {
  for (const Verdict& v : c.verdicts)
    if (v.metric == metric) return &v;
  return nullptr;
}

TEST_F(CompareTest, LagAndPhaseVerdictsAreHeldBackWhenTheEyesHardlyMove) {
  // Two trials whose eyes reach a gain of 0.2 (a network early in learning), B 20 ms behind A:
  // the lag is that of a small signal, and must not decide the comparison.
  test::SyntheticRun a;
  a.trials = 2;
  a.gain_first = 0.05;  // trial 2: 0.05 + 0.7 (1 - e^-1/4) = 0.2
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.delay_s = 0.020;
  b.write(dir("b"));
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), {});
  ASSERT_LT(c.a.trials.back().gain, kMinGainForLag);
  EXPECT_NEAR(c.trace.eye_lag_ms, 20.0, 1e-6);  // still measured and reported in the traces
  for (const char* metric : {"last-trial eye delay", "phase per trial"}) {
    const Verdict* v = find_verdict(c, metric);
    ASSERT_NE(v, nullptr) << metric;
    EXPECT_EQ(v->status, "n/a") << metric;
    EXPECT_NE(v->note.find("below " + std::to_string(kMinGainForLag).substr(0, 3)),
              std::string::npos)
        << v->note;
  }
  EXPECT_TRUE(c.all_pass());
  bool noted = false;
  for (const auto& n : c.notes) noted |= n.find("lag and phase verdicts held back") == 0;
  EXPECT_TRUE(noted);

  // With eyes that move (gain 0.86 in the last of 12 trials) the same delay fails the verdict.
  a.trials = 12;
  a.gain_first = 0.2;
  a.write(dir("a12"));
  b = a;
  b.delay_s = 0.020;
  b.write(dir("b12"));
  const Comparison moving = compare_run_dirs(dir("a12"), dir("b12"), {});
  EXPECT_EQ(find_verdict(moving, "last-trial eye delay")->status, "FAIL");
}

TEST_F(CompareTest, TheReportEscapesBarsInTablesAndPrintsTheLagAsAMagnitude) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.delay_s = -0.020;  // B's eye 20 ms ahead of A's
  b.network = false;   // n/a notes in the tables
  b.write(dir("b"));
  const Comparison c = compare_run_dirs(dir("a"), dir("b"), {});
  EXPECT_NEAR(c.trace.eye_lag_ms, -20.0, 1e-6);
  const Verdict* lag = find_verdict(c, "last-trial eye delay");
  ASSERT_NE(lag, nullptr);
  EXPECT_EQ(lag->statistic, "|lag of B behind A|");
  EXPECT_NEAR(lag->value, 20.0, 1e-6);  // |lag|: never negative
  const std::string md = comparison_markdown(c);
  EXPECT_NE(md.find("| last-trial eye delay | \\|lag of B behind A\\| | 20 ms |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| MAE per trial | mean \\|B - A\\| |"), std::string::npos) << md;
  // Every row of each table has its columns: verdicts 5, per-trial 6, weights 3.
  for (const auto& [title, columns] :
       {std::pair{"## Verdicts", 5}, std::pair{"## Per-trial", 6}, std::pair{"## Weight", 3}}) {
    const std::size_t at = md.find(title);
    ASSERT_NE(at, std::string::npos) << title;
    const std::size_t end = md.find("\n## ", at + 1);
    const auto bad = broken_table_rows(md.substr(at, end - at), columns);
    EXPECT_TRUE(bad.empty()) << title << ": " << (bad.empty() ? "" : bad.front());
  }
}

TEST_F(CompareTest, BatchesPairScenariosAndListTheRest) {
  test::SyntheticRun h30;
  h30.write(dir("A/h30"));
  h30.write(dir("B/h30"));
  test::SyntheticRun v30 = h30;
  v30.scenario = "v30";
  v30.write(dir("A/v30"));
  const BatchComparison batch = compare_batches(dir("A"), dir("B"), dir("out"), {});
  ASSERT_EQ(batch.scenarios.size(), 1u);
  EXPECT_EQ(batch.scenarios[0], "h30");
  ASSERT_EQ(batch.only_a.size(), 1u);
  EXPECT_EQ(batch.only_a[0], "v30");
  EXPECT_TRUE(batch.partial());
  EXPECT_TRUE(fs::exists(dir("out") + "/h30/compare.md"));
  const std::string md = slurp(dir("out") + "/compare.md");
  EXPECT_NE(md.find("v30: only in A"), std::string::npos) << md;
}

TEST_F(CompareTest, TwoRealRunsOfOneSeedAreIdentical) {
  // The real experiment, 3 trials twice with the same seed: reproducible to the last bit.
  for (const char* name : {"r1", "r2"}) {
    RunOptions o;
    o.scenario = "h30";
    o.source_dir = VORBENCH_SOURCE_DIR;
    o.scenarios_dir = std::string(VORBENCH_SOURCE_DIR) + "/scenarios";
    o.trials = 3;
    o.plots = false;
    o.out_dir = dir(name);
    const RunResult r = run_scenario(o, nullptr);
    ASSERT_TRUE(r.ok) << r.error;
  }
  const Comparison c = compare_run_dirs(dir("r1"), dir("r2"), {});
  EXPECT_FALSE(c.partial);
  EXPECT_EQ(c.mae.max_abs, 0.0);
  EXPECT_EQ(c.cf_rate.max_abs, 0.0);
  EXPECT_EQ(c.pfpc.end.std, 0.0);
  EXPECT_EQ(c.trace.rms_eye_deg_s, 0.0);
  EXPECT_TRUE(c.all_pass());
}

TEST_F(CompareTest, OverlayFiguresAreDrawn) {
  test::SyntheticRun a;
  a.write(dir("a"));
  test::SyntheticRun b = a;
  b.gain_error = -0.1;
  b.delay_s = 0.01;
  b.write(dir("b"));
  write_comparison(compare_run_dirs(dir("a"), dir("b"), {}), dir("out"));
  std::string message;
  ASSERT_TRUE(run_results_script(VORBENCH_SOURCE_DIR, "plot_compare.py", {dir("out")}, &message))
      << message;
  for (const char* png : {"compare_mae.png", "compare_last_trial.png", "compare_weights.png"}) {
    const std::string bytes = slurp(dir("out") + "/" + png);
    ASSERT_GT(bytes.size(), 24u) << png;
    EXPECT_EQ(bytes.substr(0, 8), "\x89PNG\r\n\x1a\n") << png;
    const auto be32 = [&](std::size_t at) {
      return (static_cast<unsigned char>(bytes[at]) << 24) |
             (static_cast<unsigned char>(bytes[at + 1]) << 16) |
             (static_cast<unsigned char>(bytes[at + 2]) << 8) |
             static_cast<unsigned char>(bytes[at + 3]);
    };
    EXPECT_GE(be32(16), 800) << png << " width";
    EXPECT_GE(be32(20), 400) << png << " height";
  }
  EXPECT_FALSE(fs::exists(dir("out") + "/compare_slip.png"));  // neither run measured slip
  // A damaged compare.json is reported with its name, and no figure is made from it.
  rewrite(dir("out") + "/compare.json", "{");
  EXPECT_FALSE(run_results_script(VORBENCH_SOURCE_DIR, "plot_compare.py", {dir("out")}, &message));
  EXPECT_NE(message.find("compare.json"), std::string::npos) << message;
}

TEST(CircularLag, MatchesAKnownShiftOfANonSinusoidalSignal) {
  std::vector<double> a(200), b(200);
  for (int k = 0; k < 200; ++k) a[k] = std::exp(-std::pow((k - 60) / 8.0, 2)) + 0.3 * (k % 7 == 0);
  for (int k = 0; k < 200; ++k) b[(k + 37) % 200] = a[k];
  EXPECT_NEAR(circular_lag_samples(a, b), 37.0, 1e-9);
  for (int k = 0; k < 200; ++k) b[(k + 200 - 12) % 200] = a[k];
  EXPECT_NEAR(circular_lag_samples(a, b), -12.0, 1e-9);
}

TEST(WrapPhase, IntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_phase_deg(190.0), -170.0);
  EXPECT_DOUBLE_EQ(wrap_phase_deg(-190.0), 170.0);
  EXPECT_DOUBLE_EQ(wrap_phase_deg(180.0), -180.0);
  EXPECT_DOUBLE_EQ(wrap_phase_deg(-7.2), -7.2);
}

}  // namespace
}  // namespace vorbench::experiment
