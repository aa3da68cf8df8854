// `vorbench snapshot [--joints "p r y t v g"] [--out DIR]`: renders the simulated head at a joint
// configuration (degrees: neck pitch, roll, yaw, eyes tilt, version, vergence, in the head
// backend's convention) and writes left.png, right.png and scene.png.
#include <array>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "apps/command.h"
#include "models/png_writer.h"
#include "sim/sim_backend.h"

namespace vorbench::app {
namespace {

std::array<double, 6> parse_joints(const std::string& text) {
  std::istringstream in(text);
  std::array<double, 6> joints{};
  for (auto& j : joints) {
    if (!(in >> j)) {
      throw std::invalid_argument("--joints \"" + text +
                                  "\": give six numbers in degrees, \"pitch roll yaw tilt "
                                  "version vergence\"");
    }
  }
  std::string extra;
  if (in >> extra) {
    throw std::invalid_argument("--joints \"" + text + "\": more than six values ('" + extra +
                                "')");
  }
  return joints;
}

const vorbench::app::CommandRegistration kSnapshot{
    "51-snapshot", [](CLI::App& app) {
      auto* cmd = app.add_subcommand(
          "snapshot", "Render the simulated head's eye cameras and a third-person view to PNG");
      struct Args {
        std::string joints = "0 0 0 0 0 0";
        std::string out = "results/snapshot";
        vorbench::sim::SimBackendOptions options;
      };
      auto args = std::make_shared<Args>();
      cmd->add_option("--joints", args->joints,
                      "\"pitch roll yaw tilt version vergence\" in degrees")
          ->capture_default_str();
      cmd->add_option("--out", args->out, "Output folder")->capture_default_str();
      cmd->add_option("--model", args->options.model_path,
                      "MJCF (default: the one the build wrote)");
      cmd->add_option("--fovy", args->options.eye_fovy_deg,
                      "Eye camera vertical field of view, deg")
          ->capture_default_str();
      cmd->add_option("--width", args->options.eye_width_px, "Eye image width, px (0: the model's)")
          ->capture_default_str();
      cmd->add_option("--height", args->options.eye_height_px,
                      "Eye image height, px (0: the model's)")
          ->capture_default_str();
      cmd->callback([args] {
        const auto joints = parse_joints(args->joints);
        vorbench::sim::SimBackend backend(args->options);
        backend.set_joints_deg(joints);
        std::filesystem::create_directories(args->out);
        const std::pair<vorbench::Camera, const char*> cameras[] = {
            {vorbench::Camera::kLeftEye, "left.png"},
            {vorbench::Camera::kRightEye, "right.png"},
            {vorbench::Camera::kScene, "scene.png"}};
        for (const auto& [camera, file] : cameras) {
          vorbench::CameraFrame frame;
          backend.capture(camera, &frame);
          const std::string path = (std::filesystem::path(args->out) / file).string();
          vorbench::models::write_png_rgb(path, frame.width, frame.height, frame.rgb);
          std::cout << "wrote " << path << " (" << frame.width << "x" << frame.height << ", fx "
                    << frame.fx_px << " px)\n";
        }
      });
    }};

}  // namespace
}  // namespace vorbench::app
