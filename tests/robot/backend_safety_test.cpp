// The head comes to a stop on every way a run can end: a stop or Ctrl-C while the yarp backend
// moves the head to its start pose stops that move, a stop sent after a position move is not
// overtaken by it, and a controller that dies mid-move (its connections closed without a stop)
// leaves the joints still once the emulated boards' velocity timeout has passed. Judged on the
// emulator's own state.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "engine/kinematic_backend.h"
#include "robot/carrier.h"
#include "robot/head_emulator.h"
#include "robot/name_server.h"
#include "robot/yarp_backend.h"

namespace vorbench::robot {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds deadline) {
  const auto until = Clock::now() + deadline;
  while (Clock::now() < until) {
    if (condition()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return condition();
}

HostPort port_of(const NameServer& ns, const std::string& name) {
  const auto c = NameClient(ns.address()).query(name);
  if (!c) throw std::runtime_error(name + " not registered");
  return c->address();
}

bool ok(const List& reply) { return !reply.empty() && reply[0].is_vocab("ok"); }

// Moves the neck's yaw to `deg` over RPC, quickly, and waits until it is there.
void move_yaw(HeadEmulator& emulator, const NameServer& ns, double deg) {
  Connection rpc = Connection::open(port_of(ns, "/icub/head/rpc:i"), "/test", true, 2.0);
  ASSERT_TRUE(ok(rpc.rpc(
      {Value::vocab("set"), Value::vocab("vel"), Value::int32(kNeckYaw), Value::float64(300.0)})));
  ASSERT_TRUE(ok(rpc.rpc(
      {Value::vocab("set"), Value::vocab("pos"), Value::int32(kNeckYaw), Value::float64(deg)})));
  ASSERT_TRUE(wait_until(
      [&] { return std::abs(emulator.joint_positions()[kNeckYaw] - deg) < 0.05; }, 10000ms));
}

double yaw(const HeadEmulator& emulator) { return emulator.joint_positions()[kNeckYaw]; }

bool neck_still(const HeadEmulator& emulator) {
  for (int j : {kNeckPitch, kNeckRoll, kNeckYaw}) {
    if (emulator.joint_velocities()[j] != 0.0) return false;
  }
  return true;
}

HeadEmulatorOptions emulator_options(const NameServer& ns) {
  HeadEmulatorOptions o;
  o.name_server = ns.address();
  return o;
}

// A run whose start pose (yaw -1.6 deg) is 31.6 deg from where the neck stands, at 10 deg/s:
// a move of over 3 s, interrupted once the neck is on its way.
class StartPoseMove : public ::testing::Test {
 protected:
  void SetUp() override {
    emulator_.start();
    move_yaw(emulator_, ns_, 30.0);
    YarpBackendOptions o;
    o.server = ns_.address().to_string();
    o.homing_speed_deg_s = 10.0;
    backend_ = std::make_unique<YarpBackend>(o);
  }

  // Starts the run, calls `interrupt` during the move; start() must fail with `expected` and
  // the neck stop where it was, far from the pose, in position mode.
  void expect_interrupt_stops_the_move(const std::function<void()>& interrupt,
                                       const std::string& expected) {
    std::string error;
    HeadMotion motion;
    motion.sines.front().peak_velocity_deg_s = 10.0;
    std::thread starter([&] {
      try {
        backend_->start(motion);
      } catch (const std::exception& e) {
        error = e.what();
      }
    });
    const bool moving = wait_until([&] { return yaw(emulator_) < 28.0; }, 10000ms);
    interrupt();
    starter.join();
    EXPECT_TRUE(moving);
    EXPECT_NE(error.find(expected), std::string::npos) << error;
    // The neck stops where it was when told (about 28 deg), short of the pose at -1.6 deg.
    ASSERT_TRUE(wait_until([&] { return neck_still(emulator_); }, 5000ms));
    const double stopped_at = yaw(emulator_);
    EXPECT_GT(stopped_at, 10.0);
    std::this_thread::sleep_for(300ms);
    EXPECT_EQ(yaw(emulator_), stopped_at);
    EXPECT_TRUE(neck_still(emulator_));
    for (std::int32_t m : emulator_.control_modes()) EXPECT_EQ(m, kModePosition);
  }

  NameServer ns_{"127.0.0.1", 0};
  KinematicBackend head_;
  HeadEmulator emulator_{head_, emulator_options(ns_)};
  std::unique_ptr<YarpBackend> backend_;
};

TEST_F(StartPoseMove, StopDuringTheMoveStopsTheNeck) {
  expect_interrupt_stops_the_move([&] { backend_->stop(); },
                                  "stopped during the move to the start pose");
}

TEST_F(StartPoseMove, CtrlCDuringTheMoveStopsTheNeck) {
  struct sigaction current {};
  sigaction(SIGINT, nullptr, &current);
  if (current.sa_handler == SIG_DFL || current.sa_handler == SIG_IGN) {
    GTEST_SKIP() << "SIGINT was not left to the backend by this test runner";
  }
  expect_interrupt_stops_the_move([] { std::raise(SIGINT); }, "interrupted (SIGINT/SIGTERM)");
}

TEST(HeadEmulatorSafety, AStopIsNotOvertakenByThePositionMoveBeforeIt) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulatorOptions o = emulator_options(ns);
  o.command_latency_ms = 200.0;  // a slow link: the move is still on its way when stop arrives
  HeadEmulator emulator(head, o);
  emulator.start();
  Connection rpc = Connection::open(port_of(ns, "/icub/head/rpc:i"), "/test", true, 2.0);
  ASSERT_TRUE(ok(rpc.rpc(
      {Value::vocab("set"), Value::vocab("vel"), Value::int32(kNeckYaw), Value::float64(50.0)})));
  ASSERT_TRUE(ok(rpc.rpc(
      {Value::vocab("set"), Value::vocab("pos"), Value::int32(kNeckYaw), Value::float64(30.0)})));
  ASSERT_TRUE(ok(rpc.rpc({Value::vocab("set"), Value::vocab("stos")})));
  // Long after both took effect (the move alone would end at 30 deg after 0.8 s), the neck
  // stands still where the stop found it: at most the time between the two RPCs into the move.
  std::this_thread::sleep_for(1500ms);
  EXPECT_TRUE(neck_still(emulator));
  EXPECT_LT(yaw(emulator), 20.0);
}

TEST(HeadEmulatorSafety, AKilledControllerLeavesTheJointsStoppedWithinTheVelocityTimeout) {
  // The default is a safety parameter: at most 100 ms of coasting.
  EXPECT_LE(HeadEmulatorOptions{}.velocity_timeout_ms, 100.0);
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulator emulator(head, emulator_options(ns));
  emulator.start();
  {
    Connection rpc = Connection::open(port_of(ns, "/icub/head/rpc:i"), "/ctl/rpc", true, 2.0);
    List modes;
    for (int j = 0; j < kHeadAxes; ++j) {
      Value v = Value::int32(kModeVelocity);
      v.type = ValueType::kVocab;
      modes.push_back(v);
    }
    ASSERT_TRUE(ok(rpc.rpc(
        {Value::vocab("set"), Value::vocab("icmd"), Value::vocab("cmds"), Value::of_list(modes)})));
    Connection command =
        Connection::open(port_of(ns, "/icub/head/command:i"), "/ctl/command", false, 2.0);
    const std::string vmos = encode_bottle(
        {Value::of_list({Value::vocab("vmos")}), Value::of_doubles({0, 0, 20.0, 0, 0, 0})});
    // Streams as a controller does, until the neck is well on its way...
    ASSERT_TRUE(wait_until(
        [&] {
          command.send('D', vmos);
          return yaw(emulator) > 1.0;
        },
        10000ms));
  }  // ...then dies: its connections close without a stop.
  ASSERT_TRUE(wait_until([&] { return neck_still(emulator); }, 5000ms));
  const double stopped_at = yaw(emulator);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(yaw(emulator), stopped_at);
  EXPECT_TRUE(neck_still(emulator));
}

}  // namespace
}  // namespace vorbench::robot
