#include "vision/flow_check.h"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <ostream>
#include <stdexcept>

namespace vorbench::vision {

LinearFit fit_against_truth(const std::vector<double>& truth, const std::vector<double>& measured) {
  if (truth.size() != measured.size()) {
    throw std::invalid_argument("fit_against_truth: " + std::to_string(truth.size()) +
                                " truth values but " + std::to_string(measured.size()) +
                                " measurements");
  }
  const std::size_t n = truth.size();
  if (n < 2) throw std::invalid_argument("fit_against_truth: needs at least 2 samples");
  double mean_t = 0.0, mean_m = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mean_t += truth[i];
    mean_m += measured[i];
  }
  mean_t /= n;
  mean_m /= n;
  double stt = 0.0, stm = 0.0, sq_error = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    stt += (truth[i] - mean_t) * (truth[i] - mean_t);
    stm += (truth[i] - mean_t) * (measured[i] - mean_m);
    sq_error += (measured[i] - truth[i]) * (measured[i] - truth[i]);
  }
  if (!(stt > 0.0)) throw std::invalid_argument("fit_against_truth: truth is constant");
  LinearFit fit;
  fit.slope = stm / stt;
  fit.intercept = mean_m - fit.slope * mean_t;
  fit.rms_error = std::sqrt(sq_error / n);
  fit.samples = n;
  return fit;
}

double FlowCheckReport::slope_min(FlowMethod method) const {
  double m = std::numeric_limits<double>::quiet_NaN();
  for (const FlowCheckRow& row : rows) {
    if (row.method == method && !(row.fit.slope >= m)) m = row.fit.slope;
  }
  return m;
}

namespace {

FlowCheckRow evaluate(FlowMethod method, const FlowCheckCase& c,
                      const std::vector<FlowCheckFrame>& frames) {
  SlipOptions options;
  options.method = method;
  RetinalSlipEstimator estimator(options);
  FlowCheckRow row;
  row.method = method;
  row.plane = c.motion.plane;
  row.peak_velocity_deg_s = c.motion.peak_abs_velocity_deg_s();
  std::vector<double> truth, measured, encoder, truth_with_encoder;
  double cross_sq = 0.0, seconds = 0.0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const auto start = std::chrono::steady_clock::now();
    const SlipMeasurement m = estimator.measure(frames[i - 1].frame, frames[i].frame);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!m.valid()) {
      ++row.invalid_frames;
      continue;
    }
    const SlipTruth& t = frames[i].truth;
    const bool horizontal = c.motion.plane == Plane::kHorizontal;
    if (std::isfinite(frames[i].encoder_slip_deg_s)) {
      encoder.push_back(frames[i].encoder_slip_deg_s);
      truth_with_encoder.push_back(horizontal ? t.horizontal_deg_s : t.vertical_deg_s);
    }
    truth.push_back(horizontal ? t.horizontal_deg_s : t.vertical_deg_s);
    measured.push_back(m.slip_deg_s(c.motion.plane));
    const double cross_error =
        horizontal ? m.vertical_deg_s - t.vertical_deg_s : m.horizontal_deg_s - t.horizontal_deg_s;
    cross_sq += cross_error * cross_error;
  }
  row.ms_per_frame = 1e3 * seconds / static_cast<double>(frames.size() - 1);
  if (truth.size() >= 2) {
    row.fit = fit_against_truth(truth, measured);
    row.cross_rms_deg_s = std::sqrt(cross_sq / truth.size());
  } else {
    row.fit.slope = row.fit.rms_error = std::numeric_limits<double>::quiet_NaN();
  }
  if (encoder.size() >= 2) {
    try {
      row.truth_per_encoder_slip = fit_against_truth(encoder, truth_with_encoder).slope;
    } catch (const std::invalid_argument&) {
      // constant encoder slip (a head at rest): no ratio
    }
  }
  return row;
}

}  // namespace

FlowCheckSource head_backend_flow_source(HeadBackend& backend, Camera camera,
                                         CameraPoseProbe camera_pose, double frame_period_s,
                                         const Eigen::Vector3d& plane_point_m,
                                         const Eigen::Vector3d& plane_normal) {
  if (!(frame_period_s > 0.0)) {
    throw std::invalid_argument("head_backend_flow_source: frame_period_s must be positive");
  }
  return [&backend, camera, camera_pose, frame_period_s, plane_point_m,
          plane_normal](const FlowCheckCase& c) {
    const int frames = static_cast<int>(std::lround(c.duration_s / frame_period_s)) + 1;
    std::vector<FlowCheckFrame> out;
    out.reserve(frames);
    HeadState state = backend.start(c.motion);
    CameraPose previous;
    for (int i = 0; i < frames; ++i) {
      const double encoder_before =
          state.head_velocity_deg_s(c.motion.plane) + state.eye_velocity_deg_s(c.motion.plane);
      if (i > 0) state = backend.step(EyeVelocityCommand{}, frame_period_s);
      FlowCheckFrame f;
      // The truth is a mean over the frame interval; so, to first order, is this.
      f.encoder_slip_deg_s = 0.5 * (encoder_before + state.head_velocity_deg_s(c.motion.plane) +
                                    state.eye_velocity_deg_s(c.motion.plane));
      if (!backend.capture(camera, &f.frame)) {
        throw std::runtime_error("flow check: the " + backend.name() +
                                 " backend has no such camera");
      }
      if (f.frame.width != c.width || f.frame.height != c.height) {
        throw std::runtime_error("flow check: the " + backend.name() + " backend renders " +
                                 std::to_string(f.frame.width) + "x" +
                                 std::to_string(f.frame.height) + ", the check asked for " +
                                 std::to_string(c.width) + "x" + std::to_string(c.height));
      }
      const CameraPose pose = camera_pose();
      if (i > 0) {
        const Eigen::Vector3d target = optical_axis_hit(previous, plane_point_m, plane_normal);
        f.truth = slip_of_point(previous, pose, target, frame_period_s);
      }
      previous = pose;
      out.push_back(std::move(f));
    }
    backend.stop();
    return out;
  };
}

FlowCheckReport run_flow_check(const FlowCheckSource& source, const FlowCheckOptions& options) {
  FlowCheckReport report;
  for (Plane plane : options.planes) {
    for (double peak : options.peak_velocities_deg_s) {
      FlowCheckCase c;
      c.motion = HeadMotion::sinusoid(plane, peak, options.frequency_hz);
      c.fps = options.fps;
      c.width = options.width;
      c.height = options.height;
      c.duration_s = options.duration_s;
      const std::vector<FlowCheckFrame> frames = source(c);
      if (frames.size() < 3) {
        throw std::runtime_error("flow check: the frame source returned " +
                                 std::to_string(frames.size()) + " frames for the " +
                                 plane_name(plane) + " case at " + std::to_string(peak) +
                                 " deg/s; at least 3 are needed");
      }
      for (FlowMethod method : options.methods) report.rows.push_back(evaluate(method, c, frames));
    }
  }
  return report;
}

void print_flow_check(const FlowCheckReport& report, const FlowCheckOptions& options,
                      std::ostream& out) {
  const auto flags = out.flags();
  const auto precision = out.precision();
  out << "flowcheck: " << options.width << "x" << options.height << " at " << options.fps
      << " fps, " << options.frequency_hz << " Hz sinusoid, " << options.duration_s
      << " s per case\n";
  out << std::left << std::setw(10) << "method" << std::setw(12) << "plane" << std::right
      << std::setw(10) << "peak_deg_s" << std::setw(8) << "slope" << std::setw(12) << "rms_deg_s"
      << std::setw(14) << "cross_rms" << std::setw(14) << "ms_per_frame" << std::setw(9)
      << "invalid" << std::setw(11) << "truth/enc"
      << "\n";
  out << std::fixed;
  for (const FlowCheckRow& row : report.rows) {
    out << std::left << std::setw(10) << flow_method_name(row.method) << std::setw(12)
        << plane_name(row.plane) << std::right << std::setprecision(0) << std::setw(10)
        << row.peak_velocity_deg_s << std::setprecision(3) << std::setw(8) << row.fit.slope
        << std::setprecision(2) << std::setw(12) << row.fit.rms_error << std::setw(14)
        << row.cross_rms_deg_s << std::setw(14) << row.ms_per_frame << std::setw(9)
        << row.invalid_frames << std::setprecision(3) << std::setw(11) << row.truth_per_encoder_slip
        << "\n";
  }
  out << std::setprecision(3);
  for (FlowMethod method : options.methods) {
    out << "flow_slope_min_" << flow_method_name(method) << ": " << report.slope_min(method)
        << "\n";
  }
  out << "flow_slope_min: " << report.slope_min(options.reported_method) << "\n";
  out.flags(flags);
  out.precision(precision);
}

}  // namespace vorbench::vision
