// `vorbench serve`: a YARP-speaking iCub head (control board, IMU and, with a camera backend,
// eye cameras) registered with a YARP name server, or with --nameserver serving one itself.
// Runs until SIGINT/SIGTERM (or --duration-s), then unregisters and closes every port.
#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

#include "apps/command.h"
#include "experiment/backend_registry.h"
#include "robot/head_emulator.h"
#include "robot/name_client.h"
#include "robot/name_server.h"

namespace vorbench::app {
namespace {

volatile std::sig_atomic_t g_stop_requested = 0;

extern "C" void request_stop(int) { g_stop_requested = 1; }

struct ServeArgs {
  std::string yarp_server;
  bool nameserver = false;
  std::string robot = "/icub";
  std::string backend = "kinematic";
  std::string listen = "127.0.0.1";
  double rate_hz = 100.0;
  double latency_ms = 4.0;
  double jitter_ms = 1.0;
  std::uint64_t seed = 1;
  double encoder_resolution_deg = 0.01;
  double velocity_timeout_ms = vorbench::robot::kDefaultVelocityTimeoutMs;
  double duration_s = 0.0;
  int max_connections = vorbench::robot::kDefaultMaxConnectionsPerPort;
  double idle_timeout_s = vorbench::robot::kDefaultIdleTimeoutS;
  bool fake_state_ext = false;
  bool fake_gyro = false;
  bool freeze_neck = false;
};

// Any registered backend except the one that would talk to a robot itself.
std::unique_ptr<vorbench::HeadBackend> make_serve_backend(const std::string& name) {
  if (name == "yarp") {
    throw std::invalid_argument(
        "--backend: yarp drives a robot; serve needs a head behind its "
        "ports (e.g. kinematic or sim)");
  }
  return vorbench::experiment::make_backend(name, {{"render", "true"}});
}

void serve(const ServeArgs& args) {
  if (args.robot.empty() || args.robot[0] != '/') {
    throw std::invalid_argument("--robot: '" + args.robot + "' must start with '/' (e.g. /icub)");
  }
  if (args.rate_hz <= 0 || args.rate_hz > 2000) {
    throw std::invalid_argument("--rate-hz: must be in (0, 2000]");
  }
  if (args.max_connections < 1 ||
      args.max_connections > vorbench::robot::kMaxConnectionsPerProcess) {
    throw std::invalid_argument("--max-connections: must be in 1.." +
                                std::to_string(vorbench::robot::kMaxConnectionsPerProcess));
  }
  if (!(args.idle_timeout_s > 0)) throw std::invalid_argument("--idle-timeout-s: must be > 0");
  if (!(args.velocity_timeout_ms > 0)) {
    throw std::invalid_argument(
        "--velocity-timeout-ms: must be > 0 (it is what stops the head "
        "when the controller dies)");
  }
  vorbench::robot::ConnectionLimits limits;
  limits.max_connections = args.max_connections;
  limits.idle_timeout_s = args.idle_timeout_s;
  // Where the name server is (or, with --nameserver, where ours listens).
  vorbench::robot::HostPort server = vorbench::robot::resolve_name_server(args.yarp_server);
  std::unique_ptr<vorbench::robot::NameServer> name_server;
  if (args.nameserver) {
    vorbench::robot::NameServerLimits ns_limits;
    ns_limits.connections = limits;
    name_server =
        std::make_unique<vorbench::robot::NameServer>(server.host, server.port, ns_limits);
    server = name_server->address();
    std::cout << "vorbench serve: YARP name server at " << server.to_string() << "\n";
  }
  auto backend = make_serve_backend(args.backend);
  vorbench::robot::HeadEmulatorOptions options;
  options.robot_prefix = args.robot;
  options.listen_host = args.listen;
  options.name_server = server;
  options.control_rate_hz = args.rate_hz;
  options.command_latency_ms = args.latency_ms;
  options.command_jitter_ms = args.jitter_ms;
  options.seed = args.seed;
  options.encoder_resolution_deg = args.encoder_resolution_deg;
  options.velocity_timeout_ms = args.velocity_timeout_ms;
  options.connection_limits = limits;
  options.fake_state_ext = args.fake_state_ext;
  options.fake_gyro = args.fake_gyro;
  options.neck_frozen = args.freeze_neck;
  vorbench::robot::HeadEmulator emulator(*backend, options);
  emulator.start();
  for (const auto& c : emulator.ports()) {
    std::cout << "vorbench serve: " << c.name << " at " << c.host << ":" << c.port << "\n";
  }
  std::cout << "vorbench serve: " << args.backend << " head running; Ctrl-C to stop" << std::endl;

  g_stop_requested = 0;
  struct sigaction action {};
  action.sa_handler = request_stop;
  sigemptyset(&action.sa_mask);
  struct sigaction old_int {
  }, old_term{};
  sigaction(SIGINT, &action, &old_int);
  sigaction(SIGTERM, &action, &old_term);
  const auto started = std::chrono::steady_clock::now();
  while (g_stop_requested == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (args.duration_s > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() >=
            args.duration_s) {
      break;
    }
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  emulator.stop();
  if (name_server) name_server->stop();
  std::cout << "vorbench serve: stopped after " << emulator.state_messages() << " state messages"
            << std::endl;
}

const vorbench::app::CommandRegistration kServe{
    "serve", [](CLI::App& app) {
      auto args = std::make_shared<ServeArgs>();
      auto* cmd = app.add_subcommand("serve",
                                     "Offer a YARP-speaking iCub head (control board, IMU, "
                                     "cameras) for the yarp backend or YARP tools");
      cmd->add_option("--yarp-server", args->yarp_server,
                      "Name server HOST:PORT (default: yarp.conf, else 127.0.0.1:10000)");
      cmd->add_flag("--nameserver", args->nameserver,
                    "Run a YARP-compatible name server at that address too");
      cmd->add_option("--robot", args->robot, "Robot prefix of the ports (/icub, /icubSim)")
          ->capture_default_str();
      cmd->add_option("--backend", args->backend, "Head behind the ports (kinematic, sim, ...)")
          ->capture_default_str();
      cmd->add_option("--listen", args->listen, "Address the ports listen on")
          ->capture_default_str();
      cmd->add_option("--rate-hz", args->rate_hz, "Control and state:o rate")
          ->capture_default_str();
      cmd->add_option("--latency-ms", args->latency_ms, "Command latency")->capture_default_str();
      cmd->add_option("--jitter-ms", args->jitter_ms, "Uniform +- jitter on the latency")
          ->capture_default_str();
      cmd->add_option("--seed", args->seed, "Seed of the jitter")->capture_default_str();
      cmd->add_option("--encoder-resolution-deg", args->encoder_resolution_deg,
                      "Encoder quantisation (0: none)")
          ->capture_default_str();
      cmd->add_option("--velocity-timeout-ms", args->velocity_timeout_ms,
                      "Safety: a joint stops when its velocity command is older than this "
                      "(a dead controller leaves the head still)")
          ->capture_default_str();
      cmd->add_option("--duration-s", args->duration_s, "Stop after this long (0: until Ctrl-C)")
          ->check(non_negative_number())
          ->capture_default_str();
      cmd->add_option("--max-connections", args->max_connections,
                      "Connections each port (and the name server) serves at once; more are "
                      "closed at once")
          ->capture_default_str();
      cmd->add_option("--idle-timeout-s", args->idle_timeout_s,
                      "A peer that sent part of a message and then nothing for this long is "
                      "dropped")
          ->capture_default_str();
      cmd->add_flag("--fake-stateext", args->fake_state_ext,
                    "Fault: stateExt:o reports velocities 0.0 (valid) while the joints move, as "
                    "YARP's fakeMotionControl does");
      cmd->add_flag("--fake-gyro", args->fake_gyro,
                    "Fault: the IMU gyro is a ramp unrelated to the motion, as YARP's fakeIMU's");
      cmd->add_flag("--freeze-neck", args->freeze_neck,
                    "Fault: the neck ignores its commands (an E-stop pressed) while the board "
                    "answers as usual");
      cmd->callback([args] { serve(*args); });
    }};

}  // namespace
}  // namespace vorbench::app
