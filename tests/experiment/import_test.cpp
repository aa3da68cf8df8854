// `vorbench import` (experiment/import_dumper.h): a run written in yarpdatadumper's format (joint
// positions integrated analytically from a synthetic run's velocities, sampled like a robot's
// state:o) comes back as a run directory that compares with the original; bad recordings give
// messages naming the file and line.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "experiment/compare.h"
#include "experiment/import_dumper.h"
#include "experiment/run.h"
#include "experiment/scenario.h"
#include "robot/datadumper.h"
#include "robot/icub_head.h"
#include "tests/experiment/synthetic_run.h"
#include "tests/scratch_dir.h"

namespace vorbench::experiment {
namespace {

namespace fs = std::filesystem;
using robot::List;
using robot::Value;

// Positions of the synthetic run's trials, at `rate_hz`, with `rest_s` of a still head before
// the motion and after it (after it swaying at `sway_after` times the peak velocity when that is
// not 0, as a head at rest that is not quite still); tx = t0 + t, rx 3 ms later.
void write_session(const test::SyntheticRun& run, const std::string& session, double rate_hz,
                   double rest_s, bool imu, robot::DumperStamp stamp = robot::DumperStamp::kTxRx,
                   std::array<int, 3> gyro_axis = robot::kGyroAxisForJoint,
                   std::array<double, 3> gyro_sign = robot::kGyroSignForJoint,
                   double sway_after = 0.0) {
  const bool vertical = run.plane == "vertical";
  const int head_joint = vertical ? robot::kNeckPitch : robot::kNeckYaw;
  const int eye_joint = vertical ? robot::kEyesTilt : robot::kEyesVersion;
  const double w = 2 * std::numbers::pi * run.frequency_hz;
  const double period = 1.0 / run.frequency_hz;
  const double amplitude = run.peak_deg_s / w;
  auto eye_position = [&](double t) {
    // Eye of trial k: g_k P (sin(w u + phi_k) + 0.1 sin(2 w u + 0.3)), u = time in the trial;
    // its integral from the run's start.
    double e = 0;
    const int k_end = std::min(run.trials, static_cast<int>(std::floor(t / period)) + 1);
    for (int k = 0; k < k_end; ++k) {
      const double u = std::min(t - k * period, period);
      const double g = run.gain(k) * run.peak_deg_s;
      const double phi = run.phase_deg(k) * std::numbers::pi / 180.0;
      e += g * ((std::cos(phi) - std::cos(w * u + phi)) / w +
                0.1 * (std::cos(0.3) - std::cos(2 * w * u + 0.3)) / (2 * w));
    }
    return e;
  };
  const double t0 = 1.7e9;
  robot::DumperWriter state(session, "/icub/head/state:o", stamp);
  std::unique_ptr<robot::DumperWriter> gyro;
  if (imu)
    gyro = std::make_unique<robot::DumperWriter>(session, "/icub/head/inertials/measures:o", stamp);
  const double end = run.trials * period;
  int id = 0;
  for (double t = -rest_s; t <= end + rest_s + 1e-9; t += 1.0 / rate_hz, ++id) {
    const double tc = std::clamp(t, 0.0, end);
    double head = -amplitude * std::cos(w * tc);
    double head_v = t >= 0 && t <= end ? run.peak_deg_s * std::sin(w * t) : 0.0;
    if (t > end) {
      head += sway_after * amplitude * (1.0 - std::cos(w * (t - end)));
      head_v = sway_after * run.peak_deg_s * std::sin(w * (t - end));
    }
    std::vector<double> q = {0.0, 0.0, 0.0, 0.0, 0.0, 5.0};
    q[head_joint] = head;
    q[eye_joint] = eye_position(tc);
    List joints;
    for (double x : q) joints.push_back(Value::float64(x));
    state.write(id, t0 + t, t0 + t + 0.003, joints);
    if (gyro) {
      List measures(12, Value::of_list({}));
      // The IMU's frame (default the iCub head IMU's, robot/icub_head.h): the head's rate on the
      // gyro axis given for its joint.
      std::vector<double> xyz(3, 0.0);
      xyz[gyro_axis[head_joint]] = gyro_sign[head_joint] * head_v;
      measures[0] =
          Value::of_list({Value::of_list({Value::of_doubles(xyz), Value::float64(t0 + t)})});
      gyro->write(id, t0 + t, t0 + t + 0.003, measures);
    }
  }
}

class ImportTest : public test::ScratchDirTest {
 public:
  ImportOptions options(const std::string& session, const std::string& out) const {
    ImportOptions o;
    o.session_dir = session;
    o.scenario = "h30";
    o.scenarios_dir = std::string(VORBENCH_SOURCE_DIR) + "/scenarios";
    o.out_dir = out;
    return o;
  }
  std::string error_of(const ImportOptions& o) {
    try {
      import_dumper_session(o);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }
};

void expect_round_trip(const Comparison& c, int trials) {
  EXPECT_EQ(static_cast<int>(c.trials.size()), trials);
  EXPECT_EQ(c.mae.n, trials);
  EXPECT_LT(c.gain.max_abs, 0.005);
  // The synthetic eye velocity jumps where the motion starts and ends (a real eye cannot); the
  // encoders' central differences smear those jumps over 10 ms, which turns the first trial's
  // phase by 0.5 deg. Inside the run the differences are a few hundredths of a degree.
  EXPECT_LT(c.phase.max_abs, 1.0);
  EXPECT_LT(c.phase.mean_abs, 0.3);
  EXPECT_LT(c.mae.max_abs, 0.3);
  EXPECT_LT(std::fabs(c.trace.head_lag_ms), 0.5);
  EXPECT_LT(std::fabs(c.trace.eye_lag_ms), 0.5);
  EXPECT_NEAR(c.trace.eye_amplitude_ratio, 1.0, 0.005);
  EXPECT_EQ(c.cf_rate.n, 0);  // a recording has no network
  EXPECT_FALSE(c.pfpc.available);
}

// Writes a synthetic run and its recording, imports the recording and compares it with the run.
ImportResult round_trip(const ImportTest& t, int trials, double rest_s, bool imu,
                        robot::DumperStamp stamp, Comparison* c, bool vertical = false) {
  test::SyntheticRun run;
  run.trials = trials;
  if (vertical) run.scenario = "v30", run.plane = "vertical";
  run.write(t.dir("original"));
  write_session(run, t.dir("session"), 100.0, rest_s, imu, stamp);
  ImportOptions o = t.options(t.dir("session"), t.dir("imported"));
  o.scenario = run.scenario;
  ImportResult r = import_dumper_session(o);
  *c = compare_run_dirs(t.dir("original"), t.dir("imported"), {});
  expect_round_trip(*c, trials);
  return r;
}

TEST_F(ImportTest, ARunWrittenInTheDumperFormatRoundTrips) {
  Comparison c;
  const ImportResult r = round_trip(*this, 6, 0.35, false, robot::DumperStamp::kTxRx, &c);
  EXPECT_EQ(r.head_velocity_source, "encoders");
  EXPECT_EQ(r.stamp, "tx");
  EXPECT_NEAR(r.mean_cycle_s, 1.0, 0.002);
  ASSERT_EQ(r.trials.size(), 6u);
  const RunData imported = read_run(dir("imported"));
  EXPECT_EQ(imported.summary.source, "yarpdatadumper");
  EXPECT_FALSE(imported.summary.network);
  EXPECT_EQ(imported.trace_last.t_s.size(), 500u);
  // Written by the run directory's one writer: finished, and its summary is that writer's.
  EXPECT_EQ(imported.status, RunStatus::kComplete);
  EXPECT_FALSE(std::filesystem::exists(dir("imported") + "/" + run_file::kRunning));
  EXPECT_EQ(slurp(dir("imported") + "/" + run_file::kSummary), summary_json(imported.summary));
  ASSERT_TRUE(imported.summary.imported_from);
  EXPECT_EQ(imported.summary.imported_from->stamp, "tx");
}

TEST_F(ImportTest, TheImuGivesTheHeadVelocity) {
  Comparison c;
  const ImportResult r = round_trip(*this, 4, 0.2, true, robot::DumperStamp::kTxRx, &c);
  EXPECT_EQ(r.head_velocity_source, "imu");
  EXPECT_FALSE(r.imu_dir.empty());
  // The gyro is sampled, not differentiated: the head matches closely.
  EXPECT_LT(c.trace.rms_head_deg_s, 0.05);
}

TEST_F(ImportTest, TheVerticalPlaneReadsPitchAndTiltAndThePitchGyroAxis) {
  Comparison c;
  const ImportResult r = round_trip(*this, 3, 0.2, true, robot::DumperStamp::kTxRx, &c, true);
  EXPECT_EQ(r.head_velocity_source, "imu");
  EXPECT_LT(c.trace.rms_head_deg_s, 0.05);
}

TEST_F(ImportTest, AnotherImuMountingIsReadWithItsAxes) {
  // A robot whose gyro reads yaw on -x: read in the default (iCub head) frame its yaw axis is
  // still, and the import says it found no head cycle; with --gyro-axes 2 1 0 --gyro-signs 1 1 -1
  // it round-trips.
  test::SyntheticRun run;
  run.trials = 3;
  run.write(dir("original"));
  write_session(run, dir("session"), 100.0, 0.2, true, robot::DumperStamp::kTxRx, {2, 1, 0},
                {1.0, 1.0, -1.0});
  ImportOptions o = options(dir("session"), dir("default_frame"));
  EXPECT_NE(error_of(o).find("no whole head cycle"), std::string::npos) << error_of(o);
  o.out_dir = dir("own_frame");
  o.gyro_axis = {2, 1, 0};
  o.gyro_sign = {1.0, 1.0, -1.0};
  import_dumper_session(o);
  const Comparison right = compare_run_dirs(dir("original"), dir("own_frame"), {});
  EXPECT_LT(right.trace.rms_head_deg_s, 0.05);
  o.gyro_axis = {0, 0, 2};
  EXPECT_NE(error_of(o).find("--gyro-axes must be a permutation"), std::string::npos);
  o.gyro_axis = {2, 1, 0};
  o.gyro_sign = {1.0, 0.5, 1.0};
  EXPECT_NE(error_of(o).find("--gyro-signs"), std::string::npos);
}

TEST_F(ImportTest, OneStampPerLineIsReadAsTheDumperWritesIt) {
  Comparison c;
  const ImportResult r = round_trip(*this, 3, 0.2, false, robot::DumperStamp::kRx, &c);
  EXPECT_EQ(r.stamp, "rx");
  const std::string info = slurp(dir("session") + "/icub/head/state_o/info.log");
  EXPECT_EQ(info.rfind("Type: Bottle;\nStamp: rx;\n[", 0), 0u) << info;
  EXPECT_NE(info.find("] /icub/head/state:o [connected]\n"), std::string::npos) << info;
}

TEST_F(ImportTest, BadRecordingsNameTheFileAndLine) {
  test::SyntheticRun run;
  run.trials = 2;
  write_session(run, dir("session"), 100.0, 0.2, false);
  const std::string data = dir("session") + "/icub/head/state_o/data.log";
  const std::string good = slurp(data);
  auto line_start = [&](int line) {
    std::size_t at = 0;
    for (int i = 1; i < line; ++i) at = good.find('\n', at) + 1;
    return at;
  };
  // Cut off mid-line.
  rewrite(data, good.substr(0, good.size() - 4));
  std::string e = error_of(options(dir("session"), dir("out")));
  EXPECT_NE(e.find(data + ":"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  // A NaN joint on line 5.
  const std::size_t l5 = line_start(5), l6 = line_start(6);
  rewrite(data, good.substr(0, l5) +
                    "4 1700000000.000000 1700000000.003000 0.0 0.0 nan 0.0 0.0 5.0\n" +
                    good.substr(l6));
  e = error_of(options(dir("session"), dir("out")));
  EXPECT_NE(e.find(data + ":5: neck_yaw"), std::string::npos) << e;
  // Five values instead of six on line 7.
  const std::size_t l7 = line_start(7), l8 = line_start(8);
  rewrite(data, good.substr(0, l7) + "6 1700000000.040000 1700000000.043000 0.0 0.0 1.0 0.0 0.0\n" +
                    good.substr(l8));
  e = error_of(options(dir("session"), dir("out")));
  EXPECT_NE(e.find(data + ":7: holds 5 values"), std::string::npos) << e;
  // No time stamp.
  rewrite(data, good.substr(0, l7) + "6\n" + good.substr(l8));
  e = error_of(options(dir("session"), dir("out")));
  EXPECT_NE(e.find(data + ":7: missing time stamp"), std::string::npos) << e;
  // Missing data.log.
  fs::remove(data);
  e = error_of(options(dir("session"), dir("out")));
  EXPECT_NE(e.find(data + ": missing"), std::string::npos) << e;
  // Two sessions in one folder: which one is meant is asked.
  write_session(run, dir("two/first"), 100.0, 0.2, false);
  write_session(run, dir("two/second"), 100.0, 0.2, false);
  e = error_of(options(dir("two"), dir("out")));
  EXPECT_NE(e.find("holds 2 state recordings"), std::string::npos) << e;
  EXPECT_NE(e.find("--state DIR"), std::string::npos) << e;
  // No state folder at all.
  fs::create_directories(dir("empty"));
  e = error_of(options(dir("empty"), dir("out")));
  EXPECT_NE(e.find("no yarpdatadumper folder of a head's state:o"), std::string::npos) << e;
}

TEST_F(ImportTest, APartialLastCycleIsLeftOutAndSaid) {
  test::SyntheticRun run;
  run.trials = 3;
  write_session(run, dir("session"), 100.0, 0.2, false);
  // Keep the rest before the motion and 2.6 of the 3 cycles.
  const std::string data = dir("session") + "/icub/head/state_o/data.log";
  const std::string text = slurp(data);
  std::size_t at = 0;
  for (int i = 0; i < 20 + 260; ++i) at = text.find('\n', at) + 1;
  rewrite(data, text.substr(0, at));
  const ImportResult r = import_dumper_session(options(dir("session"), dir("imported")));
  EXPECT_EQ(r.trials.size(), 2u);
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes.back().find("partial cycle is left out"), std::string::npos) << r.notes.back();
}

// The lines of a data.log with `shift` added to the stamps of lines first..last (1-based).
std::string shifted_stamps(const std::string& text, int first, int last, double shift) {
  std::istringstream in(text);
  std::string out, line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (n >= first && n <= last) {
      std::istringstream f(line);
      std::string id, tx, rx, rest;
      f >> id >> tx >> rx;
      std::getline(f, rest);
      char buf[128];
      std::snprintf(buf, sizeof buf, "%s %.6f %.6f", id.c_str(), std::stod(tx) + shift,
                    std::stod(rx) + shift);
      line = buf + rest;
    }
    out += line + "\n";
  }
  return out;
}

TEST_F(ImportTest, ASecondStampOrAJointOutOfRangeIsNotReadAsAJoint) {
  test::SyntheticRun run;
  run.trials = 2;
  write_session(run, dir("session"), 100.0, 0.2, false);
  const std::string folder = dir("session") + "/icub/head/state_o";
  const std::string info = slurp(folder + "/info.log");
  const std::string data = folder + "/data.log";
  ASSERT_NE(info.find("Stamp: tx+rx;\n"), std::string::npos) << info;
  // The Stamp line says rx (or is gone: one stamp per line): each line's rx stamp is a 7th value.
  for (const std::string& stamp : {std::string("Stamp: rx;\n"), std::string()}) {
    std::string text = info;
    text.replace(text.find("Stamp: tx+rx;\n"), 14, stamp);
    rewrite(folder + "/info.log", text);
    const std::string e = error_of(options(dir("session"), dir("out")));
    EXPECT_NE(e.find(data + ":1: holds 7 values; a head state:o message has exactly the 6"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("Stamp line"), std::string::npos) << e;
  }
  rewrite(folder + "/info.log", info);
  // A joint at 1.8e9 deg (a stamp in a joint's place).
  const std::string good = slurp(data);
  const std::size_t l5 = [&] {
    std::size_t at = 0;
    for (int i = 1; i < 5; ++i) at = good.find('\n', at) + 1;
    return at;
  }();
  rewrite(data, good.substr(0, l5) +
                    "4 1700000000.000000 1700000000.003000 1700000000.5 0 0 0 0 5\n" +
                    good.substr(good.find('\n', l5) + 1));
  const std::string e = error_of(options(dir("session"), dir("out")));
  EXPECT_NE(e.find(data + ":5: neck_pitch is 1700000000 deg, outside any joint's range"),
            std::string::npos)
      << e;
}

TEST_F(ImportTest, AStampThatJumpsOutOfTheSessionIsRefusedNamingTheLine) {
  test::SyntheticRun run;
  run.trials = 4;
  write_session(run, dir("session"), 100.0, 0.2, false);
  const std::string data = dir("session") + "/icub/head/state_o/data.log";
  const std::string good = slurp(data);
  // Line 100's stamps at 1e308 s.
  std::string text;
  {
    std::istringstream in(good);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (n == 100) line = "99 1e308 1e308 0 0 0 0 0 5";
      text += line + "\n";
    }
  }
  rewrite(data, text);
  std::string e = error_of(options(dir("session"), dir("out")));
  EXPECT_NE(e.find(data + ":100: tx time stamp 1e+308 jumps"), std::string::npos) << e;
  EXPECT_NE(e.find("and back at line 101"), std::string::npos) << e;
  EXPECT_NE(e.find("fix or delete the damaged line"), std::string::npos) << e;
  // Line 100 a thousand seconds early.
  rewrite(data, shifted_stamps(good, 100, 100, -1000.0));
  e = error_of(options(dir("session"), dir("out")));
  EXPECT_NE(e.find(data + ":100: tx time stamp"), std::string::npos) << e;
  EXPECT_NE(e.find("goes back 999.99 s from line 99"), std::string::npos) << e;
}

TEST_F(ImportTest, AGapInTheStampsIsSaidAndNoTrialSpansIt) {
  test::SyntheticRun run;
  run.trials = 4;
  write_session(run, dir("session"), 100.0, 0.2, false);
  const std::string data = dir("session") + "/icub/head/state_o/data.log";
  // From line 271 (2.5 s into the motion, the middle of trial 3) on, the stamps are 1e6 s later.
  rewrite(data, shifted_stamps(slurp(data), 271, 1000000, 1e6));
  const ImportResult r = import_dumper_session(options(dir("session"), dir("imported")));
  ASSERT_EQ(r.trials.size(), 3u);           // trials 1, 2 and 4; trial 3 is cut by the gap
  EXPECT_NEAR(r.mean_cycle_s, 1.0, 0.004);  // the first starts a sample early, from rest
  EXPECT_NEAR(r.trials[0].gain, run.gain(0), 0.01);
  EXPECT_NEAR(r.trials[1].gain, run.gain(1), 0.01);
  EXPECT_NEAR(r.trials[2].gain, run.gain(3), 0.01);
  std::string notes;
  for (const auto& n : r.notes) notes += n + "\n";
  EXPECT_NE(notes.find(data + ":271: GAP of 1000000.01 s in the time stamps"), std::string::npos)
      << notes;
  EXPECT_NE(notes.find("no trial spans it"), std::string::npos) << notes;
  EXPECT_NE(notes.find("head cycle 3 (from 2.20 s into the recording) spans the gap in the time "
                       "stamps at " +
                       data + ":271"),
            std::string::npos)
      << notes;
}

TEST_F(ImportTest, AGapInTheCommandStreamIsSaidAndKeepsTheTrials) {
  // The commands are recorded (as the yarp backend records them) but pause for 0.3 s in trial 2:
  // said, and since trials are measured from the state stream, all three are kept.
  test::SyntheticRun run;
  run.trials = 3;
  write_session(run, dir("session"), 100.0, 0.2, false);
  {
    robot::DumperWriter commands(dir("session"), "/vorbench/head/command:o",
                                 robot::DumperStamp::kTxRx);
    int id = 0;
    for (double t = -0.2; t <= 3.2; t += 0.01, ++id) {
      if (t > 1.4 && t < 1.7) continue;
      const double t0 = 1.7e9;
      commands.write(
          id, t0 + t, t0 + t + 0.001,
          {Value::of_list({Value::vocab("vmos")}), Value::of_doubles({0, 0, 0, 0, 1, 0})});
    }
  }
  const ImportResult r = import_dumper_session(options(dir("session"), dir("imported")));
  EXPECT_FALSE(r.command_dir.empty());
  EXPECT_EQ(r.trials.size(), 3u);
  std::string notes;
  for (const auto& n : r.notes) notes += n + "\n";
  EXPECT_NE(notes.find("command_o/data.log:"), std::string::npos) << notes;
  EXPECT_NE(notes.find(": GAP of 0.3"), std::string::npos) << notes;
  EXPECT_NE(notes.find("the trials around it are kept"), std::string::npos) << notes;
}

TEST_F(ImportTest, TheHeadAtRestAfterTheRunIsNotATrial) {
  // Five trials, then 1.5 s of a head swaying at 30% of the peak (a head at rest that is not
  // quite still, as after a yarp run): that cycle is no trial, and the import has five.
  test::SyntheticRun run;
  run.trials = 5;
  run.write(dir("original"));
  write_session(run, dir("session"), 100.0, 1.5, false, robot::DumperStamp::kTxRx,
                robot::kGyroAxisForJoint, robot::kGyroSignForJoint, 0.3);
  const ImportResult r = import_dumper_session(options(dir("session"), dir("imported")));
  ASSERT_EQ(r.trials.size(), 5u);
  std::string notes;
  for (const auto& n : r.notes) notes += n + "\n";
  EXPECT_NE(notes.find("head cycle 6 (from 6.50 s into the recording) has a peak head velocity of "
                       "8.99"),
            std::string::npos)
      << notes;
  EXPECT_NE(notes.find("below 50% of the scenario's 30 deg/s"), std::string::npos) << notes;
  EXPECT_NE(notes.find("not a trial of scenario h30, left out"), std::string::npos) << notes;
  const Comparison c = compare_run_dirs(dir("original"), dir("imported"), {});
  expect_round_trip(c, 5);
  const RunData imported = read_run(dir("imported"));
  EXPECT_NEAR(imported.summary.last->mae_deg_s, c.a.trials.back().mae_deg_s, 0.3);
}

}  // namespace
}  // namespace vorbench::experiment

namespace vorbench::experiment {
namespace {

// A scenario's recorded motion from a session: the head velocity import reads (the neck joint's
// encoders, or the gyro), the position its integral.
TEST_F(ImportTest, ARecordedMotionReadsTheSessionsHeadVelocity) {
  test::SyntheticRun run;
  run.trials = 3;
  write_session(run, dir("session"), 100.0, 0.0, true);
  fs::create_directories(dir("s"));
  ExperimentConfig config;
  const ParamRegistry registry = make_registry(&config);
  for (const std::string signal : {"joint", "gyro"}) {
    SCOPED_TRACE(signal);
    const std::string path = dir("s") + "/" + signal + ".yaml";
    std::ofstream(path) << "name: rec\nplane: horizontal\nmotion:\n  type: recorded\n  file: "
                        << dir("session") << "\n  signal: " << signal
                        << "\n  trial_s: 1\ntrials: 2\nseed: 1\nbackend: kinematic\n";
    const Scenario s = load_scenario(path, dir("s"), registry);
    EXPECT_EQ(s.recorded_format, "dumper");
    const HeadMotion m = s.motion();
    ASSERT_EQ(m.kind, MotionKind::kRecorded);
    EXPECT_NEAR(m.samples.back().t_s, 3.0, 0.011);
    // The synthetic head: 30 sin(2 pi t) deg/s (central differences of sampled positions: a
    // little lower at the peaks).
    for (double t : {0.25, 0.5, 1.1, 2.3})
      EXPECT_NEAR(m.velocity_deg_s(t), 30.0 * std::sin(2 * std::numbers::pi * t), 0.1) << t;
    EXPECT_NEAR(m.position_deg(0.5) - m.position_deg(0.0), 30.0 / std::numbers::pi, 0.05);
  }
  // The gyro of a session without an IMU: refused, naming the scenario's key.
  write_session(run, dir("no_imu"), 100.0, 0.0, false);
  const std::string path = dir("s") + "/bad.yaml";
  std::ofstream(path) << "name: rec\nplane: horizontal\nmotion:\n  type: recorded\n  file: "
                      << dir("no_imu")
                      << "\n  signal: gyro\n  trial_s: 1\ntrials: 2\nseed: 1\nbackend: kinematic\n";
  try {
    load_scenario(path, dir("s"), registry);
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key(), "motion.file");
    EXPECT_NE(std::string(e.what()).find("no IMU folder"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vorbench::experiment
