// `vorbench flowcheck [--fps F] [--size WxH] [--methods lk,dis,farneback] [--duration S]`:
// with the simulated head and the eyes fixed to it, sweeps neck yaw and pitch at 30, 90 and
// 150 deg/s peak (1 Hz), measures the left eye's retinal slip with each optical-flow method and
// compares it with MuJoCo's ground truth (the camera's rotation plus the eye's translation, for
// the point of the target plane on the earlier frame's optical axis). Prints per method, plane
// and speed the slope, RMS error and ms/frame; last line `flow_slope_min: X` (default method).
// With --sensor, characterises the flow as the loop's sensor instead (vision/flow_sensor.h): for
// every frame rate of --sensor-fps, size of --sensor-sizes and method of --methods, the latency
// of the slip the loop gets after a step of head velocity and on sinusoids, its gain, bias and
// noise per frame; last line `flow_latency_ms: X` (the first case's mean step latency).
#include <Eigen/Core>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "apps/command.h"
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
};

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
  std::vector<vision::FlowSensorReport> reports;
  for (double fps : rates) {
    for (const auto& [width, height] : sizes) {
      vorbench::sim::SimBackend backend(sim_options(a, fps, width, height));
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
        reports.push_back(
            vision::measure_flow_sensor(backend, probe, plane_point, plane_normal, o));
      }
    }
  }
  std::cout << "flowcheck --sensor: steps of " << a.step_velocity_deg_s << " deg/s (" << a.steps
            << " phases over a frame), sinusoids of 60 deg/s peak, loop step 2 ms\n";
  vision::print_flow_sensor(reports, std::cout);
  std::cout << "flow_latency_ms: " << reports.front().step_latency_ms << "\n";
}

void run_flowcheck(const FlowCheckArgs& a) {
  namespace vision = vorbench::vision;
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
      cmd->callback([args] { run_flowcheck(*args); });
    }};

}  // namespace
}  // namespace vorbench::app
