#include "vision/retinal_slip.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <sstream>
#include <stdexcept>

namespace vorbench::vision {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

struct Intrinsics {
  double fx_px, fy_px, cx_px, cy_px;
};

cv::Mat to_grey(const CameraFrame& frame) {
  // The Mat header wraps the frame's buffer without copying; cvtColor writes a new image.
  const cv::Mat rgb(frame.height, frame.width, CV_8UC3,
                    const_cast<std::uint8_t*>(frame.rgb.data()));
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  return grey;
}

cv::Rect central_region(int width, int height, double fraction) {
  const int w = std::max(1, static_cast<int>(std::lround(width * fraction)));
  const int h = std::max(1, static_cast<int>(std::lround(height * fraction)));
  return {(width - w) / 2, (height - h) / 2, w, h};
}

// Median of `values` (reordered in place); NaN when empty.
double median(std::vector<double>& values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  double m = values[mid];
  if (values.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(values.begin(), values.begin() + mid));
  }
  return m;
}

// Accumulates per-vector angular displacements and turns their medians into the slip.
class AngularAggregate {
 public:
  explicit AngularAggregate(const Intrinsics& k) : k_(k) {}

  void add(double x_px, double y_px, double dx_px, double dy_px) {
    const double azimuth0 = std::atan((x_px - k_.cx_px) / k_.fx_px);
    const double azimuth1 = std::atan((x_px + dx_px - k_.cx_px) / k_.fx_px);
    const double elevation0 = std::atan((y_px - k_.cy_px) / k_.fy_px);
    const double elevation1 = std::atan((y_px + dy_px - k_.cy_px) / k_.fy_px);
    d_azimuth_rad_.push_back(azimuth1 - azimuth0);
    d_elevation_rad_.push_back(elevation1 - elevation0);
  }

  void finish(const SlipOptions& o, double dt_s, SlipMeasurement* m) {
    m->vectors_used = static_cast<int>(d_azimuth_rad_.size());
    // median() reorders its argument: the pairs are kept for the agreement below.
    const std::vector<double> azimuth(d_azimuth_rad_), elevation(d_elevation_rad_);
    // Turning right moves the scene toward -x (azimuth falls); turning up moves it toward +y
    // (image rows grow downward, so elevation rises).
    m->horizontal_deg_s = -median(d_azimuth_rad_) * kDegPerRad / dt_s;
    m->vertical_deg_s = median(d_elevation_rad_) * kDegPerRad / dt_s;
    if (azimuth.empty()) return;
    const double median_az = -m->horizontal_deg_s * dt_s / kDegPerRad;
    const double median_el = m->vertical_deg_s * dt_s / kDegPerRad;
    const double tolerance = o.agreement_tolerance_px / std::min(k_.fx_px, k_.fy_px) +
                             o.agreement_tolerance_fraction * std::hypot(median_az, median_el);
    int agree = 0;
    for (std::size_t i = 0; i < azimuth.size(); ++i) {
      if (std::abs(azimuth[i] - median_az) <= tolerance &&
          std::abs(elevation[i] - median_el) <= tolerance)
        ++agree;
    }
    m->agreement = static_cast<double>(agree) / static_cast<double>(azimuth.size());
  }

 private:
  Intrinsics k_;
  std::vector<double> d_azimuth_rad_, d_elevation_rad_;
};

// The part of `region` of `grey` covered by cells whose grey standard deviation reaches min_sd.
double textured_fraction_grey(const cv::Mat& grey, const cv::Rect& region, int cell_px,
                              double min_sd) {
  cv::Mat sum, sqsum;
  cv::integral(grey(region), sum, sqsum, CV_64F, CV_64F);
  double textured = 0.0;
  for (int y = 0; y < region.height; y += cell_px) {
    const int h = std::min(cell_px, region.height - y);
    for (int x = 0; x < region.width; x += cell_px) {
      const int w = std::min(cell_px, region.width - x);
      auto box = [&](const cv::Mat& m) {
        return m.at<double>(y + h, x + w) - m.at<double>(y, x + w) - m.at<double>(y + h, x) +
               m.at<double>(y, x);
      };
      const double n = static_cast<double>(w) * h;
      const double mean = box(sum) / n;
      const double var = std::max(0.0, box(sqsum) / n - mean * mean);
      if (var >= min_sd * min_sd) textured += n;
    }
  }
  return textured / (static_cast<double>(region.width) * region.height);
}

std::string describe_time(const CameraFrame& f) {
  std::ostringstream s;
  s << "t_s=" << f.t_s;
  return s.str();
}

}  // namespace

const char* flow_method_name(FlowMethod method) {
  switch (method) {
    case FlowMethod::kLucasKanade:
      return "lk";
    case FlowMethod::kDis:
      return "dis";
    case FlowMethod::kFarneback:
      return "farneback";
  }
  return "?";
}

FlowMethod parse_flow_method(const std::string& name) {
  for (FlowMethod m : all_flow_methods()) {
    if (name == flow_method_name(m)) return m;
  }
  throw std::invalid_argument("unknown optical-flow method '" + name +
                              "': choose one of lk (default), dis, farneback");
}

const std::vector<FlowMethod>& all_flow_methods() {
  static const std::vector<FlowMethod> kAll = {FlowMethod::kLucasKanade, FlowMethod::kDis,
                                               FlowMethod::kFarneback};
  return kAll;
}

double textured_fraction(const CameraFrame& frame, double central_fraction, int cell_px,
                         double min_sd) {
  check_camera_frame(frame, "camera frame");
  if (!(central_fraction > 0.0 && central_fraction <= 1.0) || cell_px < 1 || !(min_sd >= 0.0)) {
    throw std::invalid_argument(
        "textured_fraction: central_fraction in (0, 1], cell_px >= 1 and min_sd >= 0 are "
        "required");
  }
  return textured_fraction_grey(
      to_grey(frame), central_region(frame.width, frame.height, central_fraction), cell_px, min_sd);
}

void check_camera_frame(const CameraFrame& frame, const std::string& what) {
  std::ostringstream error;
  if (frame.width <= 0 || frame.height <= 0) {
    error << what << " (" << describe_time(frame) << ") is empty: width " << frame.width
          << ", height " << frame.height << "; pass a rendered or captured image";
  } else if (frame.rgb.size() != static_cast<std::size_t>(frame.width) * frame.height * 3) {
    error << what << " (" << describe_time(frame) << "): rgb holds " << frame.rgb.size()
          << " bytes but width x height x 3 = " << frame.width << " x " << frame.height
          << " x 3 = " << static_cast<std::size_t>(frame.width) * frame.height * 3
          << "; the buffer must be tightly packed RGB, rows top to bottom";
  } else if (!(frame.fx_px > 0.0) || !(frame.fy_px > 0.0) || !std::isfinite(frame.cx_px) ||
             !std::isfinite(frame.cy_px)) {
    error << what << " (" << describe_time(frame) << "): intrinsics fx_px " << frame.fx_px
          << ", fy_px " << frame.fy_px << ", cx_px " << frame.cx_px << ", cy_px " << frame.cy_px
          << " are not usable; focal lengths must be positive pixels (fy = height / 2 / "
             "tan(fovy / 2) for a pinhole camera)";
  } else {
    return;
  }
  throw std::invalid_argument(error.str());
}

struct RetinalSlipEstimator::State {
  cv::Ptr<cv::DISOpticalFlow> dis;
  // push(): the previous frame, already in grey.
  bool has_previous = false;
  cv::Mat previous_grey;
  CameraFrame previous_meta;  // intrinsics, size and time only (rgb left empty)
};

RetinalSlipEstimator::RetinalSlipEstimator(const SlipOptions& options)
    : options_(options), state_(std::make_unique<State>()) {
  if (!(options_.central_fraction > 0.0 && options_.central_fraction <= 1.0)) {
    throw std::invalid_argument("SlipOptions.central_fraction must be in (0, 1], got " +
                                std::to_string(options_.central_fraction));
  }
  if (options_.texture_cell_px < 1 || !(options_.texture_min_sd >= 0.0) ||
      !(options_.explained_min_difference >= 0.0) || !(options_.agreement_tolerance_px >= 0.0) ||
      !(options_.agreement_tolerance_fraction >= 0.0) ||
      options_.lk_features_for_full_support < 1) {
    throw std::invalid_argument(
        "SlipOptions: texture_cell_px >= 1, lk_features_for_full_support >= 1 and non-negative "
        "texture_min_sd, explained_min_difference and agreement tolerances are required");
  }
  if (options_.lk_max_features < 1 || options_.lk_window_px < 3 || options_.lk_pyramid_levels < 0 ||
      options_.dense_sample_step_px < 1 || options_.dense_draw_step_px < 1) {
    throw std::invalid_argument(
        "SlipOptions: lk_max_features >= 1, lk_window_px >= 3, lk_pyramid_levels >= 0 and "
        "dense step sizes >= 1 are required");
  }
  if (options_.method == FlowMethod::kDis) {
    // MEDIUM rather than FAST: FAST's coarser refinement loses ~10% at 20+ px/frame.
    state_->dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  }
}

RetinalSlipEstimator::~RetinalSlipEstimator() = default;
RetinalSlipEstimator::RetinalSlipEstimator(RetinalSlipEstimator&&) noexcept = default;
RetinalSlipEstimator& RetinalSlipEstimator::operator=(RetinalSlipEstimator&&) noexcept = default;

namespace {

void check_pair(const CameraFrame& earlier, const CameraFrame& later) {
  std::ostringstream error;
  if (earlier.width != later.width || earlier.height != later.height) {
    error << "camera frames differ in size: earlier (" << describe_time(earlier) << ") is "
          << earlier.width << "x" << earlier.height << ", later (" << describe_time(later)
          << ") is " << later.width << "x" << later.height
          << "; slip needs consecutive frames of one camera";
  } else if (earlier.fx_px != later.fx_px || earlier.fy_px != later.fy_px ||
             earlier.cx_px != later.cx_px || earlier.cy_px != later.cy_px) {
    error << "camera frames differ in intrinsics (earlier fx_px " << earlier.fx_px << ", later "
          << later.fx_px << "); slip needs consecutive frames of one camera";
  } else if (!(later.t_s > earlier.t_s)) {
    error << "camera frame timestamps do not increase: earlier t_s=" << earlier.t_s
          << ", later t_s=" << later.t_s << "; pass the frames in the order they were taken";
  } else {
    return;
  }
  throw std::invalid_argument(error.str());
}

void measure_lucas_kanade(const SlipOptions& o, const cv::Mat& g0, const cv::Mat& g1,
                          const cv::Rect& region, AngularAggregate* aggregate, SlipMeasurement* m) {
  cv::Mat mask = cv::Mat::zeros(g0.size(), CV_8U);
  mask(region).setTo(255);
  std::vector<cv::Point2f> p0;
  cv::goodFeaturesToTrack(g0, p0, o.lk_max_features, /*qualityLevel=*/0.01, /*minDistance=*/7.0,
                          mask, /*blockSize=*/7);
  m->features_asked = static_cast<int>(p0.size());
  if (p0.empty()) return;

  const cv::Size window(o.lk_window_px, o.lk_window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  // Pyramids built once serve the forward and the backward pass.
  std::vector<cv::Mat> pyr0, pyr1;
  cv::buildOpticalFlowPyramid(g0, pyr0, window, o.lk_pyramid_levels);
  cv::buildOpticalFlowPyramid(g1, pyr1, window, o.lk_pyramid_levels);

  std::vector<cv::Point2f> p1, p0_back;
  std::vector<unsigned char> status, status_back;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(pyr0, pyr1, p0, p1, status, err, window, o.lk_pyramid_levels, criteria);
  const bool check_back = o.lk_forward_backward_max_px > 0.0;
  if (check_back) {
    cv::calcOpticalFlowPyrLK(pyr1, pyr0, p1, p0_back, status_back, err, window, o.lk_pyramid_levels,
                             criteria);
  }
  const double max_back_sq = o.lk_forward_backward_max_px * o.lk_forward_backward_max_px;
  for (std::size_t i = 0; i < p0.size(); ++i) {
    if (!status[i]) continue;
    if (check_back) {
      if (!status_back[i]) continue;
      const cv::Point2f d = p0_back[i] - p0[i];
      if (d.x * d.x + d.y * d.y > max_back_sq) continue;
    }
    const cv::Point2f flow = p1[i] - p0[i];
    aggregate->add(p0[i].x, p0[i].y, flow.x, flow.y);
    m->flow.push_back({p0[i].x, p0[i].y, flow.x, flow.y});
  }
}

// 1 - mean |g0 - g1 warped back by `flow`| / mean |g0 - g1| over `region`; 1 when the images
// differ by less than min_difference grey levels on average (nothing moved).
double explained_fraction(const cv::Mat& g0, const cv::Mat& g1, const cv::Mat& flow,
                          const cv::Rect& region, double min_difference) {
  cv::Mat a, b, diff;
  g0(region).convertTo(a, CV_32F);
  g1(region).convertTo(b, CV_32F);
  cv::absdiff(a, b, diff);
  const double still = cv::mean(diff)[0];
  if (still < min_difference) return 1.0;
  cv::Mat map(region.size(), CV_32FC2);
  for (int y = 0; y < region.height; ++y) {
    const cv::Point2f* f = flow.ptr<cv::Point2f>(region.y + y);
    cv::Point2f* m = map.ptr<cv::Point2f>(y);
    for (int x = 0; x < region.width; ++x) {
      const cv::Point2f d = f[region.x + x];
      m[x] = std::isfinite(d.x) && std::isfinite(d.y)
                 ? cv::Point2f(region.x + x + d.x, region.y + y + d.y)
                 : cv::Point2f(-1e6f, -1e6f);  // outside: the border value below
    }
  }
  cv::Mat g1f, warped;
  g1.convertTo(g1f, CV_32F);
  cv::remap(g1f, warped, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::absdiff(a, warped, diff);
  return std::clamp(1.0 - cv::mean(diff)[0] / still, 0.0, 1.0);
}

void aggregate_dense(const SlipOptions& o, const cv::Mat& flow, const cv::Rect& region,
                     AngularAggregate* aggregate, SlipMeasurement* m) {
  // Sample centres of the step cells so the grid sits symmetrically in the region.
  const int step = o.dense_sample_step_px;
  for (int y = region.y + step / 2; y < region.y + region.height; y += step) {
    const cv::Point2f* row = flow.ptr<cv::Point2f>(y);
    for (int x = region.x + step / 2; x < region.x + region.width; x += step) {
      const cv::Point2f f = row[x];
      ++m->features_asked;
      if (!std::isfinite(f.x) || !std::isfinite(f.y)) continue;
      aggregate->add(x, y, f.x, f.y);
    }
  }
  const int draw = o.dense_draw_step_px;
  for (int y = region.y + draw / 2; y < region.y + region.height; y += draw) {
    for (int x = region.x + draw / 2; x < region.x + region.width; x += draw) {
      const cv::Point2f f = flow.at<cv::Point2f>(y, x);
      m->flow.push_back({static_cast<float>(x), static_cast<float>(y), f.x, f.y});
    }
  }
}

}  // namespace

namespace {

SlipMeasurement measure_grey(const SlipOptions& o, cv::DISOpticalFlow* dis, const cv::Mat& g0,
                             const cv::Mat& g1, const CameraFrame& earlier,
                             const CameraFrame& later) {
  SlipMeasurement m;
  m.t_s = later.t_s;
  m.dt_s = later.t_s - earlier.t_s;
  const Intrinsics k{later.fx_px, later.fy_px, later.cx_px, later.cy_px};
  AngularAggregate aggregate(k);
  const cv::Rect region = central_region(later.width, later.height, o.central_fraction);
  switch (o.method) {
    case FlowMethod::kLucasKanade:
      measure_lucas_kanade(o, g0, g1, region, &aggregate, &m);
      m.explained = 1.0;
      break;
    case FlowMethod::kDis: {
      cv::Mat flow;
      dis->calc(g0, g1, flow);
      aggregate_dense(o, flow, region, &aggregate, &m);
      m.explained = explained_fraction(g0, g1, flow, region, o.explained_min_difference);
      break;
    }
    case FlowMethod::kFarneback: {
      cv::Mat flow;
      // Tuned for 30 fps: the common (win 15, poly_n 5, 3 iterations) reads 70-75% low at
      // ~22 px/frame; a 31 px window, poly_n 7 and 5 iterations track it, and a finer pyramid
      // (scale 0.7, 5 levels at 240 rows, top ~1/6 size) keeps vertical 150 deg/s, where 0.5 x 3
      // levels still lost track on the exact ray-cast scene (slope 0.73). A larger image moves
      // more pixels per degree, so it gets more levels: the same top-level size.
      constexpr double kPyramidScale = 0.7;
      const int levels =
          std::max(1, 5 + static_cast<int>(std::lround(std::log(g0.rows / 240.0) /
                                                       std::log(1.0 / kPyramidScale))));
      cv::calcOpticalFlowFarneback(g0, g1, flow, kPyramidScale, levels, /*winsize=*/31,
                                   /*iterations=*/5, /*poly_n=*/7, /*poly_sigma=*/1.5, /*flags=*/0);
      aggregate_dense(o, flow, region, &aggregate, &m);
      m.explained = explained_fraction(g0, g1, flow, region, o.explained_min_difference);
      break;
    }
  }
  aggregate.finish(o, m.dt_s, &m);
  m.texture_fraction = textured_fraction_grey(g0, region, o.texture_cell_px, o.texture_min_sd);
  if (m.valid()) {
    m.support = o.method == FlowMethod::kLucasKanade
                    ? std::min(1.0, static_cast<double>(m.vectors_used) /
                                        static_cast<double>(o.lk_features_for_full_support))
                    : static_cast<double>(m.vectors_used) / std::max(1, m.features_asked);
    m.confidence = std::clamp(m.texture_fraction * m.support * m.agreement * m.explained, 0.0, 1.0);
  }
  return m;
}

}  // namespace

SlipMeasurement RetinalSlipEstimator::measure(const CameraFrame& earlier,
                                              const CameraFrame& later) {
  check_camera_frame(earlier, "earlier camera frame");
  check_camera_frame(later, "later camera frame");
  check_pair(earlier, later);
  return measure_grey(options_, state_->dis.get(), to_grey(earlier), to_grey(later), earlier,
                      later);
}

std::optional<SlipMeasurement> RetinalSlipEstimator::push(const CameraFrame& frame) {
  check_camera_frame(frame, "camera frame");
  if (state_->has_previous) check_pair(state_->previous_meta, frame);
  cv::Mat grey = to_grey(frame);
  std::optional<SlipMeasurement> result;
  if (state_->has_previous) {
    result = measure_grey(options_, state_->dis.get(), state_->previous_grey, grey,
                          state_->previous_meta, frame);
  }
  state_->previous_grey = grey;
  CameraFrame& meta = state_->previous_meta;  // everything but the pixels
  meta.t_s = frame.t_s;
  meta.width = frame.width;
  meta.height = frame.height;
  meta.fx_px = frame.fx_px;
  meta.fy_px = frame.fy_px;
  meta.cx_px = frame.cx_px;
  meta.cy_px = frame.cy_px;
  state_->has_previous = true;
  return result;
}

void RetinalSlipEstimator::reset() {
  state_->has_previous = false;
  state_->previous_grey.release();
}

}  // namespace vorbench::vision
