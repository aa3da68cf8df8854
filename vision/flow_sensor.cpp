#include "vision/flow_sensor.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "vision/run_vision.h"
#include "vision/slip_ground_truth.h"

namespace vorbench::vision {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Forwards everything to the measured backend and notes, at each capture of the left eye, the
// time and the camera's pose: the frames the pipeline really took.
class CaptureRecorder final : public HeadBackend {
 public:
  CaptureRecorder(HeadBackend& inner, const CameraPoseProbe& pose, FlowMethod method)
      : inner_(inner), pose_(pose), estimator_(slip_options(method)) {}
  std::string name() const override { return inner_.name(); }
  bool wall_clock() const override { return inner_.wall_clock(); }
  HeadState start(const HeadMotion& motion) override {
    state_ = inner_.start(motion);
    return state_;
  }
  HeadState step(const EyeVelocityCommand& command, double dt_s) override {
    state_ = inner_.step(command, dt_s);
    return state_;
  }
  void stop() override { inner_.stop(); }
  bool capture(Camera camera, CameraFrame* frame) override {
    const bool ok = inner_.capture(camera, frame);
    if (ok && camera == Camera::kLeftEye) {
      times_s.push_back(state_.t_s);
      poses.push_back(pose_());
      if (const std::optional<SlipMeasurement> m = estimator_.push(*frame)) {
        ++frames;
        valid_frames += m->valid() ? 1 : 0;
        vectors_used += m->vectors_used;
        confidence += m->confidence;
        frame_confidence.push_back(m->confidence);
        texture_fraction += m->texture_fraction;
      }
    }
    return ok;
  }
  std::vector<double> times_s;
  std::vector<CameraPose> poses;
  // The frames' flow as the run's estimator sees it (sums over frame pairs).
  int frames = 0, valid_frames = 0;
  double vectors_used = 0.0, confidence = 0.0, texture_fraction = 0.0;
  std::vector<double> frame_confidence;  // per frame pair, in capture order

 private:
  static SlipOptions slip_options(FlowMethod method) {
    SlipOptions o;
    o.method = method;
    return o;
  }
  HeadBackend& inner_;
  const CameraPoseProbe& pose_;
  RetinalSlipEstimator estimator_;
  HeadState state_;
};

double component(const SlipTruth& t, Plane plane) {
  return plane == Plane::kHorizontal ? t.horizontal_deg_s : t.vertical_deg_s;
}

// One recording of a motion through the run's pipeline.
struct Trace {
  std::vector<double> t_s;         // the loop step's end
  std::vector<double> loop_slip;   // what RunVision::on_step returned (the loop's slip)
  std::vector<double> true_slip;   // over the step, so at t_s - step / 2
  std::vector<double> frame_t_s;   // frames 1.. (each against the one before)
  std::vector<double> frame_flow;  // the loop's slip right after that frame
  std::vector<double> frame_truth;
  int frames = 0, valid_frames = 0;
  double vectors_used = 0.0, confidence = 0.0, texture_fraction = 0.0;
  std::vector<double> frame_confidence;  // aligned with frame_truth
};

Trace record(HeadBackend& backend, const CameraPoseProbe& camera_pose,
             const Eigen::Vector3d& plane_point, const Eigen::Vector3d& plane_normal,
             const FlowSensorOptions& o, const HeadMotion& motion, double duration_s) {
  CaptureRecorder recorder(backend, camera_pose, o.method);
  RunVisionOptions vo;
  vo.error_source = "flow";
  vo.flow_method = flow_method_name(o.method);
  vo.camera_fps = o.fps;
  vo.plane = o.plane;
  vo.trials = 1;
  vo.step_s = o.loop_step_s;
  // The flow as it is, whatever its confidence (a run's --flow-min-confidence gate would hide
  // the frames it cannot trust; the table shows their confidence beside them instead).
  vo.min_confidence = 0.0;
  RunVision vision(vo, recorder);
  HeadState state = recorder.start(motion);
  CameraPose previous = camera_pose();
  Trace trace;
  const long long steps = std::llround(duration_s / o.loop_step_s);
  for (long long k = 0; k < steps; ++k) {
    state = recorder.step(EyeVelocityCommand{}, o.loop_step_s);
    const CameraPose pose = camera_pose();
    const Eigen::Vector3d target = optical_axis_hit(previous, plane_point, plane_normal);
    trace.true_slip.push_back(
        component(slip_of_point(previous, pose, target, o.loop_step_s), o.plane));
    previous = pose;
    const std::size_t frames = recorder.times_s.size();
    const double encoder = state.head_velocity_deg_s(o.plane) + state.eye_velocity_deg_s(o.plane);
    const double slip = vision.on_step(k, 0, state, encoder);
    trace.t_s.push_back(state.t_s);
    trace.loop_slip.push_back(slip);
    const std::size_t n = recorder.times_s.size();
    if (n > frames && n >= 2) {
      const CameraPose& a = recorder.poses[n - 2];
      const CameraPose& b = recorder.poses[n - 1];
      const double dt = recorder.times_s[n - 1] - recorder.times_s[n - 2];
      trace.frame_t_s.push_back(recorder.times_s[n - 1]);
      trace.frame_flow.push_back(slip);
      trace.frame_truth.push_back(component(
          slip_of_point(a, b, optical_axis_hit(a, plane_point, plane_normal), dt), o.plane));
    }
  }
  vision.finish();
  backend.stop();
  trace.frames = recorder.frames;
  trace.valid_frames = recorder.valid_frames;
  trace.vectors_used = recorder.vectors_used;
  trace.confidence = recorder.confidence;
  trace.texture_fraction = recorder.texture_fraction;
  trace.frame_confidence = recorder.frame_confidence;
  trace.frame_confidence.resize(trace.frame_truth.size(), 0.0);
  return trace;
}

double mean_over(const std::vector<double>& t, const std::vector<double>& y, double from,
                 double to) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= from && t[i] <= to) {
      sum += y[i];
      ++n;
    }
  }
  if (n == 0)
    throw std::runtime_error("flow sensor: no samples between " + std::to_string(from) + " and " +
                             std::to_string(to) + " s");
  return sum / n;
}

// First time after `from` at which y reaches `level` coming from `start_level`'s side;
// interpolated between samples when `interpolate`, else the sample's time (a held signal is
// seen at the step it changes). NaN when it never does.
double crossing_s(const std::vector<double>& t, const std::vector<double>& y, double from,
                  double level, double start_level, bool interpolate) {
  const double side = start_level < level ? 1.0 : -1.0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] <= from) continue;
    if (side * (y[i] - level) >= 0.0) {
      if (!interpolate || side * (y[i - 1] - level) >= 0.0) return t[i];
      return t[i - 1] + (t[i] - t[i - 1]) * (level - y[i - 1]) / (y[i] - y[i - 1]);
    }
  }
  return std::nan("");
}

// Amplitude and phase (rad) of y ~ a sin(w t) + b cos(w t) + c over [from, to].
std::pair<double, double> fit_sine(const std::vector<double>& t, const std::vector<double>& y,
                                   double shift_s, double frequency_hz, double from, double to) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d aty = Eigen::Vector3d::Zero();
  const double w = 2.0 * kPi * frequency_hz;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < from || t[i] > to) continue;
    const double tt = t[i] - shift_s;
    const Eigen::Vector3d row(std::sin(w * tt), std::cos(w * tt), 1.0);
    ata += row * row.transpose();
    aty += row * y[i];
  }
  const Eigen::Vector3d p = ata.ldlt().solve(aty);
  return {std::hypot(p[0], p[1]), std::atan2(p[1], p[0])};
}

double sinc(double x) { return x == 0.0 ? 1.0 : std::sin(kPi * x) / (kPi * x); }

// A Bode point with the pipeline's expectation at frequency f filled in.
FlowSensorBodePoint expected_point(double f, double period_s, double loop_step_s) {
  FlowSensorBodePoint b;
  b.frequency_hz = f;
  b.expected_gain = sinc(f * period_s) * sinc(f * period_s);
  // The loop samples the held value at its own steps: t_n, t_n + step, ..., t_{n+1} - step,
  // a mean hold of (T - step) / 2 after the centred difference's T / 2.
  b.expected_lag_ms = 1e3 * (period_s - 0.5 * loop_step_s);
  return b;
}

}  // namespace

FlowSensorReport measure_flow_sensor(HeadBackend& backend, const CameraPoseProbe& camera_pose,
                                     const Eigen::Vector3d& plane_point_m,
                                     const Eigen::Vector3d& plane_normal,
                                     const FlowSensorOptions& o) {
  if (!(o.fps > 0.0)) throw std::invalid_argument("flow sensor: fps must be positive");
  if (o.steps < 2) throw std::invalid_argument("flow sensor: steps must be 2 or more");
  if (!(o.step_velocity_deg_s > 0.0))
    throw std::invalid_argument("flow sensor: the step velocity must be positive");
  const double period_s = 1.0 / o.fps;
  FlowSensorReport r;
  r.options = o;
  r.frame_period_ms = 1e3 * period_s;
  r.expected_latency_ms = 1e3 * period_s;

  // Steps: segment i holds level i % 4 of (+V, 0, -V, 0) for L = (m + 1 / steps) frames.
  const double hold_s = (std::ceil(o.step_hold_s / period_s) + 1.0 / o.steps) * period_s;
  const double levels[4] = {o.step_velocity_deg_s, 0.0, -o.step_velocity_deg_s, 0.0};
  std::vector<TrapezoidSegment> segments;
  for (double v : levels) segments.push_back({v, o.step_ramp_s, hold_s - o.step_ramp_s});
  const HeadMotion steps = HeadMotion::trapezoid(o.plane, segments);
  const Trace s =
      record(backend, camera_pose, plane_point_m, plane_normal, o, steps, (o.steps + 1) * hold_s);
  r.frames = s.frames;
  r.valid_frames = s.valid_frames;
  if (s.frames > 0) {
    r.mean_vectors_used = s.vectors_used / s.frames;
    r.mean_confidence = s.confidence / s.frames;
    r.mean_texture_fraction = s.texture_fraction / s.frames;
  }
  r.flow_blind = 2 * s.valid_frames < s.frames;
  {
    double sum = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < s.frame_truth.size(); ++i) {
      if (std::abs(s.frame_truth[i]) >= 0.5 * o.step_velocity_deg_s) {
        sum += s.frame_confidence[i];
        ++n;
      }
    }
    r.moving_confidence = n > 0 ? sum / n : std::nan("");
  }
  std::vector<double> true_t(s.t_s);
  for (double& t : true_t) t -= 0.5 * o.loop_step_s;
  std::vector<double> fit_truth, fit_flow;
  for (int i = 0; i <= o.steps; ++i) {
    // Constant velocity: from 40 % of segment i (the servo settled) to its end.
    const double from = i * hold_s + 0.4 * hold_s, to = (i + 1) * hold_s;
    for (std::size_t f = 0; f < s.frame_t_s.size(); ++f) {
      if (s.frame_t_s[f] - period_s >= from && s.frame_t_s[f] <= to) {
        fit_truth.push_back(s.frame_truth[f]);
        fit_flow.push_back(s.frame_flow[f]);
      }
    }
    if (i == 0) continue;
    const double t_step = i * hold_s;
    // Steady levels before and after, late in each segment (the flow lags by < 2 T).
    const double window = 0.3 * hold_s;
    const double true_pre = mean_over(true_t, s.true_slip, t_step - window, t_step);
    const double true_post =
        mean_over(true_t, s.true_slip, t_step + hold_s - window, t_step + hold_s);
    const double loop_pre = mean_over(s.t_s, s.loop_slip, t_step - window, t_step);
    const double loop_post =
        mean_over(s.t_s, s.loop_slip, t_step + hold_s - window, t_step + hold_s);
    const double t_true = crossing_s(true_t, s.true_slip, t_step - 0.5 * o.loop_step_s,
                                     0.5 * (true_pre + true_post), true_pre, true);
    const double t_loop =
        crossing_s(s.t_s, s.loop_slip, t_step, 0.5 * (loop_pre + loop_post), loop_pre, false);
    if (std::isfinite(t_true) && std::isfinite(t_loop))
      r.step_latencies_ms.push_back(1e3 * (t_loop - t_true));
  }
  if (r.flow_blind) {
    // The loop got no slip on most frames: nothing here measures the flow.
    const double nan = std::nan("");
    r.step_latencies_ms.clear();
    r.step_latency_ms = r.step_latency_min_ms = r.step_latency_max_ms = nan;
    r.gain = r.bias_deg_s = r.noise_sd_deg_s = nan;
    for (double f : o.frequencies_hz) {
      FlowSensorBodePoint b = expected_point(f, period_s, o.loop_step_s);
      b.gain = b.phase_lag_deg = b.lag_ms = nan;
      r.bode.push_back(b);
    }
    return r;
  }
  if (r.step_latencies_ms.empty())
    throw std::runtime_error("flow sensor: the loop's slip never crossed 50 % of a step");
  r.step_latency_ms = std::accumulate(r.step_latencies_ms.begin(), r.step_latencies_ms.end(), 0.0) /
                      r.step_latencies_ms.size();
  r.step_latency_min_ms = *std::min_element(r.step_latencies_ms.begin(), r.step_latencies_ms.end());
  r.step_latency_max_ms = *std::max_element(r.step_latencies_ms.begin(), r.step_latencies_ms.end());
  const LinearFit fit = fit_against_truth(fit_truth, fit_flow);
  r.gain = fit.slope;
  r.bias_deg_s = fit.intercept;
  double sq = 0.0;
  for (std::size_t i = 0; i < fit_truth.size(); ++i) {
    const double e = fit_flow[i] - (fit.slope * fit_truth[i] + fit.intercept);
    sq += e * e;
  }
  r.noise_sd_deg_s = std::sqrt(sq / std::max<std::size_t>(1, fit_truth.size() - 2));
  r.frames_at_constant_velocity = static_cast<int>(fit_truth.size());

  for (double f : o.frequencies_hz) {
    if (!(f > 0.0)) throw std::invalid_argument("flow sensor: frequencies must be positive");
    // Settle 0.2 s, then a whole number of periods (at least 2, at least 1 s).
    const double cycles = std::max(2.0, std::ceil(1.0 * f));
    const double settle_s = 0.2;
    const Trace q = record(backend, camera_pose, plane_point_m, plane_normal, o,
                           HeadMotion::sinusoid(o.plane, o.sine_peak_deg_s, f),
                           settle_s + cycles / f + o.loop_step_s);
    const double from = settle_s, to = settle_s + cycles / f;
    const auto [a_true, p_true] = fit_sine(q.t_s, q.true_slip, 0.5 * o.loop_step_s, f, from, to);
    const auto [a_loop, p_loop] = fit_sine(q.t_s, q.loop_slip, 0.0, f, from, to);
    FlowSensorBodePoint b = expected_point(f, period_s, o.loop_step_s);
    b.gain = a_loop / a_true;
    double lag = (p_true - p_loop) * 180.0 / kPi;
    while (lag < -180.0) lag += 360.0;
    while (lag >= 180.0) lag -= 360.0;
    b.phase_lag_deg = lag;
    b.lag_ms = 1e3 * lag / (360.0 * f);
    r.bode.push_back(b);
  }
  return r;
}

void print_flow_sensor(const std::vector<FlowSensorReport>& reports, std::ostream& out) {
  const auto flags = out.flags();
  const auto precision = out.precision();
  out << std::left << std::setw(10) << "method" << std::setw(9) << "size" << std::right
      << std::setw(6) << "fps" << std::setw(12) << "expected_ms" << std::setw(9) << "step_ms"
      << std::setw(14) << "step_min_max" << std::setw(13) << "sine_lag_ms" << std::setw(15)
      << "sine_expected" << std::setw(8) << "gain" << std::setw(12) << "bias_deg_s" << std::setw(13)
      << "noise_deg_s" << std::setw(8) << "frames" << std::setw(9) << "texture" << std::setw(8)
      << "valid" << std::setw(9) << "vectors" << std::setw(11) << "confidence" << std::setw(13)
      << "moving_conf"
      << "\n";
  out << std::fixed;
  for (const FlowSensorReport& r : reports) {
    const std::string size =
        std::to_string(r.options.width) + "x" + std::to_string(r.options.height);
    std::ostringstream range;
    range << std::fixed << std::setprecision(1) << r.step_latency_min_ms << "-"
          << r.step_latency_max_ms;
    out << std::left << std::setw(10) << flow_method_name(r.options.method) << std::setw(9) << size
        << std::right << std::setprecision(0) << std::setw(6) << r.options.fps
        << std::setprecision(1) << std::setw(12) << r.expected_latency_ms << std::setw(9)
        << r.step_latency_ms << std::setw(14) << range.str() << std::setw(13)
        << (r.bode.empty() ? std::nan("") : r.bode.front().lag_ms) << std::setw(15)
        << (r.bode.empty() ? std::nan("") : r.bode.front().expected_lag_ms) << std::setprecision(3)
        << std::setw(8) << r.gain << std::setprecision(2) << std::setw(12) << r.bias_deg_s
        << std::setw(13) << r.noise_sd_deg_s << std::setw(8) << r.frames_at_constant_velocity
        << std::setw(9) << r.options.texture << std::setw(8)
        << (std::to_string(r.valid_frames) + "/" + std::to_string(r.frames)) << std::setprecision(1)
        << std::setw(9) << r.mean_vectors_used << std::setprecision(3) << std::setw(11)
        << r.mean_confidence << std::setw(13) << r.moving_confidence << "\n";
  }
  for (const FlowSensorReport& r : reports) {
    if (r.flow_blind) {
      out << "flow blind: method " << flow_method_name(r.options.method) << " texture "
          << r.options.texture << ": " << r.valid_frames << " of " << r.frames
          << " frames had a valid flow; the run's pipeline hands the loop no slip on the others "
             "(they teach nothing), so latency, gain, bias and noise are not measured (nan)\n";
    }
  }
  for (const FlowSensorReport& r : reports) {
    for (const FlowSensorBodePoint& b : r.bode) {
      out << "bode: method " << flow_method_name(r.options.method) << " size " << r.options.width
          << "x" << r.options.height << " fps " << std::setprecision(0) << r.options.fps
          << " texture " << r.options.texture << std::setprecision(2) << " frequency_hz "
          << b.frequency_hz << std::setprecision(4) << " gain " << b.gain << " expected_gain "
          << b.expected_gain << std::setprecision(2) << " phase_lag_deg " << b.phase_lag_deg
          << " lag_ms " << b.lag_ms << " expected_lag_ms " << b.expected_lag_ms << "\n";
    }
  }
  out.flags(flags);
  out.precision(precision);
}

namespace {

struct GazeFlow {
  int vectors = 0;
  double confidence = 0.0;
  bool valid = false;
  double slip_ratio = std::nan("");
};

// The flow between the eye's images at joints a and b (frame_period_s apart) against the
// commanded turn of the plane's gaze; `second` receives the image at b.
GazeFlow gaze_flow(const PosedEyeRenderer& render, const std::array<double, 6>& a,
                   const std::array<double, 6>& b, Plane plane, const GazeCoverageOptions& o,
                   CameraFrame* second_out) {
  CameraFrame first = render(a);
  CameraFrame& second = *second_out;
  second = render(b);
  // Posing does not advance time: the pair is stamped one frame period apart.
  first.t_s = 0.0;
  second.t_s = o.frame_period_s;
  SlipOptions so;
  so.method = o.method;
  so.central_fraction = o.central_fraction;
  RetinalSlipEstimator estimator(so);
  const SlipMeasurement m = estimator.measure(first, second);
  GazeFlow g;
  g.vectors = m.vectors_used;
  g.confidence = m.confidence;
  g.valid = m.valid();
  // HeadState signs: + right / up for head and eyes; the camera's slip: + turning right / up.
  const int axis_neck = plane == Plane::kHorizontal ? 2 : 0;
  const int axis_eye = plane == Plane::kHorizontal ? 4 : 3;
  const double turn_deg = (b[axis_neck] - a[axis_neck]) + (b[axis_eye] - a[axis_eye]);
  if (g.valid) g.slip_ratio = m.slip_deg_s(plane) * o.frame_period_s / turn_deg;
  return g;
}

}  // namespace

GazeCoverageReport measure_gaze_coverage(const PosedEyeRenderer& textured_box,
                                         const PosedEyeRenderer& target_only,
                                         const GazeCoverageOptions& o) {
  if (!(o.step_deg > 0.0) || !(o.probe_deg > 0.0) || !(o.frame_period_s > 0.0) || o.cell_px < 1 ||
      !(o.central_fraction > 0.0 && o.central_fraction <= 1.0) || !(o.neck_yaw_max_deg >= 0.0) ||
      !(o.eye_version_max_deg >= 0.0) || !(o.covered_fraction > 0.0 && o.covered_fraction <= 1.0) ||
      !(o.neck_pitch_min_deg <= 0.0 && o.neck_pitch_max_deg >= 0.0) ||
      !(o.eye_tilt_min_deg <= 0.0 && o.eye_tilt_max_deg >= 0.0)) {
    throw std::invalid_argument(
        "gaze coverage: step_deg, probe_deg, frame_period_s and cell_px must be positive, "
        "central_fraction and covered_fraction in (0, 1], and each joint range must include 0");
  }
  GazeCoverageReport report;
  report.options = o;
  // Every direction's reach, eyes alone and with the neck.
  const double total_deg = 2.0 * o.eye_version_max_deg +
                           2.0 * (o.neck_yaw_max_deg + o.eye_version_max_deg) +
                           2.0 * (o.eye_tilt_max_deg - o.eye_tilt_min_deg) +
                           (o.neck_pitch_max_deg - o.neck_pitch_min_deg);
  double done_deg = 0.0;
  for (Plane plane : {Plane::kHorizontal, Plane::kVertical}) {
    const bool horizontal = plane == Plane::kHorizontal;
    for (bool with_neck : {false, true}) {
      for (int direction : {1, -1}) {
        const double neck_max = !with_neck      ? 0.0
                                : horizontal    ? o.neck_yaw_max_deg
                                : direction > 0 ? o.neck_pitch_max_deg
                                                : -o.neck_pitch_min_deg;
        const double eye_max = horizontal      ? o.eye_version_max_deg
                               : direction > 0 ? o.eye_tilt_max_deg
                                               : -o.eye_tilt_min_deg;
        // A hair inside the ranges: the backend refuses a joint past its limit, and the limits
        // pass through radians.
        constexpr double kInsideDeg = 1e-3;
        const double reach = neck_max + eye_max;
        GazeCoverageDrop drop;
        drop.plane = plane;
        drop.with_neck = with_neck;
        drop.direction = direction;
        drop.reach_deg = reach;
        drop.target_deg = drop.box_deg = std::nan("");
        // The joints at |gaze| g in this direction, the neck and the eye sharing it by range.
        auto joints = [&](double g) {
          std::array<double, 6> j{};
          const double share = reach > 0.0 ? std::clamp(g, 0.0, reach) / reach : 0.0;
          j[horizontal ? 2 : 0] = direction * share * std::max(0.0, neck_max - kInsideDeg);
          j[horizontal ? 4 : 3] = direction * share * std::max(0.0, eye_max - kInsideDeg);
          return j;
        };
        const int n = static_cast<int>(std::floor(reach / o.step_deg + 1e-9));
        for (int i = direction > 0 ? 0 : 1; i <= n; ++i) {
          const double g = i * o.step_deg;
          // The probe pair ends at g (the far one inside the range).
          const std::array<double, 6> a = joints(std::max(0.0, g - o.probe_deg));
          const std::array<double, 6> b = joints(std::max(o.probe_deg, g));
          GazeCoverageSample s;
          s.plane = plane;
          s.with_neck = with_neck;
          s.gaze_deg = direction * g;
          s.neck_deg = b[horizontal ? 2 : 0];
          s.eye_deg = b[horizontal ? 4 : 3];
          CameraFrame at_b;  // the image at the sample's gaze
          const GazeFlow box = gaze_flow(textured_box, a, b, plane, o, &at_b);
          s.box_coverage = textured_fraction(at_b, o.central_fraction, o.cell_px, o.min_sd);
          const GazeFlow target = gaze_flow(target_only, a, b, plane, o, &at_b);
          s.target_coverage = textured_fraction(at_b, o.central_fraction, o.cell_px, o.min_sd);
          s.box_vectors = box.vectors;
          s.box_confidence = box.confidence;
          s.box_valid = box.valid;
          s.box_slip_ratio = box.slip_ratio;
          s.target_vectors = target.vectors;
          s.target_confidence = target.confidence;
          s.target_valid = target.valid;
          s.target_slip_ratio = target.slip_ratio;
          if (std::isnan(drop.target_deg) && s.target_coverage < o.covered_fraction)
            drop.target_deg = g;
          if (std::isnan(drop.box_deg) && s.box_coverage < o.covered_fraction) drop.box_deg = g;
          report.samples.push_back(s);
          if (i > 0) done_deg += o.step_deg;
          if (o.progress) o.progress(std::min(done_deg, total_deg), total_deg);
        }
        report.drops.push_back(drop);
      }
    }
  }
  return report;
}

void print_gaze_coverage(const GazeCoverageReport& report, double print_every_deg,
                         std::ostream& out) {
  const auto flags = out.flags();
  const auto precision = out.precision();
  out << std::left << std::setw(12) << "plane" << std::setw(10) << "joints" << std::right
      << std::setw(9) << "gaze_deg" << std::setw(9) << "neck_deg" << std::setw(8) << "eye_deg"
      << std::setw(10) << "box_cover" << std::setw(8) << "box_vec" << std::setw(9) << "box_conf"
      << std::setw(10) << "box_ratio" << std::setw(13) << "target_cover" << std::setw(11)
      << "target_vec" << std::setw(12) << "target_conf" << std::setw(13) << "target_ratio"
      << "\n";
  out << std::fixed;
  auto is_drop = [&](const GazeCoverageSample& s) {
    for (const GazeCoverageDrop& d : report.drops) {
      if (d.plane == s.plane && d.with_neck == s.with_neck && d.direction * s.gaze_deg > 0.0 &&
          (std::abs(s.gaze_deg) == d.target_deg || std::abs(s.gaze_deg) == d.box_deg))
        return true;
    }
    return false;
  };
  for (const GazeCoverageSample& s : report.samples) {
    const double every = std::max(print_every_deg, report.options.step_deg);
    const double k = std::abs(s.gaze_deg) / every;
    if (std::abs(k - std::round(k)) > 1e-6 && !is_drop(s)) continue;
    out << std::left << std::setw(12) << plane_name(s.plane) << std::setw(10)
        << (s.with_neck ? "neck+eye" : "eye") << std::right << std::setprecision(1) << std::setw(9)
        << s.gaze_deg << std::setw(9) << s.neck_deg << std::setw(8) << s.eye_deg
        << std::setprecision(3) << std::setw(10) << s.box_coverage << std::setw(8) << s.box_vectors
        << std::setw(9) << s.box_confidence << std::setw(10) << s.box_slip_ratio << std::setw(13)
        << s.target_coverage << std::setw(11) << s.target_vectors << std::setw(12)
        << s.target_confidence << std::setw(13) << s.target_slip_ratio << "\n";
  }
  out << std::setprecision(1);
  for (const GazeCoverageDrop& d : report.drops) {
    out << "coverage_drop: plane " << plane_name(d.plane) << " joints "
        << (d.with_neck ? "neck+eye" : "eye") << " direction "
        << (d.plane == Plane::kHorizontal ? (d.direction > 0 ? "right" : "left")
                                          : (d.direction > 0 ? "up" : "down"))
        << " reach_deg " << d.reach_deg << " target_deg " << d.target_deg << " box_deg "
        << d.box_deg << "\n";
  }
  out.flags(flags);
  out.precision(precision);
}

}  // namespace vorbench::vision
