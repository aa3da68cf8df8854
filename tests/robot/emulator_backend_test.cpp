// The YARP-speaking emulator and the yarp backend against each other over loopback, with the
// kinematic head behind the emulator: RPC answers, streamed velocity moves, the state stream,
// the watchdog, and a link that drops or a robot that restarts mid-run.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <mutex>
#include <thread>

#include "engine/kinematic_backend.h"
#include "robot/carrier.h"
#include "robot/head_emulator.h"
#include "robot/name_server.h"
#include "robot/port_reader.h"
#include "robot/yarp_backend.h"

namespace vorbench::robot {
namespace {

using namespace std::chrono_literals;

HeadEmulatorOptions emulator_options(const NameServer& ns) {
  HeadEmulatorOptions o;
  o.name_server = ns.address();
  // Long enough that only the client's watchdog, never the emulated firmware, stops the eyes.
  o.velocity_timeout_ms = 10000.0;
  return o;
}

YarpBackendOptions backend_options(const NameServer& ns) {
  YarpBackendOptions o;
  o.server = ns.address().to_string();
  o.homing_speed_deg_s = 100.0;
  o.reconnect_timeout_s = 2.0;
  return o;
}

std::unique_ptr<HeadEmulator> started_emulator(KinematicBackend& head, const NameServer& ns) {
  auto emulator = std::make_unique<HeadEmulator>(head, emulator_options(ns));
  emulator->start();
  return emulator;
}

HeadMotion slow_motion() {
  HeadMotion motion;
  motion.sines.front().peak_velocity_deg_s = 10.0;
  return motion;
}

// Steps for `wall` of wall time: a backend behind schedule first catches up at once.
void step_for(YarpBackend& backend, const EyeVelocityCommand& c, std::chrono::milliseconds wall) {
  const auto until = std::chrono::steady_clock::now() + wall;
  while (std::chrono::steady_clock::now() < until) backend.step(c, 0.01);
}

// Starts a run of the slow motion and takes a few steps with the eyes moving at version_deg_s.
EyeVelocityCommand start_moving(YarpBackend& backend, double version_deg_s) {
  backend.start(slow_motion());
  EyeVelocityCommand c;
  c.version_deg_s = version_deg_s;
  for (int i = 0; i < 5; ++i) backend.step(c, 0.01);
  return c;
}

Contact find(const NameServer& ns, const std::string& name) {
  const auto c = NameClient(ns.address()).query(name);
  if (!c) throw std::runtime_error(name + " not registered");
  return *c;
}

TEST(HeadEmulator, AnswersTheControlBoardRpc) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulator emulator(head, emulator_options(ns));
  emulator.start();
  Connection rpc = Connection::open(find(ns, "/icub/head/rpc:i").address(), "/t", true, 2.0);
  EXPECT_EQ(encode_bottle(rpc.rpc({Value::vocab("get"), Value::vocab("prot")})),
            encode_bottle({Value::vocab("prot"), Value::int32(1), Value::int32(9), Value::int32(0),
                           Value::vocab("ok")}));
  const List axes = rpc.rpc({Value::vocab("get"), Value::vocab("axes")});
  ASSERT_GE(axes.size(), 3u);
  EXPECT_EQ(axes[2].integer, 6);
  // Velocity over RPC is refused; an unknown command fails, as controlBoard_nws_yarp answers.
  EXPECT_TRUE(rpc.rpc({Value::vocab("set"), Value::vocab("vmos")})[0].is_vocab("fail"));
  EXPECT_TRUE(rpc.rpc({Value::vocab("xyz")})[0].is_vocab("fail"));
  EXPECT_TRUE(rpc.rpc({Value::vocab("set"), Value::vocab("icmd"), Value::vocab("cmod"),
                       Value::int32(4), Value::vocab("vel")})[0]
                  .is_vocab("ok"));
  const List modes = rpc.rpc({Value::vocab("get"), Value::vocab("icmd"), Value::vocab("cmds")});
  ASSERT_GE(modes.size(), 3u);  // [is] [cmds] (modes) [tsta] seq time [ok]
  EXPECT_TRUE(modes[2].list[4].is_vocab("vel"));
  EXPECT_TRUE(modes[2].list[3].is_vocab("pos"));
  // A position move of the neck in position mode, read back through [get] [encs].
  EXPECT_TRUE(
      rpc.rpc({Value::vocab("set"), Value::vocab("vel"), Value::int32(2), Value::float64(200.0)})[0]
          .is_vocab("ok"));
  EXPECT_TRUE(
      rpc.rpc({Value::vocab("set"), Value::vocab("pos"), Value::int32(2), Value::float64(5.0)})[0]
          .is_vocab("ok"));
  double yaw = 0.0;
  for (int i = 0; i < 300 && std::abs(yaw - 5.0) > 1e-9; ++i) {
    std::this_thread::sleep_for(5ms);
    const List encs = rpc.rpc({Value::vocab("get"), Value::vocab("encs")});
    ASSERT_TRUE(encs[2].is_list());
    yaw = encs[2].list[2].real;
  }
  EXPECT_DOUBLE_EQ(yaw, 5.0);
}

TEST(HeadEmulator, SpeaksTheTextCarrier) {
  // As `yarp rpc --text` or a telnet session would.
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulator emulator(head, emulator_options(ns));
  emulator.start();
  Socket s = Socket::connect(find(ns, "/icub/head/rpc:i").address(), 2.0);
  auto line = [&s] {
    std::string l;
    char c = 0;
    while (c != '\n') {
      s.read_exact(&c, 1);
      l += c;
    }
    return l;
  };
  s.write_all("CONNACK /me\r\n");
  EXPECT_EQ(line(), "Welcome /me\r\n");
  s.write_all("d\r\n[get] [prot]\r\n");
  EXPECT_EQ(line(), "[prot] 1 9 0 [ok]\r\n");
  EXPECT_EQ(line(), "<ACK>\r\n");
  s.write_all("d\r\n[set] [icmd] [cmod] 4 [vel]\r\n");
  EXPECT_EQ(line(), "[ok]\r\n");
  EXPECT_EQ(line(), "<ACK>\r\n");
  EXPECT_EQ(emulator.control_modes()[kEyesVersion], kModeVelocity);
  s.write_all("q\r\n");
}

TEST(HeadEmulator, StreamedVelocityMovesTheEyesAtTheCommandedRate) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulatorOptions options = emulator_options(ns);
  options.encoder_resolution_deg = 0.01;
  HeadEmulator emulator(head, options);
  emulator.start();
  Connection rpc = Connection::open(find(ns, "/icub/head/rpc:i").address(), "/t", true, 2.0);
  List vel;
  for (int j = 0; j < 6; ++j) vel.push_back(Value::vocab("vel"));
  ASSERT_TRUE(rpc.rpc({Value::vocab("set"), Value::vocab("icmd"), Value::vocab("cmds"),
                       Value::of_list(vel)})[0]
                  .is_vocab("ok"));
  std::mutex mutex;
  std::vector<std::pair<double, double>> version;  // (envelope time, version deg)
  PortReader reader(
      find(ns, "/icub/head/state:o").address(), "/t/state:i",
      [&](const Message& m, PortReader::Clock::time_point) {
        const List q = decode_bottle(m.body);
        std::lock_guard<std::mutex> lock(mutex);
        version.emplace_back(m.envelope->time_s, q[4].real);
      },
      2.0);
  Connection command =
      Connection::open(find(ns, "/icub/head/command:i").address(), "/t/cmd", false, 2.0);
  command.send('D', encode_bottle({Value::of_list({Value::vocab("vmos")}),
                                   Value::of_doubles({0, 0, 0, 0, 12.5, 0})}));
  for (int i = 0; i < 200; ++i) {
    std::this_thread::sleep_for(5ms);
    std::lock_guard<std::mutex> lock(mutex);
    if (!version.empty() && version.back().second > 4.0) break;
  }
  std::lock_guard<std::mutex> lock(mutex);
  // Rate between two moving samples, on the robot's own timestamps.
  std::pair<double, double> a{0, 0}, b{0, 0};
  for (const auto& s : version) {
    if (a.first == 0 && s.second > 0.5) a = s;
    if (s.second < 3.9) b = s;
  }
  ASSERT_GT(b.first - a.first, 0.05);
  EXPECT_NEAR((b.second - a.second) / (b.first - a.first), 12.5, 0.6);
  // Encoders are quantised to the resolution.
  EXPECT_NEAR(std::remainder(b.second, 0.01), 0.0, 1e-9);
}

TEST(YarpBackend, DrivesTheEmulatedHeadAndRestoresModes) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulator emulator(head, emulator_options(ns));
  emulator.start();
  YarpBackend backend(backend_options(ns));
  HeadMotion motion;
  motion.plane = Plane::kHorizontal;
  motion.sines.front().peak_velocity_deg_s = 30.0;
  motion.sines.front().frequency_hz = 1.0;
  const HeadState s0 = backend.start(motion);
  EXPECT_NEAR(s0.neck_deg[2], motion.position_deg(0), 1.0);
  EXPECT_NEAR(s0.eyes_deg[1], 0.0, 1.0);
  for (std::int32_t m : emulator.control_modes()) EXPECT_EQ(m, kModeVelocity);
  const double dt = 0.01;
  const auto began = std::chrono::steady_clock::now();
  HeadState s;
  for (int i = 0; i < 40; ++i) {
    EyeVelocityCommand c;
    c.version_deg_s = 20.0;
    c.tilt_deg_s = -10.0;
    s = backend.step(c, dt);
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  // The backend's clock is the sum of the steps.
  EXPECT_NEAR(s.t_s, 40 * dt, 1e-9);
  // The eyes moved at the commanded 20 deg/s for at least the run's steps and at most its wall
  // time (a late step keeps its command on longer), less what is still in flight: the state is
  // up to one control period old, the last command up to one period from being applied.
  const double in_flight = 20.0 * 3 * 0.01;
  EXPECT_GE(s.eyes_deg[1], 20.0 * s.t_s - in_flight - 0.3);
  EXPECT_LE(s.eyes_deg[1], 20.0 * wall_s + 0.3);
  EXPECT_LT(s.eyes_deg[0], -2.0);
  EXPECT_NEAR(s.eyes_vel_deg_s[1], 20.0, 5.0);
  // The neck follows the scenario's sinusoid in wall time; the IMU sees it move.
  EXPECT_NEAR(s.neck_deg[2], motion.position_deg(wall_s), 1.5);
  EXPECT_NEAR(s.gyro_deg_s[2], motion.velocity_deg_s(wall_s), 10.0);
  EXPECT_NEAR(s.neck_vel_deg_s[2], s.gyro_deg_s[2], 3.0);  // stateExt and IMU agree
  backend.stop();
  backend.stop();  // twice is safe
  for (std::int32_t m : emulator.control_modes()) EXPECT_EQ(m, kModePosition);
  EXPECT_EQ(backend.watchdog_trips(), 0);
}

TEST(YarpBackend, WatchdogStopsTheEyesWhenCommandsStop) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  auto emulator_ptr = started_emulator(head, ns);
  HeadEmulator& emulator = *emulator_ptr;
  YarpBackend backend(backend_options(ns));
  const EyeVelocityCommand c = start_moving(backend, 15.0);
  // The loop stalls: no command for well over 100 ms.
  for (int i = 0; i < 100 && backend.watchdog_trips() == 0; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(backend.watchdog_trips(), 1);
  EXPECT_NE(backend.last_watchdog_message().find("no fresh command"), std::string::npos)
      << backend.last_watchdog_message();
  std::this_thread::sleep_for(60ms);  // the zero command reaches the board
  const double before = emulator.joint_positions()[kEyesVersion];
  std::this_thread::sleep_for(100ms);
  EXPECT_DOUBLE_EQ(emulator.joint_positions()[kEyesVersion], before);
  // Fresh commands resume the run.
  step_for(backend, c, 150ms);
  EXPECT_GT(emulator.joint_positions()[kEyesVersion], before);
  backend.stop();
}

TEST(YarpBackend, ReconnectsWhenTheRobotRestarts) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  auto emulator = started_emulator(head, ns);
  YarpBackend backend(backend_options(ns));
  const EyeVelocityCommand c = start_moving(backend, 5.0);
  emulator.reset();                       // the robot goes away...
  emulator = started_emulator(head, ns);  // ...and comes back on new ports
  step_for(backend, c, 300ms);
  EXPECT_EQ(backend.reconnects(), 1);
  for (std::int32_t m : emulator->control_modes()) EXPECT_EQ(m, kModeVelocity);
  EXPECT_GT(emulator->joint_positions()[kEyesVersion], 0.0);
  backend.stop();
}

TEST(YarpBackend, EndsWithAClearErrorWhenTheRobotIsGone) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  auto emulator = started_emulator(head, ns);
  YarpBackendOptions options = backend_options(ns);
  options.reconnect_timeout_s = 0.3;
  YarpBackend backend(options);
  backend.start(slow_motion());
  backend.step({}, 0.01);
  emulator.reset();
  try {
    for (int i = 0; i < 300; ++i) backend.step({}, 0.01);
    FAIL() << "expected the run to end";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("lost the connection"), std::string::npos) << e.what();
  }
  EXPECT_THROW(backend.step({}, 0.01), std::logic_error);
  backend.stop();
}

TEST(YarpBackend, MissingRobotIsReportedAtConnection) {
  NameServer ns("127.0.0.1", 0);
  try {
    YarpBackend backend(backend_options(ns));
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/icub/head/rpc:i is not registered"), std::string::npos)
        << e.what();
  }
}

// A kinematic head with eye cameras that show a known pattern, changing with every frame, so
// that the frames received over YARP can be checked pixel for pixel.
class PatternCameraHead final : public HeadBackend {
 public:
  static std::uint8_t pixel(int x, int y, int channel, int eye, int frame) {
    return static_cast<std::uint8_t>(x * 3 + y * 7 + channel * 50 + eye * 100 + frame);
  }
  std::string name() const override { return "pattern"; }
  bool wall_clock() const override { return false; }
  HeadState start(const HeadMotion& motion) override { return head_.start(motion); }
  HeadState step(const EyeVelocityCommand& c, double dt_s) override { return head_.step(c, dt_s); }
  void stop() override { head_.stop(); }
  bool capture(Camera camera, CameraFrame* frame) override {
    if (camera == Camera::kScene) return false;
    const int eye = camera == Camera::kLeftEye ? 0 : 1;
    frame->width = 320;
    frame->height = 240;
    frame->rgb.resize(320 * 240 * 3);
    for (int y = 0; y < 240; ++y) {
      for (int x = 0; x < 320; ++x) {
        for (int c = 0; c < 3; ++c)
          frame->rgb[(y * 320 + x) * 3 + c] = pixel(x, y, c, eye, frames_);
      }
    }
    ++frames_;
    return true;
  }

 private:
  KinematicBackend head_;
  int frames_ = 0;
};

TEST(YarpBackend, ReceivesTheEyeCameras) {
  NameServer ns("127.0.0.1", 0);
  PatternCameraHead head;
  HeadEmulator emulator(head, emulator_options(ns));
  emulator.start();
  YarpBackendOptions options = backend_options(ns);
  options.cameras = true;
  YarpBackend backend(options);
  for (Camera camera : {Camera::kLeftEye, Camera::kRightEye}) {
    const int eye = camera == Camera::kLeftEye ? 0 : 1;
    CameraFrame frame;
    ASSERT_TRUE(backend.capture(camera, &frame));
    ASSERT_EQ(frame.width, 320);
    ASSERT_EQ(frame.height, 240);
    // A 50 deg vertical field of view at 240 rows: fy = 120 / tan(25 deg).
    EXPECT_NEAR(frame.fy_px, 257.34, 0.01);
    const int counter = frame.rgb[0] - PatternCameraHead::pixel(0, 0, 0, eye, 0);
    std::size_t wrong = 0;
    for (int y = 0; y < 240; ++y) {
      for (int x = 0; x < 320; ++x) {
        for (int c = 0; c < 3; ++c) {
          wrong += frame.rgb[(y * 320 + x) * 3 + c] !=
                   PatternCameraHead::pixel(x, y, c, eye, (counter + 256) % 256);
        }
      }
    }
    EXPECT_EQ(wrong, 0u);
  }
  EXPECT_FALSE(backend.capture(Camera::kScene, nullptr));
}

TEST(YarpBackend, WatchdogStopsTheEyesWhenTheStateStreamStalls) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  auto emulator = started_emulator(head, ns);
  YarpBackend backend(backend_options(ns));
  const EyeVelocityCommand c = start_moving(backend, 5.0);
  emulator->pause_streams(true);
  for (int i = 0; i < 100 && backend.watchdog_trips() == 0; ++i) backend.step(c, 0.01);
  ASSERT_EQ(backend.watchdog_trips(), 1);
  EXPECT_NE(backend.last_watchdog_message().find("stalled"), std::string::npos)
      << backend.last_watchdog_message();
  emulator->pause_streams(false);
  step_for(backend, c, 100ms);
  EXPECT_EQ(backend.reconnects(), 0);
  backend.stop();
}

TEST(YarpBackend, CtrlCStopsTheJointsAndRestoresTheModes) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  auto emulator = started_emulator(head, ns);
  YarpBackend backend(backend_options(ns));
  struct sigaction current {};
  sigaction(SIGINT, nullptr, &current);
  if (current.sa_handler == SIG_DFL || current.sa_handler == SIG_IGN) {
    GTEST_SKIP() << "SIGINT was not left to the backend by this test runner";
  }
  const EyeVelocityCommand c = start_moving(backend, 10.0);
  std::raise(SIGINT);
  try {
    backend.step(c, 0.01);
    FAIL() << "expected the run to end";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("interrupted"), std::string::npos) << e.what();
  }
  for (std::int32_t m : emulator->control_modes()) EXPECT_EQ(m, kModePosition);
}

}  // namespace
}  // namespace vorbench::robot
