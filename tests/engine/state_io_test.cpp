// Saving and continuing a run (engine/state_io.h, VorLoop::save_state / load_state): a run of
// 5 + 5 trials equals an uninterrupted 10-trial run bit for bit, every section round-trips, and
// bad or structurally different files are refused naming the file and the key.
#include "engine/state_io.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "engine/kinematic_backend.h"
#include "engine/vor_loop.h"
#include "tests/scratch_dir.h"

namespace vorbench {
namespace {

using StateIo = test::ScratchDirTest;

const HeadMotion kH90 = HeadMotion::sinusoid(Plane::kHorizontal, 90.0, 1.0);
constexpr std::uint64_t kSeed = 7;

// Every number of a trial's row bit for bit (not wall_s: the machine's time).
void expect_same_row(const TrialSummary& a, const TrialSummary& b) {
  EXPECT_EQ(a.trial, b.trial);
  const double x[] = {a.mae_deg_s,  a.gain,       a.phase_deg,    a.cf_rate_hz,  a.pc_rate_hz,
                      a.vn_rate_hz, a.mf_rate_hz, a.mean_pfpc_nS, a.mean_mfvn_nS};
  const double y[] = {b.mae_deg_s,  b.gain,       b.phase_deg,    b.cf_rate_hz,  b.pc_rate_hz,
                      b.vn_rate_hz, b.mf_rate_hz, b.mean_pfpc_nS, b.mean_mfvn_nS};
  EXPECT_EQ(std::memcmp(x, y, sizeof x), 0) << "trial " << a.trial;
}

void expect_same_weights(Network& a, Network& b) {
  EXPECT_TRUE(a.pfpc().weights() == b.pfpc().weights());
  EXPECT_TRUE(a.mfvn().weights() == b.mfvn().weights());
}

TEST_F(StateIo, FivePlusFiveTrialsEqualTenBitForBit) {
  ExperimentConfig config;
  KinematicBackend head_a;
  VorLoop whole(config, kH90, head_a, kSeed, false, 10);
  std::vector<TrialSummary> rows;
  TrialTrace trace_whole;
  for (int n = 0; n < 10; ++n) rows.push_back(whole.run_trial(&trace_whole));

  const std::string state = dir("state.bin");
  {
    KinematicBackend head;
    VorLoop first(config, kH90, head, kSeed, false, 10);
    for (int n = 0; n < 5; ++n) first.run_trial(nullptr);
    first.save_state(state);
  }
  KinematicBackend head_b;
  VorLoop second(config, kH90, head_b, /*seed, unused*/ 99, false, 10);
  second.load_state(state);
  EXPECT_EQ(second.trials_done(), 5);
  TrialTrace trace;
  for (int n = 5; n < 10; ++n) expect_same_row(second.run_trial(&trace), rows[n]);
  EXPECT_TRUE(trace.eye_vel_deg_s == trace_whole.eye_vel_deg_s);
  EXPECT_TRUE(trace.io_ag_input == trace_whole.io_ag_input);
  expect_same_weights(second.network(), whole.network());
  EXPECT_EQ(second.raster_last().size(), whole.raster_last().size());
}

TEST_F(StateIo, EverySectionRoundTrips) {
  ExperimentConfig config;
  KinematicBackend head_a, head_b;
  VorLoop a(config, kH90, head_a, kSeed, false, 4);
  a.run_trial(nullptr);
  a.run_trial(nullptr);
  a.save_state(dir("a.bin"), {{"source_run", "somewhere"}});
  VorLoop b(config, kH90, head_b, kSeed, false, 4);
  b.load_state(dir("a.bin"));
  b.save_state(dir("b.bin"), {{"source_run", "somewhere"}});
  // Saving what was loaded gives the same bytes: every field of every section came back.
  EXPECT_EQ(slurp(dir("a.bin")), slurp(dir("b.bin")));
  const StateFile file = read_state_file(dir("a.bin"));
  for (const char* s : {"loop", "plant", "network", "mf_encoder", "teacher", "pc", "io", "vn",
                        "pfpc", "mfvn", "backend"})
    EXPECT_TRUE(file.sections.count(s)) << s;
  EXPECT_EQ(file.header.note("trials_done"), "2");
  EXPECT_EQ(file.header.note("backend"), "kinematic");
  EXPECT_EQ(file.header.note("source_run"), "somewhere");
  EXPECT_EQ(file.header.structure, structural_parameters(config));
}

TEST_F(StateIo, FullPcModelAndRegularTrainsRoundTrip) {
  NetworkParams p;
  p.pc_full_model = true;
  p.mf.regular = true;
  Network a(p, 3), b(p, 4);
  a.set_inputs(40.0, 0.5, 0.0);
  a.advance_to(20.0);
  std::vector<StateSection> sa;
  a.state_sections(&sa);
  write_state_file(dir("net.bin"), {}, sa);
  std::vector<StateSection> sb;
  b.state_sections(&sb);
  restore_sections(dir("net.bin"), read_state_file(dir("net.bin")), sb);
  for (Network* n : {&a, &b}) {
    n->set_inputs(-30.0, 0.0, 0.7);
    n->advance_to(40.0);
  }
  EXPECT_TRUE(a.pc().size() == b.pc().size());
  std::vector<StateSection> ea, eb;
  a.state_sections(&ea);
  b.state_sections(&eb);
  for (std::size_t s = 0; s < ea.size(); ++s)
    for (std::size_t f = 0; f < ea[s].fields.fields().size(); ++f)
      EXPECT_EQ(ea[s].fields.fields()[f].save(), eb[s].fields.fields()[f].save())
          << ea[s].name << "." << ea[s].fields.fields()[f].name;
}

TEST_F(StateIo, StructurallyDifferentNetworkIsRefusedNamingTheKey) {
  ExperimentConfig config;
  KinematicBackend head_a, head_b;
  VorLoop a(config, kH90, head_a, kSeed, false, 1);
  a.save_state(dir("s.bin"));
  ExperimentConfig other;
  other.network.gc.cells = 4000;
  VorLoop b(other, kH90, head_b, kSeed, false, 1);
  try {
    b.load_state(dir("s.bin"));
    FAIL() << "loaded a state of another structure";
  } catch (const StateFileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(dir("s.bin")), std::string::npos) << what;
    EXPECT_NE(what.find("network.gc.cells = 2000"), std::string::npos) << what;
    EXPECT_NE(what.find("network.gc.cells = 4000"), std::string::npos) << what;
    EXPECT_NE(what.find("Fix: run with --set network.gc.cells=2000"), std::string::npos) << what;
  }
}

// States saved before network.scale was a structural parameter do not record it: they load
// into a network of scale 1, and a run at another scale is refused naming both values.
TEST_F(StateIo, AStateWithoutTheScaleIsOfScaleOne) {
  ExperimentConfig config;
  StateNotes current = structural_parameters(config);
  StateHeader old;
  for (const auto& kv : current)
    if (kv.first != "network.scale") old.structure.push_back(kv);
  ASSERT_EQ(old.structure.size() + 1, current.size());
  old.hash = structure_hash(old.structure);
  EXPECT_NO_THROW(check_structure("old.bin", old, current));
  config.network.scale = 2;
  try {
    check_structure("old.bin", old, structural_parameters(config));
    FAIL() << "a scale-1 state loaded into a scale-2 network";
  } catch (const StateFileError& e) {
    EXPECT_NE(std::string(e.what()).find("network.scale = 1; this run has network.scale = 2"),
              std::string::npos)
        << e.what();
  }
  // Any other key left out is still refused.
  StateHeader missing;
  for (const auto& kv : current)
    if (kv.first != "network.gc.cells") missing.structure.push_back(kv);
  missing.hash = structure_hash(missing.structure);
  EXPECT_THROW(check_structure("m.bin", missing, current), StateFileError);
}

// A state saved by the published PF-PC rule (plasticity.pfpc_ltp_cf_window_s = 0, as every state
// saved before the balanced LTP) has no running CF rates: it loads into a run with the balanced
// rule, which starts its rates at the balance rate as a fresh run does, their clock at the state's
// time (not at 0, which would decay them to nothing on the first spike).
TEST_F(StateIo, AStateOfThePublishedRuleLoadsIntoTheBalancedOne) {
  ExperimentConfig published;
  published.network.pfpc.ltp_cf_window_s = 0.0;
  const std::string state = dir("published.bin");
  {
    KinematicBackend head;
    VorLoop first(published, kH90, head, kSeed, false, 3);
    for (int n = 0; n < 3; ++n) first.run_trial(nullptr);
    first.save_state(state);
  }
  ExperimentConfig balanced;
  ASSERT_GT(balanced.network.pfpc.ltp_cf_window_s, 0.0);
  KinematicBackend head;
  VorLoop second(balanced, kH90, head, kSeed, false, 6);
  ASSERT_NO_THROW(second.load_state(state));
  const double balance = balanced.network.pfpc.balance_rate_hz();
  EXPECT_NEAR(second.network().pfpc().cf_rate_hz(0), balance, 1e-9);
  second.run_trial(nullptr);
  // One trial (1 s) of a 30 s window moves the rate by a few percent, not to zero.
  EXPECT_GT(second.network().pfpc().cf_rate_hz(0), 0.5 * balance);
}

TEST_F(StateIo, BadFilesAreRefused) {
  ExperimentConfig config;
  KinematicBackend head_a;
  VorLoop a(config, kH90, head_a, kSeed, false, 1);
  a.save_state(dir("s.bin"));
  const std::string bytes = slurp(dir("s.bin"));
  auto refused = [&](const std::string& name, const std::string& content, const char* expect) {
    rewrite(dir(name), content);
    KinematicBackend head;
    VorLoop b(config, kH90, head, kSeed, false, 1);
    try {
      b.load_state(dir(name));
      ADD_FAILURE() << name << " was loaded";
    } catch (const StateFileError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(dir(name)), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("Fix:"), std::string::npos) << e.what();
    }
  };
  refused("truncated.bin", bytes.substr(0, bytes.size() / 2), "truncated");
  refused("cut_checksum.bin", bytes.substr(0, bytes.size() - 3), "truncated");
  refused("empty.bin", "", "not a vorbench state file");
  std::string v2 = bytes;
  v2[10] = 2;
  refused("v2.bin", v2, "format version 2");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 1;
  refused("flipped.bin", flipped, "checksum");
  KinematicBackend head;
  VorLoop b(config, kH90, head, kSeed, false, 1);
  EXPECT_THROW(b.load_state(dir("missing.bin")), StateFileError);
}

TEST_F(StateIo, WithPlasticityOffTheLoadedWeightsStay) {
  ExperimentConfig config;
  KinematicBackend head_a, head_b;
  VorLoop a(config, kH90, head_a, kSeed, false, 5);
  a.run_trial(nullptr);
  a.run_trial(nullptr);
  a.save_state(dir("s.bin"));
  ExperimentConfig dark = config;
  dark.network.pfpc_plasticity = false;
  dark.network.mfvn_plasticity = false;
  VorLoop b(dark, kH90, head_b, kSeed, false, 5);
  b.load_state(dir("s.bin"));
  expect_same_weights(a.network(), b.network());
  for (int n = 0; n < 3; ++n) EXPECT_EQ(b.run_trial(nullptr).trial, 3 + n);
  expect_same_weights(a.network(), b.network());
}

TEST_F(StateIo, ALoadedRunMayHaveAnotherHeadMotion) {
  ExperimentConfig config;
  KinematicBackend head_a, head_b;
  VorLoop a(config, kH90, head_a, kSeed, false, 2);
  a.run_trial(nullptr);
  a.save_state(dir("s.bin"));
  VorLoop b(config, HeadMotion::sinusoid(Plane::kHorizontal, 30.0, 1.0), head_b, kSeed, false, 2);
  b.load_state(dir("s.bin"));
  const TrialSummary s = b.run_trial(nullptr);
  EXPECT_EQ(s.trial, 2);
  EXPECT_TRUE(std::isfinite(s.gain));
}

}  // namespace
}  // namespace vorbench
