// The simulated head in the command line: the `sim` head backend for `vorbench run --backend sim`
// and `vorbench sim bench` (physics steps/s, eye frames/s at 320x240 and 640x480).
// Backend options read (all optional): sim_model (MJCF path), sim_physics_dt_ms, sim_fps,
// sim_fovy_deg, sim_eye_width, sim_eye_height.
#include <iostream>

#include "apps/command.h"
#include "experiment/backend_registry.h"
#include "sim/sim_backend.h"
#include "sim/sim_benchmark.h"

namespace vorbench::app {
namespace {

const vorbench::experiment::BackendRegistration kSimBackend{
    "sim", [](const vorbench::experiment::BackendOptions& o) {
      return vorbench::sim::make_sim_backend(o);
    }};

const vorbench::app::CommandRegistration kSim{
    "52-sim", [](CLI::App& app) {
      auto* sim = app.add_subcommand("sim", "The simulated iCub head (MuJoCo + OSMesa)");
      sim->require_subcommand(1);
      auto* bench = sim->add_subcommand("bench", "Physics steps/s and rendered frames/s");
      auto model = std::make_shared<std::string>();
      bench->add_option("--model", *model, "MJCF (default: the one the build wrote)");
      bench->callback([model] { vorbench::sim::print_sim_benchmark(std::cout, *model); });
    }};

}  // namespace
}  // namespace vorbench::app
