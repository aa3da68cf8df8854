// The control loop: metrics against analytic signals, learning switched off, and the RT
// supervisor under an injected computational load.
#include "engine/vor_loop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "engine/kinematic_backend.h"

namespace vorbench {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(VorMetrics, HarmonicFitRecoversAmplitudeAndPhase) {
  std::vector<double> t, y;
  for (int k = 0; k < 500; ++k) {
    t.push_back(k * 0.002);
    y.push_back(1.5 + 3.0 * std::cos(2 * kPi * t.back() + 0.5));
  }
  const Harmonic h = fit_harmonic(t, y, 1.0);
  EXPECT_NEAR(h.amplitude(), 3.0, 1e-9);
  EXPECT_NEAR(h.phase_rad(), 0.5, 1e-9);
}

TEST(VorMetrics, GainPhaseAndMaeOfKnownEyeMovements) {
  TrialTrace tr;
  for (int k = 0; k < 500; ++k) {
    const double t = k * 0.002;
    const double head = 100 * std::sin(2 * kPi * t);
    const double eye = -0.5 * 100 * std::sin(2 * kPi * (t - 0.05));  // half gain, 50 ms late
    tr.t_s.push_back(t);
    tr.head_vel_deg_s.push_back(head);
    tr.eye_vel_deg_s.push_back(eye);
    tr.error_deg_s.push_back(head + eye);
  }
  double gain, phase, mae;
  vor_metrics(tr, 1.0, &gain, &phase, &mae);
  EXPECT_NEAR(gain, 0.5, 1e-9);
  EXPECT_NEAR(phase, 180.0 - 18.0, 1e-6);  // 50 ms at 1 Hz = 18 deg of lag
  // Perfect counter-rotation: gain 1, phase 180, no slip.
  for (int k = 0; k < 500; ++k) {
    tr.eye_vel_deg_s[k] = -tr.head_vel_deg_s[k];
    tr.error_deg_s[k] = 0;
  }
  vor_metrics(tr, 1.0, &gain, &phase, &mae);
  EXPECT_NEAR(gain, 1.0, 1e-12);
  EXPECT_NEAR(phase, 180.0, 1e-9);
  EXPECT_EQ(mae, 0.0);
}

TEST(VorLoop, WithoutPlasticityNothingIsLearned) {
  ExperimentConfig config;
  config.network.pfpc_plasticity = false;
  config.network.mfvn_plasticity = false;
  KinematicBackend head;
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 150.0, 1.0), head, 1, false, 10);
  TrialSummary s;
  for (int n = 0; n < 10; ++n) s = loop.run_trial(nullptr);
  EXPECT_LE(s.gain, 0.1);
  EXPECT_GT(s.mae_deg_s, 0.9 * 2 * 150 / kPi);  // the slip of still eyes
  for (double w : loop.network().pfpc().weights()) ASSERT_DOUBLE_EQ(w, 4.0);
}

TEST(Calibration, DecoderAlphaFollowsTheAmplitudeUpToItsBound) {
  Calibration c;  // min(4 deg/s per spike, peak / 15 spikes)
  EXPECT_DOUBLE_EQ(c.decoder_alpha_deg_s_per_spike(30.0), 2.0);
  EXPECT_DOUBLE_EQ(c.decoder_alpha_deg_s_per_spike(45.0), 3.0);
  EXPECT_DOUBLE_EQ(c.decoder_alpha_deg_s_per_spike(60.0), 4.0);
  EXPECT_DOUBLE_EQ(c.decoder_alpha_deg_s_per_spike(150.0), 4.0);
  c.decoder_min_spikes_at_peak = 0.0;  // the amplitude rule off
  EXPECT_DOUBLE_EQ(c.decoder_alpha_deg_s_per_spike(30.0), 4.0);
  c.decoder_min_spikes_at_peak = -1.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

// Eq. (2) through the loop: with the olive's teaching input off and no plasticity the network
// runs open loop, so its VN spikes do not depend on alpha, and the cerebellar output of a 30 deg/s
// trial at alpha 4 (amplitude rule off) is exactly twice the output at the rule's alpha 2.
TEST(VorLoop, CerebellarOutputScalesWithTheScenariosDecoderAlpha) {
  auto output_of = [](double min_spikes_at_peak) {
    ExperimentConfig config;
    config.loop.paper_inputs = true;  // alpha from the scenario's peak, fixed from the start
    config.network.pfpc_plasticity = false;
    config.network.mfvn_plasticity = false;
    config.network.mfvn_w_initial_nS = 0.3;  // MF drive, so that the VN fire
    config.network.calibration.teaching_w_nS = 0.0;
    config.network.calibration.decoder_min_spikes_at_peak = min_spikes_at_peak;
    KinematicBackend head;
    VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 30.0, 1.0), head, 1, false, 1);
    EXPECT_DOUBLE_EQ(loop.decoder_alpha_deg_s_per_spike(), min_spikes_at_peak > 0 ? 2.0 : 4.0);
    TrialTrace trace;
    loop.run_trial(&trace);
    return trace.output_deg_s;
  };
  const std::vector<double> rule = output_of(15.0), fixed = output_of(0.0);
  ASSERT_EQ(rule.size(), fixed.size());
  double largest = 0.0;
  for (std::size_t k = 0; k < rule.size(); ++k) {
    EXPECT_NEAR(fixed[k], 2.0 * rule[k], 1e-9 * (1.0 + std::fabs(fixed[k])));
    largest = std::max(largest, std::fabs(rule[k]));
  }
  EXPECT_GT(largest, 1.0);  // the VN did drive the output
}

TEST(RtSupervisor, LevelsFollowTheThresholdsOfTableThree) {
  SupervisorParams p;
  EXPECT_EQ(contingency_level(p, 90), 0);
  EXPECT_EQ(contingency_level(p, 85), 0);
  EXPECT_EQ(contingency_level(p, 50), 1);
  EXPECT_EQ(contingency_level(p, 26), 1);
  EXPECT_EQ(contingency_level(p, 25), 2);
  EXPECT_EQ(contingency_level(p, 20), 2);
  EXPECT_EQ(contingency_level(p, 8), 3);
  EXPECT_EQ(contingency_level(p, 1), 4);
  EXPECT_EQ(contingency_level(p, -10), 4);
  NetworkSwitches s;
  apply_contingency_level(2, &s);
  EXPECT_FALSE(s.learning);
  EXPECT_TRUE(s.propagation);
  apply_contingency_level(4, &s);
  EXPECT_FALSE(s.propagation);
  EXPECT_FALSE(s.generation);
  apply_contingency_level(1, &s);
  EXPECT_TRUE(s.learning && s.propagation && s.generation);
}

// With sensed inputs alpha and the error's full scale follow the gyro's running rms: after one
// whole period of a 30 deg/s sinusoid the peak estimate sqrt(2) rms is 30 deg/s (the mean of
// sin^2 over a period is 1/2), so alpha = 30 / 15 = 2 and the full scale max(0.1 x 30, 3) = 3.
TEST(VorLoop, SensedInputsScaleTheDecoderFromTheGyro) {
  ExperimentConfig config;
  config.network.cells_per_group = 25;
  KinematicBackend head;
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 30.0, 1.0), head, 1, false, 2);
  loop.run_trial(nullptr);
  EXPECT_NEAR(loop.decoder_alpha_deg_s_per_spike(), 2.0, 0.02);
  EXPECT_NEAR(loop.error_full_scale_deg_s(), 3.0, 0.05);
  ExperimentConfig big = config;
  KinematicBackend head2;
  VorLoop loop2(big, HeadMotion::sinusoid(Plane::kHorizontal, 150.0, 1.0), head2, 1, false, 2);
  loop2.run_trial(nullptr);
  EXPECT_NEAR(loop2.decoder_alpha_deg_s_per_spike(), 4.0, 1e-9);  // the upper bound
  EXPECT_NEAR(loop2.error_full_scale_deg_s(), 15.0, 0.15);
}

// The desaccaded metrics drop the marked samples; the limit fraction counts the eye at +-limit.
TEST(VorMetrics, SlowPhaseDropsQuickPhasesAndLimitTimeIsCounted) {
  TrialTrace tr;
  for (int k = 0; k < 500; ++k) {
    const double t = k * 0.002;
    const double head = 100 * std::sin(2 * kPi * t);
    const bool quick = k >= 100 && k < 120;
    tr.t_s.push_back(t);
    tr.head_vel_deg_s.push_back(head);
    tr.eye_vel_deg_s.push_back(quick ? 500.0 : -head);
    tr.error_deg_s.push_back(quick ? head + 500.0 : 0.0);
    tr.output_deg_s.push_back(0);
    tr.io_ag_input.push_back(0);
    tr.io_ant_input.push_back(0);
    tr.eye_pos_deg.push_back(k < 5 ? 30.0 : 0.0);
    tr.quick_phase.push_back(quick ? 1.0 : 0.0);
  }
  const TrialTrace slow = slow_phase(tr);
  ASSERT_EQ(slow.t_s.size(), 480u);
  double gain, phase, mae;
  vor_metrics(slow, 1.0, &gain, &phase, &mae);
  EXPECT_NEAR(gain, 1.0, 1e-9);
  EXPECT_NEAR(phase, 180.0, 1e-9);
  EXPECT_EQ(mae, 0.0);
  EXPECT_NEAR(eye_limit_fraction(tr, 30.0), 5.0 / 500.0, 1e-12);
}

}  // namespace
}  // namespace vorbench

namespace vorbench {
namespace {

// The visual surround (loop.visual_gain): slip = head + eye - (1 - G) head.
std::vector<TrialTrace> surround_traces(double visual_gain, bool dark, int trials = 3) {
  ExperimentConfig config;
  config.loop.visual_gain = visual_gain;
  config.loop.dark = dark;
  KinematicBackend head;
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 90.0, 1.0), head, 7, false, trials);
  std::vector<TrialTrace> out(trials);
  for (auto& t : out) loop.run_trial(&t);
  return out;
}

// The paper's variant keeps the paper's PF-PC rule: under loop.paper_inputs the balanced LTP's
// window is ignored (the weights after a few trials are those of eq. 20 bit for bit), and with
// the sensed inputs it changes them.
std::vector<double> pfpc_after_trials(bool paper_inputs, double window_s) {
  ExperimentConfig config;
  config.loop.paper_inputs = paper_inputs;
  config.network.pfpc.ltp_cf_window_s = window_s;
  KinematicBackend head;
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 90.0, 1.0), head, 3, false, 4);
  for (int n = 0; n < 4; ++n) loop.run_trial(nullptr);
  return loop.network().pfpc().weights();
}

TEST(VorLoop, PaperInputsKeepThePapersPfPcRule) {
  ExperimentConfig config;
  config.loop.paper_inputs = true;
  EXPECT_EQ(config.effective_network().pfpc.ltp_cf_window_s, 0.0);
  config.loop.paper_inputs = false;
  EXPECT_EQ(config.effective_network().pfpc.ltp_cf_window_s, config.network.pfpc.ltp_cf_window_s);
  EXPECT_EQ(pfpc_after_trials(true, 5.0), pfpc_after_trials(true, 0.0));
  EXPECT_NE(pfpc_after_trials(false, 5.0), pfpc_after_trials(false, 0.0));
}

TEST(VisualSurround, AStationaryWorldIsTheDefaultBitForBit) {
  ExperimentConfig config;
  KinematicBackend head;
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 90.0, 1.0), head, 7, false, 3);
  const auto explicit_one = surround_traces(1.0, false);
  for (const TrialTrace& want : explicit_one) {
    TrialTrace got;
    loop.run_trial(&got);
    EXPECT_EQ(got.error_deg_s, want.error_deg_s);
    EXPECT_EQ(got.eye_vel_deg_s, want.eye_vel_deg_s);
    EXPECT_EQ(got.io_ag_input, want.io_ag_input);
  }
  for (const TrialTrace& t : explicit_one)
    for (std::size_t k = 0; k < t.t_s.size(); ++k)
      EXPECT_EQ(t.error_deg_s[k], t.head_vel_deg_s[k] + t.eye_vel_deg_s[k]);
}

TEST(VisualSurround, SlipIsGazeMinusTheSurround) {
  for (double g : {0.0, 0.5, 2.0}) {
    for (const TrialTrace& t : surround_traces(g, false)) {
      ASSERT_FALSE(t.t_s.empty());
      for (std::size_t k = 0; k < t.t_s.size(); ++k) {
        const double head = t.head_vel_deg_s[k], eye = t.eye_vel_deg_s[k];
        EXPECT_NEAR(t.error_deg_s[k], head + eye - (1.0 - g) * head, 1e-9) << g;
        // A surround moving with the head (G = 0): the slip is the eye's own velocity.
        if (g == 0.0) {
          EXPECT_NEAR(t.error_deg_s[k], eye, 1e-9);
        }
      }
    }
  }
}

TEST(VisualSurround, TheDarkTeachesNothing) {
  for (const TrialTrace& t : surround_traces(1.0, true)) {
    for (std::size_t k = 0; k < t.t_s.size(); ++k) {
      EXPECT_EQ(t.io_ag_input[k], 0.0);
      EXPECT_EQ(t.io_ant_input[k], 0.0);
    }
  }
  // The trace still records the slip the world would give (the MAE stays meaningful).
  const auto dark = surround_traces(1.0, true);
  double sum = 0;
  for (double e : dark.back().error_deg_s) sum += std::fabs(e);
  EXPECT_GT(sum, 0.0);
}

TEST(VisualSurround, AStateContinuesWithAMotionOfAnotherPeriod) {
  // A run at 1 Hz saved, continued at 2 Hz: the continued trials are whole periods of the new
  // motion, numbered on from the saved ones, with the sensorimotor delay intact.
  ExperimentConfig config;
  const std::string path = ::testing::TempDir() + "/vor_loop_period_state.bin";
  {
    KinematicBackend head;
    VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 90.0, 1.0), head, 3, false, 2);
    loop.run_trial(nullptr);
    loop.run_trial(nullptr);
    loop.save_state(path);
  }
  KinematicBackend head;
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 90.0, 2.0), head, 3, false, 4);
  loop.load_state(path);
  TrialTrace t;
  const TrialSummary s = loop.run_trial(&t);
  EXPECT_EQ(s.trial, 3);
  ASSERT_EQ(t.t_s.size(), 250u);  // 0.5 s of 2 ms steps
  EXPECT_DOUBLE_EQ(t.t_s.front(), 0.0);
  // The IO's input is the slip measured 100 ms (50 steps) before the step began, normalised and
  // clamped (a stale index would read another step's slip).
  const double full = loop.error_full_scale_deg_s();
  for (std::size_t k = 60; k < t.t_s.size(); k += 37) {
    const double slip = t.error_deg_s[k - 51];
    if (t.quick_phase[k - 51] != 0) continue;
    EXPECT_NEAR(t.io_ag_input[k], std::clamp(slip / full, 0.0, 1.0), 0.02) << k;
  }
  EXPECT_EQ(loop.run_trial(nullptr).trial, 4);
  std::remove(path.c_str());
}

// A slip sensor that reports the encoders' slip `latency_steps` loop steps late (as the optical
// flow does, one frame late), or nothing (NaN) on the steps `blind` picks.
struct LateSensor {
  long long latency_steps = 0;
  std::vector<double> seen;
  bool (*blind)(long long) = nullptr;
  double operator()(long long k, double encoder_slip) {
    seen.push_back(encoder_slip);
    if (blind && blind(k)) return NAN;
    const long long j = static_cast<long long>(seen.size()) - 1 - latency_steps;
    return j >= 0 ? seen[j] : 0.0;
  }
};

// Runs two trials of h90 with a sensor `latency_steps` late, the loop told its latency; returns
// the second trial's trace and the sensor's record of the true slip (the whole run).
TrialTrace late_sensor_trace(const ExperimentConfig& config, LateSensor* sensor, double* full_scale,
                             double* teaching_delay_ms) {
  KinematicBackend head;
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 90.0, 1.0), head, 5, false, 2);
  loop.slip_hook = [sensor](long long k, int, const HeadState&, double slip) {
    return (*sensor)(k, slip);
  };
  loop.set_slip_latency_ms(static_cast<double>(sensor->latency_steps) * config.loop.step_ms);
  *full_scale = loop.error_full_scale_deg_s();
  *teaching_delay_ms = loop.teaching_delay_ms();
  TrialTrace t;
  loop.run_trial(&t);
  loop.run_trial(&t);
  return t;
}

TEST(SlipSensor, TheLoopTakesTheSensorsLatencyOffTheTeachingDelay) {
  // A sensor 17 steps (34 ms, about one 30 fps frame) late: the IO still receives the true slip
  // sensorimotor_delay_ms (100 ms: 50 steps, and one more for the step's own start) old.
  for (const bool match : {true, false}) {
    ExperimentConfig config;
    config.loop.match_slip_latency = match;
    config.loop.paper_inputs = true;  // a constant error full scale: the normalisation is exact
    LateSensor sensor;
    sensor.latency_steps = 17;
    double full = 0, delay_ms = 0;
    const TrialTrace t = late_sensor_trace(config, &sensor, &full, &delay_ms);
    EXPECT_NEAR(delay_ms, match ? 66.0 : 100.0, 1e-9);
    const long long age = 51 + (match ? 0 : 17);
    const long long first = 500;  // the second trial's first step in the sensor's record
    int checked = 0;
    for (std::size_t k = 80; k < t.t_s.size(); k += 23) {
      // The loop keeps no slip of a quick phase's steps (saccadic suppression).
      if (t.quick_phase[k - 51] != 0) continue;
      const double slip = sensor.seen[first + k - age];
      EXPECT_NEAR(t.io_ag_input[k], std::clamp(slip / full, 0.0, 1.0), 1e-12) << k << match;
      EXPECT_NEAR(t.io_ant_input[k], std::clamp(-slip / full, 0.0, 1.0), 1e-12) << k << match;
      ++checked;
    }
    EXPECT_GT(checked, 15);
  }
}

TEST(SlipSensor, StepsTheSensorCannotSeeTeachNothing) {
  ExperimentConfig config;
  LateSensor sensor;
  sensor.blind = [](long long k) { return (k / 25) % 2 == 1; };  // blind 50 ms out of 100
  double full = 0, delay_ms = 0;
  const TrialTrace t = late_sensor_trace(config, &sensor, &full, &delay_ms);
  int blind = 0, taught = 0;
  for (std::size_t k = 0; k < t.t_s.size(); ++k) {
    if (k < 51 || t.quick_phase[k - 51] != 0) continue;
    const long long j = 500 + static_cast<long long>(k) - 51;  // the step the IO reads
    if (sensor.blind(j)) {
      EXPECT_EQ(t.io_ag_input[k], 0.0) << k;
      EXPECT_EQ(t.io_ant_input[k], 0.0) << k;
      ++blind;
    } else if (t.io_ag_input[k] + t.io_ant_input[k] > 0) {
      ++taught;
    }
  }
  EXPECT_GT(blind, 200);
  EXPECT_GT(taught, 100);
}

TEST(SlipSensor, ALatencyAsLongAsTheTeachingDelayIsRefused) {
  ExperimentConfig config;
  KinematicBackend head;
  VorLoop loop(config, HeadMotion::sinusoid(Plane::kHorizontal, 90.0, 1.0), head, 5, false, 1);
  EXPECT_THROW(loop.set_slip_latency_ms(100.0), std::invalid_argument);
  EXPECT_THROW(loop.set_slip_latency_ms(-1.0), std::invalid_argument);
  loop.set_slip_latency_ms(33.3);
  EXPECT_NEAR(loop.teaching_delay_ms(), 66.0, 1e-9);  // 33.35 steps of 2 ms, rounded
}

}  // namespace
}  // namespace vorbench
