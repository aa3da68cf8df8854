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
#include <iosfwd>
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

}  // namespace vorbench::vision
