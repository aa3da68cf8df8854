// `vorbench robot-check`: drives a YARP head (real iCub, simulator or `vorbench serve`) through
// the yarp backend with an ideal counter-rotation (eye velocity = -head velocity from the
// scenario) for a few seconds, and reports how the link behaved: step period, neck tracking,
// residual slip, watchdog trips and reconnects. A quick end-to-end check before a learning run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>

#include "apps/command.h"
#include "apps/robot_profile_options.h"
#include "robot/yarp_backend.h"

namespace vorbench::app {
namespace {

volatile std::sig_atomic_t g_check_stop = 0;
extern "C" void request_check_stop(int) { g_check_stop = 1; }

struct CheckArgs {
  vorbench::robot::YarpBackendOptions backend;
  std::string plane = "horizontal";
  double peak_deg_s = 30.0;
  double frequency_hz = 1.0;
  double seconds = 3.0;
  double dt_ms = 10.0;
  std::string robot;  // empty: the profile's prefix
  std::string robot_profile = std::string(VORBENCH_SOURCE_DIR) + "/robots/icub.yaml";
};

void check(const CheckArgs& args) {
  if (args.plane != "horizontal" && args.plane != "vertical") {
    throw std::invalid_argument("--plane: '" + args.plane + "' must be horizontal or vertical");
  }
  if (args.dt_ms <= 0 || args.seconds <= 0 || args.frequency_hz <= 0) {
    throw std::invalid_argument("--dt-ms, --seconds and --frequency must be positive");
  }
  const vorbench::HeadMotion motion = vorbench::HeadMotion::sinusoid(
      args.plane == "horizontal" ? vorbench::Plane::kHorizontal : vorbench::Plane::kVertical,
      args.peak_deg_s, args.frequency_hz);
  // The robot's profile first, and the motion checked against it before anything moves.
  const vorbench::experiment::RobotProfile profile =
      vorbench::experiment::load_robot_profile(args.robot_profile);
  vorbench::experiment::check_motion_against_profile(profile, motion, "robot-check");
  vorbench::robot::YarpBackendOptions options = args.backend;
  apply_robot_profile(profile, &options);
  if (!args.robot.empty()) options.robot_prefix = args.robot;
  std::cout << "robot-check: robot profile " << profile.file << " (" << options.robot_prefix
            << ")\n";
  vorbench::robot::YarpBackend backend(options);
  const vorbench::HeadState s0 = backend.start(motion);
  std::cout << "robot-check: at start pose, neck " << s0.neck_deg[0] << " " << s0.neck_deg[1] << " "
            << s0.neck_deg[2] << " deg\n";
  g_check_stop = 0;
  struct sigaction action {};
  action.sa_handler = request_check_stop;
  sigemptyset(&action.sa_mask);
  struct sigaction old_int {};
  sigaction(SIGINT, &action, &old_int);
  const double dt = args.dt_ms / 1000.0;
  const int steps = static_cast<int>(std::lround(args.seconds / dt));
  double neck_error_sq = 0, slip_sq = 0, max_period = 0;
  // The slip measured from each sensor (the eyes from the encoders, the head from the
  // encoders or from the gyro) and the neck's swing from the encoders.
  double slip_enc_sq = 0, slip_gyro_sq = 0, neck_min = 1e300, neck_max = -1e300;
  int gyro_counted = 0;
  const int axis = motion.plane == vorbench::Plane::kHorizontal ? 2 : 0;      // neck yaw / pitch
  const int eye_axis = motion.plane == vorbench::Plane::kHorizontal ? 4 : 3;  // version / tilt
  int counted = 0, done = 0;
  // How often the head's velocity sensor sends (its samples' own stamps), against the profile.
  double last_sample_t = -1, sample_intervals_s = 0;
  int sample_count = 0;
  auto last = std::chrono::steady_clock::now();
  const auto begin = last;
  vorbench::HeadState s = s0;
  try {
    for (; done < steps && g_check_stop == 0; ++done) {
      vorbench::EyeVelocityCommand c;
      const double head = motion.velocity_deg_s(s.t_s + dt);
      (motion.plane == vorbench::Plane::kHorizontal ? c.version_deg_s : c.tilt_deg_s) = -head;
      s = backend.step(c, dt);
      if (s.gyro_sample_t_s != last_sample_t) {
        const double interval = s.gyro_sample_t_s - last_sample_t;
        if (last_sample_t >= 0 && interval > 0 && interval < 0.5) {
          sample_intervals_s += interval;
          ++sample_count;
        }
        last_sample_t = s.gyro_sample_t_s;
      }
      const auto now = std::chrono::steady_clock::now();
      max_period = std::max(max_period, std::chrono::duration<double>(now - last).count());
      last = now;
      if (s.t_s < 0.5 * motion.period_s()) continue;  // let the neck settle onto the sinusoid
      const double neck =
          motion.plane == vorbench::Plane::kHorizontal ? s.neck_deg[2] : s.neck_deg[0];
      neck_error_sq += std::pow(neck - motion.position_deg(s.t_s), 2);
      slip_sq +=
          std::pow(s.head_velocity_deg_s(motion.plane) + s.eye_velocity_deg_s(motion.plane), 2);
      const vorbench::robot::SensedVelocities sensed = backend.sensed();
      const double eye = sensed.encoders_deg_s[eye_axis];
      slip_enc_sq += std::pow(sensed.encoders_deg_s[axis] + eye, 2);
      if (sensed.have_gyro) {
        slip_gyro_sq += std::pow(sensed.gyro_deg_s[axis] + eye, 2);
        ++gyro_counted;
      }
      neck_min = std::min(neck_min, neck);
      neck_max = std::max(neck_max, neck);
      ++counted;
    }
  } catch (...) {
    sigaction(SIGINT, &old_int, nullptr);
    throw;
  }
  sigaction(SIGINT, &old_int, nullptr);
  backend.stop();
  const double wall = std::chrono::duration<double>(last - begin).count();
  std::printf("robot-check: %d steps of %.1f ms in %.3f s wall (mean %.2f ms, max %.2f ms)\n", done,
              args.dt_ms, wall, done > 0 ? 1000 * wall / done : 0.0, 1000 * max_period);
  if (counted > 0) {
    std::printf(
        "robot-check: neck tracking RMS %.3f deg; residual slip RMS %.2f deg/s "
        "(peak head velocity %.1f deg/s)\n",
        std::sqrt(neck_error_sq / counted), std::sqrt(slip_sq / counted), args.peak_deg_s);
    char gyro_slip[64] = "none (no IMU)";
    if (gyro_counted > 0) {
      std::snprintf(gyro_slip, sizeof gyro_slip, "%.2f deg/s",
                    std::sqrt(slip_gyro_sq / gyro_counted));
    }
    std::printf("robot-check: measured slip RMS %.2f deg/s from the encoders, %s from the gyro\n",
                std::sqrt(slip_enc_sq / counted), gyro_slip);
  }
  if (sample_count > 0) {
    // The loop reads a sensor slower than its steps as samples (engine/sensed_motion.h); a
    // period far from the profile's says the profile describes another board, or the board is
    // overloaded.
    const double period_ms = 1000 * sample_intervals_s / sample_count;
    const double ratio = period_ms / profile.control_period_ms;
    std::printf(
        "robot-check: the head velocity's samples came every %.2f ms (mean of %d); the profile's "
        "control_period_ms is %g%s\n",
        period_ms, sample_count, profile.control_period_ms,
        ratio > 1.5 || ratio < 1 / 1.5
            ? ": WARNING, they differ by more than 1.5 x: fix control_period_ms in the profile, "
              "or check the board's period and load"
            : "");
  }
  for (const vorbench::robot::VelocityCheck& c : backend.velocity_checks()) {
    std::printf(
        "robot-check: trial %d: encoders %.2f deg/s RMS; stateExt:o %s (difference %.2f); gyro "
        "%s (difference %.2f); neck amplitude %.2f of %.2f deg\n",
        c.trial, c.encoder_rms_deg_s,
        !c.have_state_ext ? "absent" : (c.state_ext_ok ? "agrees" : "DISAGREES"),
        c.state_ext_error_rms_deg_s, !c.have_gyro ? "absent" : (c.gyro_ok ? "agrees" : "DISAGREES"),
        c.gyro_error_rms_deg_s, c.measured_amplitude_deg, c.motion_amplitude_deg);
  }
  // The head must have moved: half the motion's swing at least.
  const double wanted = 0.5 * (motion.position_extent_deg(motion.period_s()).max_deg -
                               motion.position_extent_deg(motion.period_s()).min_deg);
  const double swung = counted > 0 ? 0.5 * (neck_max - neck_min) : 0.0;
  if (wanted >= 0.5 && swung < 0.5 * wanted) {
    std::printf(
        "robot-check: FAIL: the head did not move: the neck swung %.2f deg (encoders) where the "
        "motion asks %.2f deg. Is the E-stop pressed or the board idle?\n",
        swung, wanted);
    vorbench::app::exit_code() = 1;
  }
  std::printf("robot-check: watchdog trips %d, reconnects %d%s%s\n", backend.watchdog_trips(),
              backend.reconnects(), backend.watchdog_trips() > 0 ? "; last: " : "",
              backend.last_watchdog_message().c_str());
  if (args.backend.cameras) {
    vorbench::CameraFrame frame;
    if (backend.capture(vorbench::Camera::kLeftEye, &frame)) {
      std::printf("robot-check: left camera %dx%d\n", frame.width, frame.height);
    } else {
      std::printf("robot-check: no frame from the left camera\n");
      vorbench::app::exit_code() = 1;
    }
  }
}

const vorbench::app::CommandRegistration kRobotCheck{
    "robot-check", [](CLI::App& app) {
      auto args = std::make_shared<CheckArgs>();
      auto* cmd = app.add_subcommand(
          "robot-check", "Drive a YARP head with ideal counter-rotating eyes and report the link");
      cmd->add_option("--yarp-server", args->backend.server,
                      "Name server HOST:PORT (default: yarp.conf, else 127.0.0.1:10000)");
      cmd->add_option("--robot", args->robot,
                      "Robot prefix (/icub, /icubSim; default: the robot profile's)");
      cmd->add_option("--robot-profile", args->robot_profile,
                      "Robot profile: prefix, limits, IMU axes, safety (robots/icub.yaml)")
          ->capture_default_str();
      cmd->add_flag("--cameras", args->backend.cameras, "Also read <robot>/cam/left|right");
      cmd->add_option("--plane", args->plane, "horizontal or vertical")->capture_default_str();
      cmd->add_option("--peak", args->peak_deg_s, "Peak head velocity, deg/s")
          ->capture_default_str();
      cmd->add_option("--frequency", args->frequency_hz, "Head frequency, Hz")
          ->capture_default_str();
      cmd->add_option("--seconds", args->seconds, "Duration")->capture_default_str();
      cmd->add_option("--dt-ms", args->dt_ms, "Control step")->capture_default_str();
      cmd->add_option_function<std::string>(
             "--velocity-source",
             [args](const std::string& v) {
               args->backend.velocity_source = vorbench::robot::parse_velocity_source(v);
             },
             "auto (default), encoders, stateext or gyro")
          ->check(CLI::IsMember({"auto", "encoders", "stateext", "gyro"}));
      cmd->callback([args] { check(*args); });
    }};

}  // namespace
}  // namespace vorbench::app
