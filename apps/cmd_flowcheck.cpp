// `vorbench flowcheck [--fps F] [--size WxH] [--methods lk,dis,farneback] [--duration S]`:
// with the simulated head and the eyes fixed to it, sweeps neck yaw and pitch at 30, 90 and
// 150 deg/s peak (1 Hz), measures the left eye's retinal slip with each optical-flow method and
// compares it with MuJoCo's ground truth (the camera's rotation plus the eye's translation, for
// the point of the target plane on the earlier frame's optical axis). Prints per method, plane
// and speed the slope, RMS error and ms/frame; last line `flow_slope_min: X` (default method).
// With --sensor, characterises the flow as the loop's sensor instead (vision/flow_sensor.h): for
// every frame rate of --sensor-fps, size of --sensor-sizes and method of --methods, the latency
// of the slip the loop gets after a step of head velocity and on sinusoids, its gain, bias and
// noise per frame; last line `flow_latency_ms: X` (the first case's mean step latency). With
// --texture KIND,... the same for each target texture (models/noise_texture.h), each variant
// model built into a temporary folder by the model builder; per case the frames with a valid
// flow, the mean vectors used and the mean confidence.
// With --coverage, whether the eye ever sees past the textured target (vision/flow_sensor.h,
// measure_gaze_coverage): gaze over the joints' range, horizontal and vertical, eyes alone and
// neck with eyes; with --trace FILE, the gaze and eye excursions of a run's trace beside it.
#include <unistd.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "apps/command.h"
#include "models/mjcf_builder.h"
#include "models/noise_texture.h"
#include "sim/sim_backend.h"
#include "vision/flow_check.h"
#include "vision/flow_sensor.h"

namespace vorbench::app {
namespace {

// "320x240" -> {320, 240}.
std::pair<int, int> parse_size(const std::string& text, const std::string& option = "--size") {
  std::istringstream in(text);
  int w = 0, h = 0;
  char x = 0;
  std::string rest;
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || (in >> rest) || w < 16 || h < 16) {
    throw std::invalid_argument(option + " \"" + text +
                                "\": give the eye image size as WxH, e.g. 320x240 (16 px or more)");
  }
  return {w, h};
}

std::vector<vorbench::vision::FlowMethod> parse_methods(const std::string& text) {
  std::vector<vorbench::vision::FlowMethod> methods;
  std::istringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (!name.empty()) methods.push_back(vorbench::vision::parse_flow_method(name));
  }
  if (methods.empty()) throw std::invalid_argument("--methods: name at least one method");
  return methods;
}

vorbench::vision::CameraPose left_eye_pose(const vorbench::sim::SimBackend& backend) {
  const vorbench::sim::CameraGroundTruth gt =
      backend.camera_ground_truth(vorbench::Camera::kLeftEye);
  return vorbench::vision::CameraPose::from_row_major(gt.rotation_world_from_camera.data(),
                                                      gt.position_m.data());
}

struct FlowCheckArgs {
  double fps = 30.0;
  std::string size = "320x240";
  std::string methods = "lk,dis,farneback";
  double duration_s = 1.0;
  double target_distance_m = 1.0;
  double fovy_deg = 50.0;
  std::string model;
  bool sensor = false;
  std::string sensor_fps = "30,60,100";
  std::string sensor_sizes = "160x120,320x240";
  std::string frequencies_hz = "2";
  double step_velocity_deg_s = 60.0;
  int steps = 16;
  std::string textures = "noise";
  bool coverage = false;
  double coverage_step_deg = 1.0;
  double coverage_print_deg = 5.0;
  std::string trace;
  std::string trace_plane = "horizontal";
};

// A variant of the project's head model, built by the model builder into a temporary folder
// that is removed with this object.
class VariantModel {
 public:
  VariantModel(const std::string& texture, bool textured_surround) {
    namespace fs = std::filesystem;
    dir_ = fs::temp_directory_path() /
           ("vorbench-flowcheck-" + texture + (textured_surround ? "" : "-front") + "-" +
            std::to_string(::getpid()));
    vorbench::models::ModelBuildOptions options;
    options.out_dir = dir_.string();
    options.texture_kind = texture;
    options.textured_surround = textured_surround;
    try {
      path_ = vorbench::models::build_icub_head_model(VORBENCH_SOURCE_DIR, options).mjcf_path;
    } catch (...) {
      std::error_code ignored;
      fs::remove_all(dir_, ignored);
      throw;
    }
  }
  ~VariantModel() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  VariantModel(const VariantModel&) = delete;
  VariantModel& operator=(const VariantModel&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::filesystem::path dir_;
  std::string path_;
};

// "noise,uniform" -> the kinds, each checked (the error names the choices).
std::vector<std::string> parse_textures(const std::string& text) {
  std::vector<std::string> kinds;
  std::istringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (name.empty()) continue;
    try {
      kinds.push_back(vorbench::models::find_texture_kind(name).name);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--texture: ") + e.what() +
                                  ". Fix: e.g. --texture noise,coarse,faint,uniform");
    }
  }
  if (kinds.empty()) throw std::invalid_argument("--texture: name at least one texture kind");
  return kinds;
}

// "30,60,100" -> {30, 60, 100}, each > 0; `option` names the flag in the error.
std::vector<double> parse_positive_list(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !(v > 0.0)) {
      throw std::invalid_argument(option + " \"" + text + "\": \"" + item +
                                  "\" is not a positive number. Fix: give a comma-separated list, "
                                  "e.g. " +
                                  option + " 30,60");
    }
    values.push_back(v);
  }
  if (values.empty()) throw std::invalid_argument(option + ": give at least one value");
  return values;
}

vorbench::sim::SimBackendOptions sim_options(const FlowCheckArgs& a, double fps, int width,
                                             int height) {
  vorbench::sim::SimBackendOptions sim;
  sim.model_path = a.model;
  sim.fps = fps;
  sim.eye_width_px = width;
  sim.eye_height_px = height;
  sim.eye_fovy_deg = a.fovy_deg;
  return sim;
}

// The model's target plane faces the eyes at the zero pose, target_distance_m along their
// optical axis.
std::pair<Eigen::Vector3d, Eigen::Vector3d> target_plane(vorbench::sim::SimBackend& backend,
                                                         double target_distance_m) {
  backend.set_joints_deg({0, 0, 0, 0, 0, 0});
  const vorbench::vision::CameraPose rest = left_eye_pose(backend);
  const Eigen::Vector3d normal = rest.world_from_camera.col(2);
  return {rest.position_m + target_distance_m * normal, normal};
}

void run_flow_sensor(const FlowCheckArgs& a) {
  namespace vision = vorbench::vision;
  const std::vector<double> rates = parse_positive_list(a.sensor_fps, "--sensor-fps");
  std::vector<std::pair<int, int>> sizes;
  {
    std::istringstream in(a.sensor_sizes);
    std::string item;
    while (std::getline(in, item, ','))
      if (!item.empty()) sizes.push_back(parse_size(item, "--sensor-sizes"));
    if (sizes.empty()) throw std::invalid_argument("--sensor-sizes: give at least one WxH");
  }
  const std::vector<vision::FlowMethod> methods = parse_methods(a.methods);
  const std::vector<double> frequencies = parse_positive_list(a.frequencies_hz, "--frequencies");
  for (double f : frequencies) {
    if (f < vorbench::kMinMotionFrequencyHz || f > vorbench::kMaxMotionFrequencyHz) {
      std::ostringstream m;
      m << "--frequencies: " << f << " Hz is outside the head motion's 0.05-5 Hz. Fix: give "
        << "frequencies between 0.05 and 5, e.g. --frequencies 0.5,1,2,5";
      throw std::invalid_argument(m.str());
    }
  }
  if (a.steps < 2 || a.steps > 1000)
    throw std::invalid_argument("--steps " + std::to_string(a.steps) +
                                ": give 2 to 1000 steps (phases over a frame), e.g. --steps 16");
  if (!(a.step_velocity_deg_s > 0.0 && a.step_velocity_deg_s <= 200.0))
    throw std::invalid_argument(
        "--step-velocity must be in (0, 200] deg/s (the neck's range "
        "holds 0.2 s at 200 deg/s). Fix: e.g. --step-velocity 60");
  const std::vector<std::string> textures = parse_textures(a.textures);
  if (!a.model.empty() && (textures.size() > 1 || textures.front() != "noise"))
    throw std::invalid_argument(
        "--texture builds variants of the project's model; it cannot vary --model " + a.model +
        ". Fix: drop --model, or drop --texture");
  std::vector<vision::FlowSensorReport> reports;
  const std::size_t cases = textures.size() * rates.size() * sizes.size() * methods.size();
  const auto start = std::chrono::steady_clock::now();
  // Each case after it ends: the cases so far give the time per case (a larger image or a
  // higher rate takes longer, so the estimate is rough until the grid has been sampled).
  auto progress = [&](const vision::FlowSensorOptions& o) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::size_t done = reports.size();
    std::cerr << "flowcheck --sensor: case " << done << " of " << cases << " ("
              << vision::flow_method_name(o.method) << " " << o.width << "x" << o.height << " "
              << o.fps << " fps " << o.texture << ") done, " << std::lround(elapsed) << " s, about "
              << std::lround(elapsed * (cases - done) / done) << " s left\n";
  };
  for (const std::string& texture : textures) {
    std::unique_ptr<VariantModel> variant;
    if (texture != "noise") variant = std::make_unique<VariantModel>(texture, true);
    for (double fps : rates) {
      for (const auto& [width, height] : sizes) {
        FlowCheckArgs args = a;
        if (variant) args.model = variant->path();
        vorbench::sim::SimBackend backend(sim_options(args, fps, width, height));
        const auto [plane_point, plane_normal] = target_plane(backend, a.target_distance_m);
        const vision::CameraPoseProbe probe = [&backend] { return left_eye_pose(backend); };
        for (vision::FlowMethod method : methods) {
          vision::FlowSensorOptions o;
          o.fps = fps;
          o.width = width;
          o.height = height;
          o.method = method;
          o.frequencies_hz = frequencies;
          o.step_velocity_deg_s = a.step_velocity_deg_s;
          o.steps = a.steps;
          o.texture = texture;
          reports.push_back(
              vision::measure_flow_sensor(backend, probe, plane_point, plane_normal, o));
          progress(o);
        }
      }
    }
  }
  std::cout << "flowcheck --sensor: steps of " << a.step_velocity_deg_s << " deg/s (" << a.steps
            << " phases over a frame), sinusoids of 60 deg/s peak, loop step 2 ms\n";
  vision::print_flow_sensor(reports, std::cout);
  std::cout << "flow_latency_ms: " << reports.front().step_latency_ms << "\n";
}

// A run's trace: the largest |eye_pos_deg| and |gaze| (head position, the integral of
// head_vel_deg_s about its mean, plus the eye position), in degrees.
std::pair<double, double> trace_excursions(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw std::invalid_argument("--trace " + path +
                                ": cannot read it. Fix: give a run's trace_last.csv or "
                                "trace_first.csv");
  std::string header;
  std::getline(in, header);
  std::vector<std::string> names;
  {
    std::istringstream h(header);
    std::string name;
    while (std::getline(h, name, ',')) names.push_back(name);
  }
  auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return i;
    throw std::invalid_argument("--trace " + path + ":1: no column " + name +
                                ". Fix: give a run's trace_last.csv (columns t_s, "
                                "head_vel_deg_s, eye_pos_deg)");
  };
  const std::size_t ct = column("t_s"), cv = column("head_vel_deg_s"), ce = column("eye_pos_deg");
  std::vector<double> t, v, e;
  std::string line;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::istringstream l(line);
    std::string cell;
    while (std::getline(l, cell, ',')) cells.push_back(cell);
    try {
      if (cells.size() != names.size()) throw std::invalid_argument("cells");
      t.push_back(std::stod(cells[ct]));
      v.push_back(std::stod(cells[cv]));
      e.push_back(std::stod(cells[ce]));
    } catch (const std::exception&) {
      throw std::invalid_argument("--trace " + path + ":" + std::to_string(line_no) +
                                  ": not a row of " + std::to_string(names.size()) +
                                  " numbers. Fix: give the run's trace file unedited");
    }
  }
  if (t.size() < 2)
    throw std::invalid_argument("--trace " + path +
                                ": fewer than 2 rows. Fix: give a run's trace_last.csv");
  // The head's position: the velocity's integral about its mean (engine/head_motion.h's
  // sinusoid sits at -A cos(2 pi f t), zero-mean over the trial's whole periods).
  std::vector<double> head(t.size(), 0.0);
  double mean = 0.0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    head[i] = head[i - 1] + 0.5 * (v[i] + v[i - 1]) * (t[i] - t[i - 1]);
    mean += head[i];
  }
  mean /= static_cast<double>(t.size());
  double eye_max = 0.0, gaze_max = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    eye_max = std::max(eye_max, std::abs(e[i]));
    gaze_max = std::max(gaze_max, std::abs(head[i] - mean + e[i]));
  }
  return {eye_max, gaze_max};
}

void run_gaze_coverage(const FlowCheckArgs& a) {
  namespace vision = vorbench::vision;
  if (!a.model.empty())
    throw std::invalid_argument(
        "--coverage builds variants of the project's model; it cannot use --model " + a.model +
        ". Fix: drop --model");
  const auto [width, height] = parse_size(a.size);
  if (!(a.fps > 0.0)) throw std::invalid_argument("--fps must be positive");
  if (!(a.coverage_step_deg >= 0.1 && a.coverage_step_deg <= 10.0))
    throw std::invalid_argument(
        "--coverage-step must be 0.1 to 10 deg. Fix: e.g. --coverage-step 1");
  if (a.trace_plane != "horizontal" && a.trace_plane != "vertical")
    throw std::invalid_argument("--trace-plane must be horizontal or vertical, not '" +
                                a.trace_plane + "'. Fix: give the run's plane (its summary.json)");
  std::pair<double, double> excursion{std::nan(""), std::nan("")};
  if (!a.trace.empty()) excursion = trace_excursions(a.trace);  // bad input before the renders
  const std::vector<std::string> textures = parse_textures(a.textures);
  if (textures.size() != 1)
    throw std::invalid_argument("--coverage sweeps one texture, --texture " + a.textures +
                                " names " + std::to_string(textures.size()) +
                                ". Fix: e.g. --texture noise");
  const std::string texture = textures.front();
  FlowCheckArgs box_args = a, front_args = a;
  std::unique_ptr<VariantModel> box_model;
  if (texture != "noise") box_model = std::make_unique<VariantModel>(texture, true);
  const VariantModel front_model(texture, false);
  if (box_model) box_args.model = box_model->path();
  front_args.model = front_model.path();
  vorbench::sim::SimBackend box(sim_options(box_args, a.fps, width, height));
  vorbench::sim::SimBackend front(sim_options(front_args, a.fps, width, height));
  auto renderer = [](vorbench::sim::SimBackend& backend) {
    return [&backend](const std::array<double, 6>& joints) {
      backend.set_joints_deg(joints);
      vorbench::CameraFrame frame;
      if (!backend.capture(vorbench::Camera::kLeftEye, &frame))
        throw std::runtime_error("flowcheck --coverage: the sim backend rendered no left eye");
      return frame;
    };
  };
  // The geometry the coverage follows: the eye's place in the target box at the zero pose.
  box.set_joints_deg({0, 0, 0, 0, 0, 0});
  const vorbench::sim::CameraGroundTruth left = box.camera_ground_truth(vorbench::Camera::kLeftEye);
  const vorbench::sim::CameraGroundTruth right =
      box.camera_ground_truth(vorbench::Camera::kRightEye);
  double baseline = 0.0;
  for (int i = 0; i < 3; ++i)
    baseline +=
        (left.position_m[i] - right.position_m[i]) * (left.position_m[i] - right.position_m[i]);
  vorbench::models::ModelBuildOptions model;
  vision::GazeCoverageOptions o;
  o.step_deg = a.coverage_step_deg;
  o.frame_period_s = box.frame_period_s();
  const auto start = std::chrono::steady_clock::now();
  double next_report = 0.1;
  o.progress = [&](double done, double total) {
    if (!(done >= next_report * total) || done <= 0.0) return;
    next_report = std::floor(10.0 * done / total) / 10.0 + 0.1;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "flowcheck --coverage: " << std::lround(100.0 * done / total) << " % of " << total
              << " deg of gaze, " << std::lround(elapsed) << " s, about "
              << std::lround(elapsed * (total - done) / done) << " s left\n";
  };
  const vision::GazeCoverageReport report =
      vision::measure_gaze_coverage(renderer(box), renderer(front), o);
  std::cout << "flowcheck --coverage: " << width << "x" << height << ", fovy " << a.fovy_deg
            << " deg, central " << o.central_fraction * 100 << " % of width and height, texture "
            << texture << "; target " << model.target_width_m << " x " << model.target_height_m
            << " m at " << model.target_distance_m << " m, its centre on the eyes' midline; "
            << "left eye " << 0.5 * std::sqrt(baseline) << " m left of it, " << left.position_m[2]
            << " m above the floor (bottom of the textured box "
            << "0.005 m); cover: textured fraction (" << o.cell_px
            << " px cells, grey sd >= " << o.min_sd
            << "); box: front plane and surround textured, target: front plane only\n";
  vision::print_gaze_coverage(report, a.coverage_print_deg, std::cout);
  if (!a.trace.empty()) {
    const vorbench::Plane plane =
        a.trace_plane == "horizontal" ? vorbench::Plane::kHorizontal : vorbench::Plane::kVertical;
    double first_drop = std::nan("");
    for (const vision::GazeCoverageDrop& d : report.drops) {
      if (d.plane == plane && d.with_neck && !(d.target_deg >= first_drop))
        first_drop = d.target_deg;
    }
    std::cout << "run_trace: " << a.trace << " (" << a.trace_plane << "): eye excursion "
              << excursion.first << " deg, gaze (head + eye) excursion " << excursion.second
              << " deg; the front plane leaves the central region first at " << first_drop
              << " deg of gaze (neck + eye)\n";
  }
  double eye_drop = std::nan("");
  for (const vision::GazeCoverageDrop& d : report.drops) {
    if (d.plane == vorbench::Plane::kHorizontal && d.with_neck && !(d.target_deg >= eye_drop))
      eye_drop = d.target_deg;
  }
  std::cout << "target_coverage_drop_deg: " << eye_drop << "\n";
}

void run_flowcheck(const FlowCheckArgs& a) {
  namespace vision = vorbench::vision;
  if (a.coverage && a.sensor)
    throw std::invalid_argument(
        "--coverage and --sensor are two measurements. Fix: run flowcheck once with each");
  if (a.coverage) {
    run_gaze_coverage(a);
    return;
  }
  if (a.sensor) {
    run_flow_sensor(a);
    return;
  }
  const auto [width, height] = parse_size(a.size);
  if (!(a.fps > 0.0)) throw std::invalid_argument("--fps must be positive");
  if (!(a.duration_s > 0.0)) throw std::invalid_argument("--duration must be positive");

  vorbench::sim::SimBackend backend(sim_options(a, a.fps, width, height));
  const auto [plane_point, plane_normal] = target_plane(backend, a.target_distance_m);

  vision::FlowCheckOptions options;
  options.fps = a.fps;
  options.width = width;
  options.height = height;
  options.duration_s = a.duration_s;
  options.methods = parse_methods(a.methods);
  options.reported_method = options.methods.front();
  const vision::FlowCheckSource source = vision::head_backend_flow_source(
      backend, vorbench::Camera::kLeftEye, [&backend] { return left_eye_pose(backend); },
      backend.frame_period_s(), plane_point, plane_normal);
  const vision::FlowCheckReport report = vision::run_flow_check(source, options);
  vision::print_flow_check(report, options, std::cout);
}

const vorbench::app::CommandRegistration kFlowCheck{
    "53-flowcheck", [](CLI::App& app) {
      auto* cmd = app.add_subcommand(
          "flowcheck", "Measure optical-flow slip against MuJoCo's ground truth (sim backend)");
      auto args = std::make_shared<FlowCheckArgs>();
      cmd->add_option("--fps", args->fps, "Eye camera frame rate")->capture_default_str();
      cmd->add_option("--size", args->size, "Eye image size WxH")->capture_default_str();
      cmd->add_option("--methods", args->methods,
                      "Comma-separated flow methods; the first gives flow_slope_min")
          ->capture_default_str();
      cmd->add_option("--duration", args->duration_s, "Seconds filmed per case")
          ->capture_default_str();
      cmd->add_option("--fovy", args->fovy_deg, "Eye camera vertical field of view, deg")
          ->capture_default_str();
      cmd->add_option("--target-distance", args->target_distance_m,
                      "Distance of the model's target plane from the eyes, m")
          ->capture_default_str();
      cmd->add_option("--model", args->model, "MJCF (default: the one the build wrote)");
      cmd->add_flag("--sensor", args->sensor,
                    "Characterise the flow as the loop's sensor: latency, gain, bias, noise");
      cmd->add_option("--sensor-fps", args->sensor_fps, "With --sensor: frame rates, e.g. 30,60")
          ->capture_default_str();
      cmd->add_option("--sensor-sizes", args->sensor_sizes,
                      "With --sensor: eye image sizes, e.g. 160x120,320x240")
          ->capture_default_str();
      cmd->add_option("--frequencies", args->frequencies_hz,
                      "With --sensor: sinusoid frequencies (Hz) for phase lag and Bode")
          ->capture_default_str();
      cmd->add_option("--step-velocity", args->step_velocity_deg_s,
                      "With --sensor: head velocity of the steps, deg/s")
          ->capture_default_str();
      cmd->add_option("--steps", args->steps, "With --sensor: steps (phases over a frame)")
          ->capture_default_str();
      cmd->add_option("--texture", args->textures,
                      "With --sensor: target textures to measure, of noise (default), coarse, "
                      "faint, uniform (variant models built into a temporary folder); with "
                      "--coverage: the texture of the sweep")
          ->capture_default_str();
      cmd->add_flag("--coverage", args->coverage,
                    "Sweep the gaze over the joints' range: the eye image's textured fraction "
                    "and the flow there (does the eye see past the target?)");
      cmd->add_option("--coverage-step", args->coverage_step_deg,
                      "With --coverage: gaze spacing of the sweep, deg")
          ->capture_default_str();
      cmd->add_option("--coverage-print", args->coverage_print_deg,
                      "With --coverage: print a row every this many deg of gaze")
          ->capture_default_str();
      cmd->add_option("--trace", args->trace,
                      "With --coverage: a run's trace_last.csv whose eye and gaze excursions "
                      "to compare");
      cmd->add_option("--trace-plane", args->trace_plane,
                      "With --trace: the run's plane, horizontal or vertical")
          ->capture_default_str();
      cmd->callback([args] { run_flowcheck(*args); });
    }};

}  // namespace
}  // namespace vorbench::app
