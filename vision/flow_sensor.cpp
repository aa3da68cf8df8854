#include "vision/flow_sensor.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numeric>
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
  CaptureRecorder(HeadBackend& inner, const CameraPoseProbe& pose) : inner_(inner), pose_(pose) {}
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
    }
    return ok;
  }
  std::vector<double> times_s;
  std::vector<CameraPose> poses;

 private:
  HeadBackend& inner_;
  const CameraPoseProbe& pose_;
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
};

Trace record(HeadBackend& backend, const CameraPoseProbe& camera_pose,
             const Eigen::Vector3d& plane_point, const Eigen::Vector3d& plane_normal,
             const FlowSensorOptions& o, const HeadMotion& motion, double duration_s) {
  CaptureRecorder recorder(backend, camera_pose);
  RunVisionOptions vo;
  vo.error_source = "flow";
  vo.flow_method = flow_method_name(o.method);
  vo.camera_fps = o.fps;
  vo.plane = o.plane;
  vo.trials = 1;
  vo.step_s = o.loop_step_s;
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
    FlowSensorBodePoint b;
    b.frequency_hz = f;
    b.gain = a_loop / a_true;
    double lag = (p_true - p_loop) * 180.0 / kPi;
    while (lag < -180.0) lag += 360.0;
    while (lag >= 180.0) lag -= 360.0;
    b.phase_lag_deg = lag;
    b.lag_ms = 1e3 * lag / (360.0 * f);
    b.expected_gain = sinc(f * period_s) * sinc(f * period_s);
    // The loop samples the held value at its own steps: t_n, t_n + step, ..., t_{n+1} - step,
    // a mean hold of (T - step) / 2 after the centred difference's T / 2.
    b.expected_lag_ms = 1e3 * (period_s - 0.5 * o.loop_step_s);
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
      << "noise_deg_s" << std::setw(8) << "frames"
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
        << "\n";
  }
  for (const FlowSensorReport& r : reports) {
    for (const FlowSensorBodePoint& b : r.bode) {
      out << "bode: method " << flow_method_name(r.options.method) << " size " << r.options.width
          << "x" << r.options.height << " fps " << std::setprecision(0) << r.options.fps
          << std::setprecision(2) << " frequency_hz " << b.frequency_hz << std::setprecision(4)
          << " gain " << b.gain << " expected_gain " << b.expected_gain << std::setprecision(2)
          << " phase_lag_deg " << b.phase_lag_deg << " lag_ms " << b.lag_ms << " expected_lag_ms "
          << b.expected_lag_ms << "\n";
    }
  }
  out.flags(flags);
  out.precision(precision);
}

}  // namespace vorbench::vision
