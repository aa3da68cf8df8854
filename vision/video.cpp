#include "vision/video.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "common/atomic_file.h"
#include "vision/video_codec.h"

namespace vorbench::vision {

namespace {

const cv::Scalar kGreen(0, 255, 0);
const cv::Scalar kWhite(255, 255, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.45;

std::string format_deg_s(double value) {
  if (!std::isfinite(value)) return "n/a";
  if (std::abs(value) < 0.05) value = 0.0;  // no "-0.0"
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f deg/s", value);
  return buffer;
}

cv::Mat resized(const cv::Mat& image, cv::Size size) {
  if (image.size() == size) return image;
  cv::Mat out;
  const bool shrinking = image.cols > size.width || image.rows > size.height;
  cv::resize(image, out, size, 0, 0, shrinking ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

cv::Mat missing_panel(cv::Size size, const std::string& what) {
  cv::Mat panel(size, CV_8UC3, cv::Scalar(64, 64, 64));
  int baseline = 0;
  const cv::Size text = cv::getTextSize(what, kFont, kFontScale, 1, &baseline);
  cv::putText(panel, what, {(size.width - text.width) / 2, (size.height + text.height) / 2}, kFont,
              kFontScale, kWhite, 1, cv::LINE_AA);
  return panel;
}

}  // namespace

cv::Mat to_bgr(const CameraFrame& frame) {
  check_camera_frame(frame, "camera frame");
  const cv::Mat rgb(frame.height, frame.width, CV_8UC3,
                    const_cast<std::uint8_t*>(frame.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

void draw_flow_arrows(cv::Mat* bgr, const std::vector<FlowVector>& flow, double scale_x,
                      double scale_y) {
  for (const FlowVector& v : flow) {
    const cv::Point2d start(v.x_px * scale_x, v.y_px * scale_y);
    const cv::Point2d end((v.x_px + v.dx_px) * scale_x, (v.y_px + v.dy_px) * scale_y);
    cv::circle(*bgr, start, 1, kGreen, cv::FILLED, cv::LINE_AA);
    if (std::hypot(end.x - start.x, end.y - start.y) >= 1.0) {
      cv::arrowedLine(*bgr, start, end, kGreen, 1, cv::LINE_AA, 0, 0.3);
    }
  }
}

void draw_text_lines(cv::Mat* bgr, const std::vector<std::string>& lines) {
  if (lines.empty()) return;
  constexpr int kMargin = 4, kLineGap = 4;
  int width = 0, line_height = 0;
  for (const std::string& line : lines) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(line, kFont, kFontScale, 1, &baseline);
    width = std::max(width, size.width);
    line_height = std::max(line_height, size.height + baseline);
  }
  const int box_h = static_cast<int>(lines.size()) * (line_height + kLineGap) + kMargin;
  const cv::Rect box = cv::Rect(0, 0, width + 2 * kMargin, box_h) & cv::Rect({}, bgr->size());
  // A translucent dark box keeps the text readable on any image.
  cv::Mat roi = (*bgr)(box);
  roi.convertTo(roi, -1, 0.4, 0.0);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const int baseline_y = kMargin + static_cast<int>(i + 1) * (line_height + kLineGap) - kLineGap;
    cv::putText(*bgr, lines[i], {kMargin, baseline_y - 2}, kFont, kFontScale, kWhite, 1,
                cv::LINE_AA);
  }
}

std::vector<std::string> readout_lines(const TrialReadout& r) {
  std::vector<std::string> lines;
  if (!r.title.empty()) lines.push_back(r.title);
  lines.push_back("trial " + std::to_string(r.trial) +
                  (r.total > 0 ? " of " + std::to_string(r.total) : ""));
  lines.push_back("head " + format_deg_s(r.head_velocity_deg_s));
  lines.push_back("eye " + format_deg_s(r.eye_velocity_deg_s));
  lines.push_back("slip " + format_deg_s(r.slip_deg_s));
  return lines;
}

cv::Mat compose_trial_column(const TrialView& view, cv::Size panel) {
  if (panel.width < 1 || panel.height < 1) {
    throw std::invalid_argument("compose_trial_column: panel size must be positive");
  }
  cv::Mat column(panel.height * 2, panel.width, CV_8UC3);
  cv::Mat top = view.third_person ? resized(to_bgr(*view.third_person), panel)
                                  : missing_panel(panel, "no third-person camera");
  if (!view.readout.title.empty()) draw_text_lines(&top, {view.readout.title});
  top.copyTo(column(cv::Rect(0, 0, panel.width, panel.height)));

  cv::Mat bottom;
  if (view.eye) {
    bottom = resized(to_bgr(*view.eye), panel);
    if (view.flow) {
      draw_flow_arrows(&bottom, *view.flow, static_cast<double>(panel.width) / view.eye->width,
                       static_cast<double>(panel.height) / view.eye->height);
    }
  } else {
    bottom = missing_panel(panel, "no eye camera");
  }
  draw_text_lines(&bottom, readout_lines(view.readout));
  bottom.copyTo(column(cv::Rect(0, panel.height, panel.width, panel.height)));
  return column;
}

cv::Mat compose_first_last(const TrialView& first, const TrialView& last, cv::Size panel) {
  cv::Mat frame;
  cv::hconcat(compose_trial_column(first, panel), compose_trial_column(last, panel), frame);
  return frame;
}

const cv::Scalar kMaeColour(0, 165, 255);   // orange
const cv::Scalar kGainColour(255, 255, 0);  // cyan

LearningPanelLayout learning_panel_layout(cv::Size size) {
  constexpr int kLeft = 40, kRight = 10, kTextH = 120, kGap = 30;
  LearningPanelLayout l;
  l.text = cv::Rect(0, 0, size.width, kTextH);
  const int plot_w = size.width - kLeft - kRight;
  const int plot_h = (size.height - kTextH - 3 * kGap) / 2;
  l.mae_plot = cv::Rect(kLeft, kTextH + kGap, plot_w, plot_h);
  l.gain_plot = cv::Rect(kLeft, kTextH + 2 * kGap + plot_h, plot_w, plot_h);
  return l;
}

namespace {

std::string format_number(double value, int decimals) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

// One curve of trials 1..upto in `axes` (x over 1..n, y over 0..y_max), with its title above
// and its y range at the left.
void draw_curve(cv::Mat* panel, const cv::Rect& axes, const std::vector<double>& y, int upto,
                double y_max, const cv::Scalar& colour, const std::string& title, int decimals,
                double reference = NAN) {
  const cv::Scalar axis_colour(160, 160, 160);
  const int n = static_cast<int>(y.size());
  auto point = [&](int i, double v) {  // i: 0-based trial
    const double fx = n > 1 ? static_cast<double>(i) / (n - 1) : 0.0;
    const double fy = std::clamp(v / y_max, 0.0, 1.0);
    return cv::Point(
        axes.x + static_cast<int>(std::lround(fx * (axes.width - 1))),
        axes.y + axes.height - 1 - static_cast<int>(std::lround(fy * (axes.height - 1))));
  };
  cv::rectangle(*panel, axes, axis_colour, 1);
  if (std::isfinite(reference)) {
    cv::line(*panel, point(0, reference), point(n - 1, reference), cv::Scalar(110, 110, 110), 1);
  }
  cv::putText(*panel, title, {axes.x, axes.y - 6}, kFont, kFontScale, colour, 1, cv::LINE_AA);
  cv::putText(*panel, format_number(y_max, decimals), {2, axes.y + 10}, kFont, 0.35, axis_colour, 1,
              cv::LINE_AA);
  cv::putText(*panel, "0", {2, axes.y + axes.height}, kFont, 0.35, axis_colour, 1, cv::LINE_AA);
  cv::putText(*panel, "1", {axes.x - 3, axes.y + axes.height + 13}, kFont, 0.35, axis_colour, 1,
              cv::LINE_AA);
  const std::string last = std::to_string(n);
  int baseline = 0;
  const int w = cv::getTextSize(last, kFont, 0.35, 1, &baseline).width;
  cv::putText(*panel, last, {axes.x + axes.width - w, axes.y + axes.height + 13}, kFont, 0.35,
              axis_colour, 1, cv::LINE_AA);
  std::vector<cv::Point> pts;
  for (int i = 0; i < upto; ++i)
    if (std::isfinite(y[i])) pts.push_back(point(i, y[i]));
  if (pts.size() > 1) cv::polylines(*panel, pts, false, colour, 1, cv::LINE_AA);
  if (!pts.empty()) cv::circle(*panel, pts.back(), 3, colour, cv::FILLED, cv::LINE_AA);
}

double finite_max(const std::vector<double>& v, double floor_value) {
  double m = floor_value;
  for (double x : v)
    if (std::isfinite(x)) m = std::max(m, x);
  return m;
}

}  // namespace

cv::Mat draw_learning_panel(const LearningCurves& curves, int upto_trial,
                            const std::vector<std::string>& lines, cv::Size size) {
  const int n = static_cast<int>(curves.mae_deg_s.size());
  if (n == 0 || curves.gain.size() != curves.mae_deg_s.size()) {
    throw std::invalid_argument("draw_learning_panel: MAE and gain need one value per trial each");
  }
  if (upto_trial < 1 || upto_trial > n) {
    throw std::invalid_argument("draw_learning_panel: trial " + std::to_string(upto_trial) +
                                " is outside 1.." + std::to_string(n));
  }
  if (size.width < 160 || size.height < 200) {
    throw std::invalid_argument("draw_learning_panel: the panel must be at least 160x200");
  }
  cv::Mat panel(size, CV_8UC3, cv::Scalar(24, 24, 24));
  const LearningPanelLayout l = learning_panel_layout(size);
  cv::Mat text = panel(l.text);
  draw_text_lines(&text, lines);
  draw_curve(&panel, l.mae_plot, curves.mae_deg_s, upto_trial, finite_max(curves.mae_deg_s, 1e-9),
             kMaeColour, "MAE (deg/s) per trial", 1);
  draw_curve(&panel, l.gain_plot, curves.gain, upto_trial, finite_max(curves.gain, 1.2),
             kGainColour, "gain per trial", 2, 1.0);
  return panel;
}

const cv::Scalar kMeasuredSlipColour(0, 220, 0);  // green, as the flow's arrows
const cv::Scalar kTrueSlipColour(255, 255, 255);  // white
const cv::Scalar kSlipErrorColour(60, 60, 255);   // red

SlipPanelLayout slip_panel_layout(cv::Size size) {
  constexpr int kLeft = 40, kRight = 10, kTextH = 120, kGap = 30;
  SlipPanelLayout l;
  l.text = cv::Rect(0, 0, size.width, kTextH);
  const int plot_w = size.width - kLeft - kRight;
  const int rest = size.height - kTextH - 3 * kGap;
  const int slip_h = rest * 3 / 5;
  l.slip_plot = cv::Rect(kLeft, kTextH + kGap, plot_w, slip_h);
  l.error_plot = cv::Rect(kLeft, kTextH + 2 * kGap + slip_h, plot_w, rest - slip_h);
  return l;
}

namespace {

// Curves of y(t) for t in 0..t_max in `axes`, y over -y_max..y_max (a grey zero line), frames
// 0..upto; NaN values break the line.
void draw_signed_curves(cv::Mat* panel, const cv::Rect& axes, const std::vector<double>& t,
                        const std::vector<const std::vector<double>*>& ys,
                        const std::vector<cv::Scalar>& colours, std::size_t upto, double t_max,
                        double y_max, const std::string& title, const cv::Scalar& title_colour) {
  const cv::Scalar axis_colour(160, 160, 160);
  auto point = [&](double tt, double v) {
    const double fx = std::clamp(tt / t_max, 0.0, 1.0);
    const double fy = std::clamp(0.5 + 0.5 * v / y_max, 0.0, 1.0);
    return cv::Point(
        axes.x + static_cast<int>(std::lround(fx * (axes.width - 1))),
        axes.y + axes.height - 1 - static_cast<int>(std::lround(fy * (axes.height - 1))));
  };
  cv::rectangle(*panel, axes, axis_colour, 1);
  cv::line(*panel, point(0, 0), point(t_max, 0), cv::Scalar(110, 110, 110), 1);
  cv::putText(*panel, title, {axes.x, axes.y - 6}, kFont, kFontScale, title_colour, 1, cv::LINE_AA);
  char range[2][32];  // snprintf, not "+" + string: GCC 12 warns falsely on the latter
  std::snprintf(range[0], sizeof range[0], "+%.0f", y_max);
  std::snprintf(range[1], sizeof range[1], "-%.0f", y_max);
  cv::putText(*panel, range[0], {2, axes.y + 10}, kFont, 0.35, axis_colour, 1, cv::LINE_AA);
  cv::putText(*panel, range[1], {2, axes.y + axes.height}, kFont, 0.35, axis_colour, 1,
              cv::LINE_AA);
  cv::putText(*panel, "0 s", {axes.x - 3, axes.y + axes.height + 13}, kFont, 0.35, axis_colour, 1,
              cv::LINE_AA);
  char last[32];
  std::snprintf(last, sizeof last, "%.1f s", t_max);
  int baseline = 0;
  const int w = cv::getTextSize(last, kFont, 0.35, 1, &baseline).width;
  cv::putText(*panel, last, {axes.x + axes.width - w, axes.y + axes.height + 13}, kFont, 0.35,
              axis_colour, 1, cv::LINE_AA);
  for (std::size_t c = 0; c < ys.size(); ++c) {
    std::vector<cv::Point> pts;
    auto flush = [&] {
      if (pts.size() > 1) cv::polylines(*panel, pts, false, colours[c], 1, cv::LINE_AA);
      if (pts.size() == 1) cv::circle(*panel, pts[0], 1, colours[c], cv::FILLED);
      pts.clear();
    };
    for (std::size_t i = 0; i <= upto; ++i) {
      if (std::isfinite((*ys[c])[i])) {
        pts.push_back(point(t[i], (*ys[c])[i]));
      } else {
        flush();
      }
    }
    if (!pts.empty()) cv::circle(*panel, pts.back(), 3, colours[c], cv::FILLED, cv::LINE_AA);
    flush();
  }
}

double abs_max(const std::vector<double>& v, std::size_t upto_excl, double floor_value) {
  double m = floor_value;
  for (std::size_t i = 0; i < upto_excl; ++i)
    if (std::isfinite(v[i])) m = std::max(m, std::abs(v[i]));
  return m;
}

}  // namespace

cv::Mat draw_slip_panel(const SlipSeries& series, std::size_t upto,
                        const std::vector<std::string>& lines, cv::Size size) {
  const std::size_t n = series.t_s.size();
  if (n == 0 || series.measured.size() != n || series.truth.size() != n)
    throw std::invalid_argument(
        "draw_slip_panel: time, measured and true slip need one value per frame each");
  if (upto >= n)
    throw std::invalid_argument("draw_slip_panel: frame " + std::to_string(upto) +
                                " is outside 0.." + std::to_string(n - 1));
  if (size.width < 160 || size.height < 200)
    throw std::invalid_argument("draw_slip_panel: the panel must be at least 160x200");
  if (!(series.trial_s > 0)) throw std::invalid_argument("draw_slip_panel: trial_s must be > 0");
  cv::Mat panel(size, CV_8UC3, cv::Scalar(24, 24, 24));
  const SlipPanelLayout l = slip_panel_layout(size);
  cv::Mat text = panel(l.text);
  draw_text_lines(&text, lines);
  // One axis for the whole trial, so the curves do not rescale as the video plays.
  const double y_max = std::max(abs_max(series.measured, n, 1.0), abs_max(series.truth, n, 1.0));
  draw_signed_curves(&panel, l.slip_plot, series.t_s, {&series.truth, &series.measured},
                     {kTrueSlipColour, kMeasuredSlipColour}, upto, series.trial_s, y_max,
                     "slip (deg/s): flow vs true", kMeasuredSlipColour);
  std::vector<double> error(n);
  for (std::size_t i = 0; i < n; ++i) error[i] = series.measured[i] - series.truth[i];
  draw_signed_curves(&panel, l.error_plot, series.t_s, {&error}, {kSlipErrorColour}, upto,
                     series.trial_s, abs_max(error, n, 5.0), "flow - true (deg/s)",
                     kSlipErrorColour);
  return panel;
}

cv::Mat compose_course_frame(const cv::Mat& trial_column, const cv::Mat& slip_panel,
                             const cv::Mat& learning_panel) {
  for (const cv::Mat* m : {&slip_panel, &learning_panel}) {
    if (trial_column.type() != CV_8UC3 || m->type() != CV_8UC3 || trial_column.rows != m->rows) {
      throw std::invalid_argument(
          "compose_course_frame: the trial column and the panels must be 8-bit BGR images of one "
          "height");
    }
  }
  cv::Mat frame;
  cv::hconcat(std::vector<cv::Mat>{trial_column, slip_panel, learning_panel}, frame);
  return frame;
}

cv::Mat compose_course_frame(const cv::Mat& trial_column, const cv::Mat& learning_panel) {
  if (trial_column.type() != CV_8UC3 || learning_panel.type() != CV_8UC3 ||
      trial_column.rows != learning_panel.rows) {
    throw std::invalid_argument(
        "compose_course_frame: the trial column and the learning panel must be 8-bit BGR images "
        "of one height");
  }
  cv::Mat frame;
  cv::hconcat(trial_column, learning_panel, frame);
  return frame;
}

cv::Mat compose_grid(const std::vector<cv::Mat>& tiles, const std::vector<std::string>& titles,
                     int columns, cv::Size tile) {
  if (tiles.empty()) throw std::invalid_argument("compose_grid: no tiles");
  if (columns < 1) throw std::invalid_argument("compose_grid: columns must be at least 1");
  if (tile.width < 1 || tile.height < 1) {
    throw std::invalid_argument("compose_grid: tile size must be positive");
  }
  const int n = static_cast<int>(tiles.size());
  const int rows = (n + columns - 1) / columns;
  cv::Mat grid = cv::Mat::zeros(rows * tile.height, columns * tile.width, CV_8UC3);
  for (int i = 0; i < n; ++i) {
    if (tiles[i].type() != CV_8UC3) {
      throw std::invalid_argument("compose_grid: tile " + std::to_string(i) +
                                  " is not an 8-bit BGR image");
    }
    cv::Mat t = resized(tiles[i], tile).clone();
    if (i < static_cast<int>(titles.size()) && !titles[i].empty()) {
      draw_text_lines(&t, {titles[i]});
    }
    t.copyTo(grid(cv::Rect((i % columns) * tile.width, (i / columns) * tile.height, tile.width,
                           tile.height)));
  }
  return grid;
}

struct VideoFileWriter::Impl {
  std::unique_ptr<VideoEncoder> writer;  // from the video codec module (vision/video_codec.h)
};

VideoFileWriter::VideoFileWriter(const std::string& path, cv::Size size, double fps)
    : path_(path), size_(size), impl_(std::make_unique<Impl>()) {
  namespace fs = std::filesystem;
  if (size.width < 2 || size.height < 2 || size.width % 2 || size.height % 2 || !(fps > 0.0)) {
    std::ostringstream e;
    e << "video " << path << ": frame size " << size.width << "x" << size.height << " at " << fps
      << " fps is not usable; width and height must be even and positive, fps positive";
    throw std::invalid_argument(e.str());
  }
  const fs::path target(path);
  if (target.extension() != ".mp4") {
    throw std::runtime_error("video " + path + ": the file name must end in .mp4 (H.264 in MP4)");
  }
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw std::runtime_error("video " + path + ": folder " + folder.string() +
                             " does not exist; create it or choose another output folder");
  }
  if (::access(folder.c_str(), W_OK) != 0) {
    throw std::runtime_error("video " + path + ": folder " + folder.string() +
                             " is not writable; choose another output folder");
  }
  partial_path_ = (folder / (target.stem().string() + ".partial.mp4")).string();
  // access() says yes to root everywhere; creating the file is the real test.
  if (std::FILE* probe = std::fopen(partial_path_.c_str(), "wb")) {
    std::fclose(probe);
  } else {
    throw std::runtime_error("video " + path + ": cannot create files in " + folder.string() +
                             "; choose a writable output folder");
  }
  const VideoCodec& codec = video_codec();
  if ((impl_->writer = codec.open_encoder(partial_path_, "avc1", fps, size))) {
    codec_ = "avc1";
  } else if ((impl_->writer = codec.open_encoder(partial_path_, "mp4v", fps, size))) {
    codec_ = "mp4v";
    std::cerr << "warning: video " << path
              << ": this OpenCV/FFmpeg has no H.264 encoder; writing MPEG-4 Part 2 (mp4v) "
                 "instead\n";
  } else {
    fs::remove(partial_path_, ec);
    throw std::runtime_error("video " + path +
                             ": cv::VideoWriter (FFmpeg) opened neither H.264 (avc1) nor MPEG-4 "
                             "(mp4v); install an OpenCV built with FFmpeg video I/O");
  }
}

VideoFileWriter::~VideoFileWriter() {
  if (!closed_) {
    impl_->writer->release();
    std::error_code ec;
    std::filesystem::remove(partial_path_, ec);
  }
}

void VideoFileWriter::write(const cv::Mat& bgr) {
  if (closed_) throw std::logic_error("video " + path_ + ": write() after close()");
  if (bgr.type() != CV_8UC3 || bgr.size() != size_) {
    std::ostringstream e;
    e << "video " << path_ << ": frame " << frames_ << " is " << bgr.cols << "x" << bgr.rows
      << " with " << bgr.channels() << " channels, the video is " << size_.width << "x"
      << size_.height << " BGR";
    throw std::invalid_argument(e.str());
  }
  impl_->writer->write(bgr);
  ++frames_;
}

void VideoFileWriter::close() {
  if (closed_) return;
  closed_ = true;
  impl_->writer->release();
  std::error_code ec;
  if (frames_ == 0) {
    std::filesystem::remove(partial_path_, ec);
    throw std::runtime_error("video " + path_ + ": no frames were written; nothing saved");
  }
  // Checked before it takes the final name: a video there is always a complete one.
  const VideoInfo info = read_video_info(partial_path_);
  if (info.frames != frames_ || info.width != size_.width || info.height != size_.height) {
    std::filesystem::remove(partial_path_, ec);
    std::ostringstream e;
    e << "video " << path_ << ": reads back as " << info.frames << " frames of " << info.width
      << "x" << info.height << ", " << frames_ << " of " << size_.width << "x" << size_.height
      << " were written";
    throw std::runtime_error(e.str());
  }
  std::filesystem::rename(partial_path_, path_, ec);
  if (ec) {
    std::filesystem::remove(partial_path_, ec);
    throw std::runtime_error("video " + path_ + ": could not move the finished file into place (" +
                             ec.message() + ")");
  }
  codec_ = info.fourcc;
}

VideoInfo read_video_info(const std::string& path) {
  const std::unique_ptr<VideoDecoder> capture = video_codec().open_decoder(path);
  if (!capture) {
    throw std::runtime_error("video " + path + ": cannot be opened for reading");
  }
  VideoInfo info;
  info.fourcc = capture->fourcc();
  info.width = capture->width();
  info.height = capture->height();
  info.fps = capture->fps();
  cv::Mat frame;
  while (capture->read(&frame)) ++info.frames;
  return info;
}

void write_png(const std::string& path, const cv::Mat& bgr) {
  std::vector<unsigned char> bytes;
  if (bgr.empty() || !video_codec().encode_png(bgr, &bytes)) {
    throw std::runtime_error("snapshot " + path + ": the image could not be encoded as PNG");
  }
  write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace vorbench::vision
