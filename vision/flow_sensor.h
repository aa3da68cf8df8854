// The optical flow as a sensor of the loop: the latency, noise, bias and gain of the slip that
// the run's vision pipeline (vision/run_vision.h, RunVision::on_step with --error-source flow)
// hands the loop, against the true slip of the camera. The head backend and the camera pose come
// from the caller (apps/ feeds MuJoCo's ground truth), so this module needs no simulator.
//
// Expected latency (derived from the pipeline, not fitted): a frame is rendered at t_n, the flow
// between frames n-1 and n is the mean slip over [t_{n-1}, t_n], i.e. centred T/2 before t_n
// (T = 1 / fps); the loop gets that value at t_n and holds it until t_{n+1}, on average T/2 more.
// So the slip the loop sees lags the true slip by T on average: a velocity step is seen crossing
// 50 % between T/2 and 3T/2 after the true slip does (T averaged over the step's phase against
// the frames), and a sinusoid of frequency f is delayed by T - step / 2 (the loop samples the
// held value at its own steps, so the hold's mean is (T - step) / 2) with gain sinc(f T)^2 (the
// frame's mean times the hold's fundamental).
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "engine/head_backend.h"
#include "vision/flow_check.h"
#include "vision/retinal_slip.h"

namespace vorbench::vision {

struct FlowSensorOptions {
  double fps = 30.0;
  int width = 320;
  int height = 240;
  FlowMethod method = FlowMethod::kLucasKanade;
  Plane plane = Plane::kHorizontal;
  double loop_step_s = 0.002;  // the loop's step (RunVisionOptions::step_s)
  // Steps of head velocity 0 -> +V -> 0 -> -V -> 0 ..., each held for a whole number of frames
  // plus T / steps, so that the steps fall at `steps` phases spread evenly over a frame period.
  double step_velocity_deg_s = 60.0;
  int steps = 16;
  double step_hold_s = 0.2;  // at least; rounded up to whole frames (+ T / steps)
  double step_ramp_s = 0.004;
  // Sinusoids (velocity peak, each frequency) for the phase lag and the Bode figure.
  std::vector<double> frequencies_hz = {2.0};
  double sine_peak_deg_s = 60.0;
  // The target texture's kind the backend's model was built with (models/noise_texture.h), for
  // the report only.
  std::string texture = "noise";
};

struct FlowSensorBodePoint {
  double frequency_hz = 0.0;
  double gain = 0.0;             // amplitude of the loop's slip / that of the true slip
  double phase_lag_deg = 0.0;    // > 0: the loop's slip lags
  double lag_ms = 0.0;           // phase_lag_deg as a delay
  double expected_gain = 0.0;    // sinc(f T)^2
  double expected_lag_ms = 0.0;  // T - loop step / 2
};

struct FlowSensorReport {
  FlowSensorOptions options;
  double frame_period_ms = 0.0;
  double expected_latency_ms = 0.0;  // T (see the header comment)
  // Step response: per step, the time from the true slip crossing 50 % of the step to the
  // loop's slip crossing it; the mean, spread, extremes over the steps.
  std::vector<double> step_latencies_ms;
  double step_latency_ms = 0.0;
  double step_latency_min_ms = 0.0, step_latency_max_ms = 0.0;
  // Per frame, on the frames at constant velocity (0 and +-V, after the servo settled): the
  // regression flow = gain * truth + bias, and the sd of the residual (the noise).
  double gain = 0.0;
  double bias_deg_s = 0.0;
  double noise_sd_deg_s = 0.0;
  int frames_at_constant_velocity = 0;
  std::vector<FlowSensorBodePoint> bode;
  // What the image offered, over every frame pair of the steps (an estimator of the run's method
  // beside the run's pipeline): the frames whose flow was valid (vectors_used > 0), the mean
  // vectors used and the mean confidence (SlipMeasurement) over all frames, invalid ones as 0.
  int frames = 0;
  int valid_frames = 0;
  double mean_vectors_used = 0.0;
  double mean_confidence = 0.0;
  double mean_texture_fraction = 0.0;
  // The mean confidence over the frames whose true slip is half the step velocity or more (a
  // flow stuck at zero is consistent on the frames at rest).
  double moving_confidence = 0.0;
  // Without a valid flow the run's pipeline hands the loop no slip (RunVision): when fewer than
  // half of the frames are valid, the latency, gain, bias and noise above are NaN (too little
  // of the flow to measure).
  bool flow_blind = false;
};

// Runs the steps and the sinusoids on `backend` (the eyes held still in the head), through a
// RunVision configured as a flow-taught run. `camera_pose` probes the left eye's pose at the
// backend's current state; the truth is the slip of the point where the camera's optical axis
// meets the target plane (rotation plus translation), per loop step for the step and the
// sinusoid, per frame interval for the noise. Throws std::invalid_argument for bad options and
// what the backend or the estimator throws.
FlowSensorReport measure_flow_sensor(HeadBackend& backend, const CameraPoseProbe& camera_pose,
                                     const Eigen::Vector3d& plane_point_m,
                                     const Eigen::Vector3d& plane_normal,
                                     const FlowSensorOptions& options);

// The table's header and one row per report; then the Bode points, one line each.
void print_flow_sensor(const std::vector<FlowSensorReport>& reports, std::ostream& out);

// Does the eye ever see past the textured target? Poses the head at gaze angles over the range
// the joints allow and renders the left eye, once in the model whose target box is textured
// everywhere (front plane and surround) and once in the same model with a flat grey surround
// (only the front plane textured): the textured fraction of the image's central region in each
// (textured_fraction) and the flow between two frames `probe_deg` apart.
//
// A renderer poses the head (HeadState convention: neck pitch, roll, yaw, eyes tilt, version, vergence;
// degrees) and returns the left eye's image.
using PosedEyeRenderer = std::function<CameraFrame(const std::array<double, 6>& joints_deg)>;

struct GazeCoverageOptions {
  // The joints' ranges (the iCub head's: models/icub_head.urdf, the sim backend's eye limits).
  double neck_yaw_max_deg = 45.0;
  double neck_pitch_min_deg = -30.0, neck_pitch_max_deg = 22.0;
  double eye_version_max_deg = 30.0;
  double eye_tilt_min_deg = -30.0, eye_tilt_max_deg = 30.0;
  double step_deg = 1.0;   // gaze spacing of the sweep
  double probe_deg = 0.5;  // the second frame's turn (slip probe_deg / frame_period_s)
  double frame_period_s = 1.0 / 30.0;
  double central_fraction = 0.8;  // the flow's central region (SlipOptions::central_fraction)
  // Coverage cells: finer than the flow's confidence cells, so that the coverage follows the
  // target's edge to ~1 deg.
  int cell_px = 4;
  double min_sd = 2.0;
  // The view has left the texture once less than this fraction of the central region is
  // textured: the full-contrast noise itself leaves 0-0.3 % of 4 px cells below min_sd, and 1 %
  // of the region is a strip ~2.6 px wide at 320 px (~0.6 deg of gaze).
  double covered_fraction = 0.99;
  FlowMethod method = FlowMethod::kLucasKanade;
  // Called after each gaze with the degrees of gaze swept so far and in all (for progress).
  std::function<void(double done_deg, double total_deg)> progress;
};

struct GazeCoverageSample {
  Plane plane = Plane::kHorizontal;
  bool with_neck = false;  // false: the eyes alone turn; true: neck and eyes, each in proportion
                           // to its range in that direction
  double gaze_deg = 0.0, neck_deg = 0.0, eye_deg = 0.0;
  double box_coverage = 0.0;     // textured fraction, front plane and surround textured
  double target_coverage = 0.0;  // textured fraction, front plane only
  // The flow over probe_deg in each model: vectors, confidence, validity and measured / commanded
  // slip (the commanded: the joints' turn over the frame period; NaN when invalid).
  int box_vectors = 0, target_vectors = 0;
  double box_confidence = 0.0, target_confidence = 0.0;
  bool box_valid = false, target_valid = false;
  double box_slip_ratio = 0.0, target_slip_ratio = 0.0;
};

struct GazeCoverageDrop {
  Plane plane = Plane::kHorizontal;
  bool with_neck = false;
  int direction = 1;       // +1: right / up, -1: left / down
  double reach_deg = 0.0;  // the farthest gaze of the sweep in that direction
  // First |gaze| at which target_coverage (box_coverage) < covered_fraction; NaN: none in reach.
  double target_deg = 0.0;
  double box_deg = 0.0;
};

struct GazeCoverageReport {
  GazeCoverageOptions options;
  std::vector<GazeCoverageSample> samples;
  std::vector<GazeCoverageDrop> drops;
};

// Throws std::invalid_argument for bad options and what the renderers or the estimator throw.
GazeCoverageReport measure_gaze_coverage(const PosedEyeRenderer& textured_box,
                                         const PosedEyeRenderer& target_only,
                                         const GazeCoverageOptions& options);

// The samples every `print_every_deg` of gaze (and every first drop), then one line per drop.
void print_gaze_coverage(const GazeCoverageReport& report, double print_every_deg,
                         std::ostream& out);

}  // namespace vorbench::vision
