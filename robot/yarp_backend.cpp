#include "robot/yarp_backend.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "robot/carrier.h"
#include "robot/datadumper.h"
#include "robot/image.h"
#include "robot/imu_message.h"
#include "robot/name_client.h"
#include "robot/port_reader.h"
#include "robot/state_message.h"

namespace vorbench::robot {

using Clock = std::chrono::steady_clock;

namespace {

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

bool reply_ok(const List& reply) {
  bool ok = false;
  for (const Value& v : reply) {
    if (v.is_vocab("fail") || v.is_vocab("nak")) return false;
    if (v.is_vocab("ok")) ok = true;
  }
  return ok || (!reply.empty() && !reply[0].is_vocab("fail") && !reply[0].is_vocab("nak"));
}

Value mode_value(std::int32_t mode) {
  Value v = Value::int32(mode);
  v.type = ValueType::kVocab;
  return v;
}

// SIGINT / SIGTERM while a backend runs: a flag the step and the watchdog look at.
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int) { g_interrupted = 1; }

// Installs on_interrupt for SIGINT and SIGTERM where they have the default action, for as long
// as one backend that wants it exists; puts the previous actions back after the last.
class InterruptGuard {
 public:
  InterruptGuard() {
    std::lock_guard<std::mutex> lock(mutex());
    if (users()++ > 0) return;
    g_interrupted = 0;
    for (int i = 0; i < 2; ++i) {
      struct sigaction current {};
      sigaction(kSignals[i], nullptr, &current);
      installed()[i] = current.sa_handler == SIG_DFL;
      if (installed()[i]) {
        struct sigaction action {};
        action.sa_handler = on_interrupt;
        sigemptyset(&action.sa_mask);
        sigaction(kSignals[i], &action, &previous()[i]);
      }
    }
  }
  ~InterruptGuard() {
    std::lock_guard<std::mutex> lock(mutex());
    if (--users() > 0) return;
    for (int i = 0; i < 2; ++i) {
      if (installed()[i]) sigaction(kSignals[i], &previous()[i], nullptr);
    }
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  static constexpr int kSignals[2] = {SIGINT, SIGTERM};
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& users() {
    static int n = 0;
    return n;
  }
  static std::array<bool, 2>& installed() {
    static std::array<bool, 2> b{};
    return b;
  }
  static std::array<struct sigaction, 2>& previous() {
    static std::array<struct sigaction, 2> p{};
    return p;
  }
};

}  // namespace

VelocitySource parse_velocity_source(const std::string& text) {
  for (VelocitySource v : {VelocitySource::kAuto, VelocitySource::kEncoders,
                           VelocitySource::kStateExt, VelocitySource::kGyro}) {
    if (text == velocity_source_name(v)) return v;
  }
  throw std::invalid_argument("velocity source '" + text +
                              "' is not one of auto, encoders, stateext, gyro. Fix: "
                              "--velocity-source auto (the default) or one of the others");
}

const char* velocity_source_name(VelocitySource source) {
  switch (source) {
    case VelocitySource::kAuto:
      return "auto";
    case VelocitySource::kEncoders:
      return "encoders";
    case VelocitySource::kStateExt:
      return "stateext";
    case VelocitySource::kGyro:
      return "gyro";
  }
  return "auto";
}

// Sums over one trial of the state:o messages, for the cross-check (VelocityCheck).
struct CheckWindow {
  int n = 0, ext_n = 0, gyro_n = 0;
  double enc_sq = 0, ext_sq = 0, ext_err_sq = 0, gyro_sq = 0, gyro_err_sq = 0, track_sq = 0;
  double p_min = 1e300, p_max = -1e300, w_min = 1e300, w_max = -1e300;
};

struct StateSample {
  std::array<double, kHeadAxes> position_deg{};
  std::array<double, kHeadAxes> velocity_deg_s{};
  double robot_time_s = 0.0;
  Clock::time_point received{};
  bool valid = false;
};

class YarpBackendImpl {
 public:
  explicit YarpBackendImpl(YarpBackendOptions options)
      : options_(std::move(options)), server_(resolve_name_server(options_.server)) {
    if (options_.handle_interrupts) interrupts_ = std::make_unique<InterruptGuard>();
    connect_link();
    saved_modes_ = read_modes();
    watchdog_ = std::thread([this] { watchdog_loop(); });
  }

  ~YarpBackendImpl() {
    try {
      stop();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "yarp backend: stopping failed: %s\n", e.what());
    }
    {
      std::lock_guard<std::mutex> lock(watchdog_mutex_);
      quit_ = true;
    }
    watchdog_cv_.notify_all();
    if (watchdog_.joinable()) watchdog_.join();
    std::lock_guard<std::mutex> lock(link_mutex_);
    drop_link();
    for (auto* r : {&record_state_, &record_imu_, &record_command_}) r->reset();
  }

  HeadState start(const HeadMotion& motion);
  HeadState step(const EyeVelocityCommand& command, double dt_s);
  void stop();
  bool capture(Camera camera, CameraFrame* frame);

  std::atomic<int> watchdog_trips{0};
  std::atomic<int> reconnects{0};
  std::string last_watchdog_message() const {
    std::lock_guard<std::mutex> lock(watchdog_mutex_);
    return watchdog_message_;
  }
  SensedVelocities sensed() const;
  std::vector<VelocityCheck> velocity_checks() const {
    std::lock_guard<std::mutex> lock(sample_mutex_);
    return checks_;
  }

 private:
  std::string port_name(const std::string& suffix) const { return options_.robot_prefix + suffix; }
  Contact find(const NameClient& names, const std::string& name) const {
    auto c = names.query(name);
    if (!c) {
      throw std::runtime_error("yarp backend: port " + name +
                               " is not registered with the name server at " +
                               names.server().to_string() +
                               "; is the robot (or `vorbench serve`) running with robot prefix " +
                               options_.robot_prefix + "?");
    }
    return *c;
  }

  void connect_link();  // with link_mutex_ held or before threads start
  void drop_link();
  List call(const List& request, const std::string& what);
  std::array<std::int32_t, kHeadAxes> read_modes();
  void set_modes(const std::array<std::int32_t, kHeadAxes>& modes);
  void send_velocities(const std::array<double, kHeadAxes>& v);
  void send_zero_best_effort();
  StateSample newest_state() const {
    std::lock_guard<std::mutex> lock(sample_mutex_);
    return state_;
  }
  bool wait_for_state(Clock::time_point after, double timeout_s) const;
  HeadState to_head_state(const StateSample& s, double t_s) const;
  void on_state(const Message& m, Clock::time_point received);
  void on_state_ext(const Message& m, Clock::time_point received);
  void on_imu(const Message& m, Clock::time_point received);
  void on_camera(int eye, const Message& m, Clock::time_point received);
  std::optional<std::string> link_problem() const;
  void recover(const std::string& cause);
  // Raised by a move that ended early and has stopped the joints already.
  struct MoveStopped : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  void move_to_pose(const std::array<double, kHeadAxes>& target, const char* what);
  void move_to_pose_unguarded(const std::array<double, kHeadAxes>& target, const char* what);
  // Ends a position move: [set] [stos], zero velocities, the modes found at connection.
  void stop_move_best_effort();
  std::array<double, kHeadAxes> start_pose() const;
  int motion_axis() const { return motion_.plane == Plane::kHorizontal ? kNeckYaw : kNeckPitch; }
  void watchdog_loop();
  // With link_mutex_ held: when the trial window has ended, its VelocityCheck; the problem
  // that must stop the run (empty when none).
  std::string check_trial_window(double t_now);

  YarpBackendOptions options_;
  HostPort server_;
  std::unique_ptr<InterruptGuard> interrupts_;

  mutable std::mutex link_mutex_;  // the connections
  Connection rpc_;
  Connection command_;
  std::unique_ptr<PortReader> state_reader_, state_ext_reader_, imu_reader_, cam_readers_[2];
  bool link_broken_ = false;
  std::string link_error_;

  mutable std::mutex sample_mutex_;
  StateSample state_;
  // Joint velocities as the robot estimates them (stateExt:o), preferred to differentiating.
  std::array<double, kHeadAxes> ext_velocity_deg_s_{};
  Clock::time_point ext_received_{};
  double ext_time_s_ = 0.0;  // the sender's stamp (envelope), else when it arrived
  std::array<double, 3> gyro_deg_s_{};
  Clock::time_point gyro_received_{};
  double gyro_time_s_ = 0.0;
  bool have_gyro_ = false;
  // The cross-check: sums of the trial so far (while checking_), verdicts of the last trial.
  bool checking_ = false;
  Clock::time_point check_anchor_{};
  CheckWindow window_;
  double window_end_s_ = 0.0;
  bool ext_trusted_ = false, gyro_trusted_ = false;
  std::vector<VelocityCheck> checks_;
  int window_trips_ = 0;  // watchdog trips + reconnects when the trial window began
  std::optional<CameraFrame> frames_[2];

  // The session in yarpdatadumper's layout (empty without record_dir).
  std::unique_ptr<DumperWriter> record_state_, record_imu_, record_command_;
  std::int64_t commands_sent_ = 0;
  std::int64_t unstamped_states_ = 0, imu_messages_ = 0;

  std::array<std::int32_t, kHeadAxes> saved_modes_{};
  HeadMotion motion_;
  double vergence_target_deg_ = 0.0;
  bool running_ = false;
  double t_s_ = 0.0;  // the loop's clock: the sum of the steps' dt
  Clock::time_point
      anchor_wall_{};  // wall time of the first step: the neck's motion runs from here
  bool first_step_ = false;
  std::atomic<Clock::rep> last_command_ticks_{0};

  mutable std::mutex watchdog_mutex_;
  std::condition_variable watchdog_cv_;
  std::thread watchdog_;
  bool quit_ = false;
  std::atomic<bool> armed_{false};
  std::string watchdog_message_;
  // Set by stop() (from any thread) so that a move to a pose in progress ends at once.
  std::atomic<bool> abort_move_{false};
};

void YarpBackendImpl::connect_link() {
  const NameClient names(server_, options_.connect_timeout_s);
  const Contact rpc = find(names, port_name("/head/rpc:i"));
  const Contact command = find(names, port_name("/head/command:i"));
  const Contact state = find(names, port_name("/head/state:o"));
  const std::optional<Contact> imu = names.query(port_name("/head/inertials/measures:o"));
  const std::optional<Contact> state_ext = names.query(port_name("/head/stateExt:o"));
  if (!options_.record_dir.empty()) {
    // Before the readers start: their threads write into these. Kept across reconnections.
    if (!record_state_)
      record_state_ = std::make_unique<DumperWriter>(
          options_.record_dir, port_name("/head/state:o"), DumperStamp::kTxRx);
    if (!record_command_)
      record_command_ = std::make_unique<DumperWriter>(
          options_.record_dir, options_.local_prefix + "/head/command:o", DumperStamp::kTxRx);
    if (imu && !record_imu_)
      record_imu_ = std::make_unique<DumperWriter>(
          options_.record_dir, port_name("/head/inertials/measures:o"), DumperStamp::kTxRx);
  }
  rpc_ = Connection::open(rpc.address(), options_.local_prefix + "/head/rpc:o", true,
                          options_.rpc_timeout_s);
  // Streaming needs no acks (fast_tcp): a stalled robot shows up as a write timeout.
  command_ = Connection::open(command.address(), options_.local_prefix + "/head/command:o", false,
                              options_.connect_timeout_s);
  command_.socket().set_io_timeout(0.5);
  const List prot = call({Value::vocab("get"), Value::vocab("prot")}, "[get] [prot]");
  if (prot.size() < 3 || !prot[0].is_vocab("prot") || !prot[1].is_int() || !prot[2].is_int() ||
      prot[1].integer != kControlBoardProtocolMajor ||
      prot[2].integer < kControlBoardProtocolMinor) {
    throw std::runtime_error("yarp backend: " + rpc.name + " answers [get] [prot] with '" +
                             to_text(prot) + "'; vorbench needs control-board protocol 1.9");
  }
  const List axes = call({Value::vocab("get"), Value::vocab("axes")}, "[get] [axes]");
  if (axes.size() < 3 || !axes[2].is_int() || axes[2].integer < kHeadAxes) {
    throw std::runtime_error("yarp backend: " + rpc.name + " reports '" + to_text(axes) +
                             "' axes; an iCub head has 6");
  }
  state_reader_ = std::make_unique<PortReader>(
      state.address(), options_.local_prefix + "/head/state:i",
      [this](const Message& m, Clock::time_point t) { on_state(m, t); },
      options_.connect_timeout_s);
  if (state_ext) {
    state_ext_reader_ = std::make_unique<PortReader>(
        state_ext->address(), options_.local_prefix + "/head/stateExt:i",
        [this](const Message& m, Clock::time_point t) { on_state_ext(m, t); },
        options_.connect_timeout_s);
  }
  if (imu) {
    imu_reader_ = std::make_unique<PortReader>(
        imu->address(), options_.local_prefix + "/head/inertials:i",
        [this](const Message& m, Clock::time_point t) { on_imu(m, t); },
        options_.connect_timeout_s);
  }
  if (options_.cameras) {
    const char* sides[2] = {"/cam/left", "/cam/right"};
    for (int eye = 0; eye < 2; ++eye) {
      const Contact cam = find(names, port_name(sides[eye]));
      cam_readers_[eye] = std::make_unique<PortReader>(
          cam.address(), options_.local_prefix + sides[eye] + ":i",
          [this, eye](const Message& m, Clock::time_point t) { on_camera(eye, m, t); },
          options_.connect_timeout_s);
    }
  }
  link_broken_ = false;
  link_error_.clear();
}

void YarpBackendImpl::drop_link() {
  state_reader_.reset();
  state_ext_reader_.reset();
  imu_reader_.reset();
  cam_readers_[0].reset();
  cam_readers_[1].reset();
  rpc_.socket().close();
  command_.socket().close();
}

List YarpBackendImpl::call(const List& request, const std::string& what) {
  List reply;
  try {
    reply = rpc_.rpc(request);
  } catch (const std::exception& e) {
    link_broken_ = true;
    link_error_ = what + ": " + e.what();
    throw std::runtime_error("yarp backend: " + what + " on " + port_name("/head/rpc:i") +
                             " failed: " + e.what());
  }
  return reply;
}

std::array<std::int32_t, kHeadAxes> YarpBackendImpl::read_modes() {
  std::lock_guard<std::mutex> lock(link_mutex_);
  const List reply = call({Value::vocab("get"), Value::vocab("icmd"), Value::vocab("cmds")},
                          "[get] [icmd] [cmds]");
  for (const Value& v : reply) {
    if (!v.is_list() || v.list.size() != kHeadAxes) continue;
    std::array<std::int32_t, kHeadAxes> modes{};
    for (int j = 0; j < kHeadAxes; ++j) modes[j] = static_cast<std::int32_t>(v.list[j].integer);
    return modes;
  }
  throw std::runtime_error("yarp backend: [get] [icmd] [cmds] answered '" + to_text(reply) +
                           "', not six control modes");
}

void YarpBackendImpl::set_modes(const std::array<std::int32_t, kHeadAxes>& modes) {
  List list;
  for (std::int32_t m : modes) list.push_back(mode_value(m));
  const List reply =
      call({Value::vocab("set"), Value::vocab("icmd"), Value::vocab("cmds"), Value::of_list(list)},
           "[set] [icmd] [cmds]");
  if (!reply_ok(reply)) {
    throw std::runtime_error("yarp backend: the robot refused control modes (" + to_text(list) +
                             "): '" + to_text(reply) + "'");
  }
}

void YarpBackendImpl::send_velocities(const std::array<double, kHeadAxes>& v) {
  const std::string body =
      encode_bottle({Value::of_list({Value::vocab("vmos")}),
                     Value::of_doubles(std::vector<double>(v.begin(), v.end()))});
  try {
    command_.send('D', body);
    if (record_command_) {
      const double now = dumper_wall_time_s();
      record_command_->write(commands_sent_++, now, now,
                             {Value::of_list({Value::vocab("vmos")}),
                              Value::of_doubles(std::vector<double>(v.begin(), v.end()))});
    }
  } catch (const std::exception& e) {
    link_broken_ = true;
    link_error_ = std::string("streaming to ") + port_name("/head/command:i") + ": " + e.what();
    throw ConnectionError(link_error_);
  }
}

void YarpBackendImpl::send_zero_best_effort() {
  try {
    send_velocities({});
  } catch (const std::exception&) {
    // the link is gone: nothing more can be sent; the boards' own velocity timeout stops them
  }
}

bool YarpBackendImpl::wait_for_state(Clock::time_point after, double timeout_s) const {
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(timeout_s));
  while (Clock::now() < until) {
    {
      std::lock_guard<std::mutex> lock(sample_mutex_);
      if (state_.valid && state_.received > after) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

void YarpBackendImpl::on_state(const Message& m, Clock::time_point received) {
  const List b = decode_bottle(m.body);
  const auto positions = parse_state(b);
  if (!positions) return;
  const std::array<double, kHeadAxes>& q = *positions;
  const double robot_time = m.envelope ? m.envelope->time_s : seconds(received.time_since_epoch());
  if (record_state_) {
    const double rx = dumper_wall_time_s();
    // As yarpdatadumper: the envelope's count and time, the recorder's time when there is none.
    record_state_->write(m.envelope ? m.envelope->sequence : unstamped_states_++,
                         m.envelope ? m.envelope->time_s : rx, rx, b);
  }
  std::lock_guard<std::mutex> lock(sample_mutex_);
  StateSample next;
  next.position_deg = q;
  next.robot_time_s = robot_time;
  next.received = received;
  next.valid = true;
  // The encoders' derivative over the robot's own time stamps (the envelope), not over when
  // the messages happened to arrive. A repeated stamp keeps the previous velocity.
  const double dt = robot_time - state_.robot_time_s;
  if (state_.valid && dt > 1e-4 && dt < 0.5) {
    for (int j = 0; j < kHeadAxes; ++j) {
      next.velocity_deg_s[j] = (q[j] - state_.position_deg[j]) / dt;
    }
  } else if (state_.valid && std::abs(dt) <= 1e-4) {
    next.velocity_deg_s = state_.velocity_deg_s;
  }
  const bool differentiated = state_.valid && dt > 1e-4 && dt < 0.5;
  state_ = next;
  if (!checking_ || !differentiated) return;
  const int axis = motion_axis();
  const double enc = next.velocity_deg_s[axis];
  const double wanted = motion_.position_deg(seconds(received - check_anchor_));
  CheckWindow& w = window_;
  ++w.n;
  w.enc_sq += enc * enc;
  w.track_sq += std::pow(q[axis] - wanted, 2);
  w.p_min = std::min(w.p_min, q[axis]);
  w.p_max = std::max(w.p_max, q[axis]);
  w.w_min = std::min(w.w_min, wanted);
  w.w_max = std::max(w.w_max, wanted);
  const auto fresh = std::chrono::milliseconds(50);
  if (received - ext_received_ < fresh) {
    const double x = ext_velocity_deg_s_[axis];
    ++w.ext_n;
    w.ext_sq += x * x;
    w.ext_err_sq += (x - enc) * (x - enc);
  }
  if (have_gyro_ && received - gyro_received_ < fresh) {
    const double g = gyro_deg_s_[axis - kNeckPitch];
    ++w.gyro_n;
    w.gyro_sq += g * g;
    w.gyro_err_sq += (g - enc) * (g - enc);
  }
}

void YarpBackendImpl::on_state_ext(const Message& m, Clock::time_point received) {
  // (joint positions) [ok] (joint velocities) [ok] ...: the velocities when marked valid (which
  // the cross-check does not take on trust: check_trial_window).
  const auto ext = parse_state_ext(decode_bottle(m.body));
  if (!ext || !ext->velocity_valid) return;
  std::lock_guard<std::mutex> lock(sample_mutex_);
  ext_velocity_deg_s_ = ext->velocity_deg_s;
  ext_received_ = received;
  ext_time_s_ = m.envelope ? m.envelope->time_s : seconds(received.time_since_epoch());
}

void YarpBackendImpl::on_imu(const Message& m, Clock::time_point received) {
  const List b = decode_bottle(m.body);
  if (record_imu_) {
    const double rx = dumper_wall_time_s();
    const std::int64_t id = m.envelope ? m.envelope->sequence : imu_messages_;
    ++imu_messages_;
    record_imu_->write(id, m.envelope ? m.envelope->time_s : rx, rx, b);
  }
  const auto gyro = imu_gyro_deg_s(b, nullptr);
  if (!gyro) return;  // not a gyro message: the encoders stand in (read_head)
  const std::array<double, 3>& raw = *gyro;
  std::lock_guard<std::mutex> lock(sample_mutex_);
  for (int i = 0; i < 3; ++i) {
    const int axis = std::clamp(options_.gyro_axis[i], 0, 2);
    gyro_deg_s_[i] = options_.gyro_sign[i] * raw[axis];
  }
  gyro_received_ = received;
  gyro_time_s_ = m.envelope ? m.envelope->time_s : seconds(received.time_since_epoch());
  have_gyro_ = true;
}

void YarpBackendImpl::on_camera(int eye, const Message& m, Clock::time_point received) {
  RgbImage img = decode_image(m.body);
  CameraFrame f;
  f.t_s = m.envelope ? m.envelope->time_s : seconds(received.time_since_epoch());
  f.width = img.width;
  f.height = img.height;
  f.fy_px = 0.5 * img.height / std::tan(0.5 * options_.camera_fov_y_deg * std::numbers::pi / 180.0);
  f.fx_px = f.fy_px;
  f.cx_px = 0.5 * img.width;
  f.cy_px = 0.5 * img.height;
  f.rgb = std::move(img.rgb);
  std::lock_guard<std::mutex> lock(sample_mutex_);
  frames_[eye] = std::move(f);
}

HeadState YarpBackendImpl::to_head_state(const StateSample& s, double t_s) const {
  HeadState h;
  h.t_s = t_s;
  for (int i = 0; i < 3; ++i) {
    h.neck_deg[i] = s.position_deg[kNeckPitch + i];
    h.neck_vel_deg_s[i] = s.velocity_deg_s[kNeckPitch + i];
    h.eyes_deg[i] = s.position_deg[kEyesTilt + i];
    h.eyes_vel_deg_s[i] = s.velocity_deg_s[kEyesTilt + i];
  }
  std::lock_guard<std::mutex> lock(sample_mutex_);
  // The sources chosen by options_.velocity_source (yarp_backend.h, VelocitySource).
  const VelocitySource source = options_.velocity_source;
  const bool use_ext =
      source == VelocitySource::kStateExt || (source == VelocitySource::kAuto && ext_trusted_);
  // The stamp of the reading that stands for the gyro (HeadState::gyro_sample_t_s): these
  // streams come at the board's rate (100 Hz on an iCub), not at every loop step.
  h.gyro_sample_t_s = s.robot_time_s;
  if (use_ext && Clock::now() - ext_received_ < std::chrono::milliseconds(50)) {
    for (int i = 0; i < 3; ++i) {
      h.neck_vel_deg_s[i] = ext_velocity_deg_s_[kNeckPitch + i];
      h.eyes_vel_deg_s[i] = ext_velocity_deg_s_[kEyesTilt + i];
    }
    h.gyro_sample_t_s = ext_time_s_;
  }
  const bool use_gyro = have_gyro_ && (source == VelocitySource::kGyro ||
                                       (source == VelocitySource::kAuto && gyro_trusted_));
  if (use_gyro) h.gyro_sample_t_s = gyro_time_s_;
  for (int i = 0; i < 3; ++i) {
    h.gyro_deg_s[i] = use_gyro ? gyro_deg_s_[i] : h.neck_vel_deg_s[i];
    if (source == VelocitySource::kGyro && have_gyro_) h.neck_vel_deg_s[i] = gyro_deg_s_[i];
  }
  return h;
}

void YarpBackendImpl::move_to_pose(const std::array<double, kHeadAxes>& target, const char* what) {
  try {
    move_to_pose_unguarded(target, what);
  } catch (const MoveStopped&) {
    throw;  // stopped already
  } catch (...) {
    // A refusal or a lost link mid-move: stop what may have begun.
    stop_move_best_effort();
    throw;
  }
}

void YarpBackendImpl::move_to_pose_unguarded(const std::array<double, kHeadAxes>& target,
                                             const char* what) {
  // With link_mutex_ held and the watchdog disarmed: position mode, reference speeds, the move,
  // then wait (on the state stream) until every joint is within tolerance.
  std::array<std::int32_t, kHeadAxes> pos{};
  pos.fill(kModePosition);
  set_modes(pos);
  const List speeds =
      call({Value::vocab("set"), Value::vocab("vels"),
            Value::of_doubles(std::vector<double>(kHeadAxes, options_.homing_speed_deg_s))},
           "[set] [vels]");
  const List moved = call({Value::vocab("set"), Value::vocab("poss"),
                           Value::of_doubles(std::vector<double>(target.begin(), target.end()))},
                          "[set] [poss]");
  if (!reply_ok(speeds) || !reply_ok(moved)) {
    throw std::runtime_error(std::string("yarp backend: the robot refused the position move to ") +
                             what + ": '" + to_text(moved) + "'");
  }
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(options_.homing_timeout_s));
  // Every way out of the wait but arriving stops the move: the board would otherwise carry it
  // on to the pose after we gave up on it.
  for (;;) {
    const StateSample s = newest_state();
    double worst = 0.0;
    for (int j = 0; j < kHeadAxes; ++j) {
      worst = std::max(worst, std::abs(s.position_deg[j] - target[j]));
    }
    if (worst <= options_.homing_tolerance_deg) break;
    const bool interrupted = interrupts_ && g_interrupted != 0;
    if (interrupted || abort_move_) {
      stop_move_best_effort();
      throw MoveStopped(std::string("yarp backend: ") +
                        (interrupted ? "interrupted (SIGINT/SIGTERM)" : "stopped") +
                        " during the move to " + what +
                        "; the move was stopped ([set] [stos]) and the control modes restored");
    }
    if (Clock::now() > deadline) {
      stop_move_best_effort();
      throw MoveStopped(std::string("yarp backend: the head did not reach ") + what + " within " +
                        std::to_string(options_.homing_timeout_s) + " s (still " +
                        std::to_string(worst) +
                        " deg away); the move was stopped. Is the E-stop pressed or the board "
                        "idle?");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::array<std::int32_t, kHeadAxes> vel{};
  vel.fill(kModeVelocity);
  set_modes(vel);
  send_velocities({});
}

void YarpBackendImpl::stop_move_best_effort() {
  // With link_mutex_ held. Each step on its own: one failing must not keep the others back.
  try {
    call({Value::vocab("set"), Value::vocab("stos")}, "[set] [stos]");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "yarp backend: could not stop the position move: %s\n", e.what());
  }
  send_zero_best_effort();
  try {
    set_modes(saved_modes_);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "yarp backend: could not restore the control modes: %s\n", e.what());
  }
}

std::array<double, kHeadAxes> YarpBackendImpl::start_pose() const {
  // The neck where the motion starts, the other neck joints at 0, the eyes centred, the
  // vergence held.
  std::array<double, kHeadAxes> target{};
  target[motion_axis()] = motion_.position_deg(0.0);
  target[kEyesVergence] = vergence_target_deg_;
  return target;
}

HeadState YarpBackendImpl::start(const HeadMotion& motion) {
  abort_move_ = false;  // a stop() before this start was for the previous run
  const int axis = motion.plane == Plane::kHorizontal ? kNeckYaw : kNeckPitch;
  const double margin = options_.joint_limit_margin_deg;
  // The position's extremes over what the motion repeats (or one trial): a scenario has checked
  // the whole run against the neck's nominal range; this is the robot's own limits and margin.
  const PositionExtent extent = motion.position_extent_deg(motion.span_s());
  for (double p : {extent.min_deg, extent.max_deg}) {
    const JointLimits& lim = options_.joint_limits[axis];
    if (p < lim.min_deg + margin || p > lim.max_deg - margin) {
      throw std::invalid_argument(
          std::string("yarp backend: the head motion swings ") + kHeadJointNames[axis] + " to " +
          std::to_string(p) + " deg, outside its limits " + std::to_string(lim.min_deg) + ".." +
          std::to_string(lim.max_deg) + " deg (less the margin); lower the velocities of " +
          motion.describe());
    }
  }
  if (!wait_for_state(Clock::time_point{}, options_.connect_timeout_s)) {
    throw std::runtime_error("yarp backend: no message on " + port_name("/head/state:o") +
                             " within " + std::to_string(options_.connect_timeout_s) + " s");
  }
  std::lock_guard<std::mutex> lock(link_mutex_);
  armed_ = false;
  running_ = false;
  {
    std::lock_guard<std::mutex> samples(sample_mutex_);
    checking_ = false;  // before motion_ changes: the state reader reads it while checking
    ext_trusted_ = gyro_trusted_ = false;
    checks_.clear();
  }
  motion_ = motion;
  vergence_target_deg_ =
      std::clamp(newest_state().position_deg[kEyesVergence], options_.joint_limits[5].min_deg,
                 options_.joint_limits[5].max_deg);
  move_to_pose(start_pose(), "the start pose");
  t_s_ = 0.0;
  // The joints hold still (zero velocity) until the first step, which starts the motion's clock
  // and arms the watchdog: the loop may take a while to begin.
  first_step_ = true;
  running_ = true;
  return to_head_state(newest_state(), 0.0);
}

std::optional<std::string> YarpBackendImpl::link_problem() const {
  if (link_broken_) return link_error_;
  if (!state_reader_ || !state_reader_->alive()) {
    return "the state stream " + port_name("/head/state:o") + " closed" +
           (state_reader_ ? " (" + state_reader_->error() + ")" : "");
  }
  const StateSample s = newest_state();
  const double age = seconds(Clock::now() - s.received);
  if (age > options_.stall_timeout_s) {
    return "no state from " + port_name("/head/state:o") + " for " + std::to_string(age) + " s";
  }
  return std::nullopt;
}

void YarpBackendImpl::recover(const std::string& cause) {
  std::fprintf(stderr, "yarp backend: lost the robot (%s); eyes stopped, reconnecting\n",
               cause.c_str());
  send_zero_best_effort();
  drop_link();
  const auto give_up =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(options_.reconnect_timeout_s));
  std::string last_error = cause;
  while (Clock::now() < give_up) {
    try {
      connect_link();
      const auto connected = Clock::now();
      if (!wait_for_state(connected, options_.stall_timeout_s)) {
        throw std::runtime_error("no state after reconnecting");
      }
      // A restarted robot may stand anywhere: velocity mode, and the neck's position
      // correction brings it back onto the motion within its velocity limit.
      std::array<std::int32_t, kHeadAxes> vel{};
      vel.fill(kModeVelocity);
      set_modes(vel);
      send_velocities({});
      ++reconnects;
      std::fprintf(stderr, "yarp backend: reconnected to %s\n", port_name("/head").c_str());
      return;
    } catch (const std::exception& e) {
      last_error = e.what();
      drop_link();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  running_ = false;
  armed_ = false;
  throw std::runtime_error("yarp backend: lost the connection to " + port_name("/head") + " (" +
                           cause + ") and could not reconnect within " +
                           std::to_string(options_.reconnect_timeout_s) + " s (" + last_error +
                           "); the eyes were stopped");
}

HeadState YarpBackendImpl::step(const EyeVelocityCommand& command, double dt_s) {
  if (!running_) throw std::logic_error("yarp backend: step() before start() or after stop()");
  if (interrupts_ && g_interrupted != 0) {
    stop();
    throw std::runtime_error(
        "yarp backend: interrupted (SIGINT/SIGTERM); the joints were stopped "
        "and their control modes restored");
  }
  std::array<double, kHeadAxes> v{};
  std::string problem;
  {
    std::lock_guard<std::mutex> lock(link_mutex_);
    if (first_step_) {
      // The first step is due now: a loop that paces itself calls each step when its time has
      // come, and must not be held back a step; a loop that does not is paced from here on.
      first_step_ = false;
      anchor_wall_ = Clock::now() - std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(dt_s));
      last_command_ticks_ = anchor_wall_.time_since_epoch().count();
      armed_ = true;
      std::lock_guard<std::mutex> samples(sample_mutex_);
      check_anchor_ = anchor_wall_;
      window_ = CheckWindow{};
      window_end_s_ = std::max(motion_.trial_s(), 0.5);
      window_trips_ = watchdog_trips + reconnects;
      checking_ = true;
    }
    if (auto problem = link_problem()) recover(*problem);
    const StateSample s = newest_state();
    // The neck is a physical joint: it follows the motion in wall time since start(), whatever
    // the loop's own pace.
    const double t_now = seconds(Clock::now() - anchor_wall_);
    const double t_mid = t_now + 0.5 * dt_s;
    const int axis = motion_axis();
    const double gain = options_.neck_position_gain_per_s;
    for (int j : {kNeckPitch, kNeckRoll, kNeckYaw}) {
      const double wanted = j == axis ? motion_.position_deg(t_now) : 0.0;
      const double feedforward = j == axis ? motion_.velocity_deg_s(t_mid) : 0.0;
      v[j] = std::clamp(feedforward + gain * (wanted - s.position_deg[j]),
                        -options_.neck_velocity_limit_deg_s, options_.neck_velocity_limit_deg_s);
    }
    v[kEyesTilt] = command.tilt_deg_s;
    v[kEyesVersion] = command.version_deg_s;
    v[kEyesVergence] = gain * (vergence_target_deg_ - s.position_deg[kEyesVergence]);
    for (int j : {kEyesTilt, kEyesVersion, kEyesVergence}) {
      const double limit = options_.eye_velocity_limit_deg_s;
      v[j] = std::isfinite(v[j]) ? std::clamp(v[j], -limit, limit) : 0.0;
    }
    for (int j = 0; j < kHeadAxes; ++j) {
      const JointLimits& lim = options_.joint_limits[j];
      const double m = options_.joint_limit_margin_deg;
      if ((s.position_deg[j] >= lim.max_deg - m && v[j] > 0) ||
          (s.position_deg[j] <= lim.min_deg + m && v[j] < 0)) {
        v[j] = 0.0;
      }
    }
    try {
      send_velocities(v);
    } catch (const ConnectionError& e) {
      recover(e.what());
      send_velocities(v);
    }
    last_command_ticks_ = Clock::now().time_since_epoch().count();
    problem = check_trial_window(seconds(Clock::now() - anchor_wall_));
  }
  if (!problem.empty()) {
    stop();
    throw std::runtime_error("yarp backend: " + problem + "; the joints were stopped");
  }
  // Paced to the wall clock: a step ends dt after the previous one was due. A loop that fell
  // behind gets its steps at once until it has caught up (it paces itself; the watchdog holds
  // the joints when it stalls).
  t_s_ += dt_s;
  std::this_thread::sleep_until(anchor_wall_ + std::chrono::duration_cast<Clock::duration>(
                                                   std::chrono::duration<double>(t_s_)));
  return to_head_state(newest_state(), t_s_);
}

std::string YarpBackendImpl::check_trial_window(double t_now) {
  CheckWindow w;
  VelocityCheck c;
  {
    std::lock_guard<std::mutex> lock(sample_mutex_);
    if (t_now < window_end_s_) return "";
    w = window_;
    window_ = CheckWindow{};
    window_end_s_ += std::max(motion_.trial_s(), 0.5);
    c.trial = static_cast<int>(checks_.size()) + 1;
  }
  const int axis = motion_axis();
  const char* joint = kHeadJointNames[axis];
  c.samples = w.n;
  // A trial the link interrupted (a reconnection, a watchdog trip, a stalled stream: too few
  // state:o messages) is not judged: the watchdog and the reconnection deal with those.
  const int trips = watchdog_trips + reconnects;
  const bool interrupted = trips != window_trips_ || w.n < 10;
  window_trips_ = trips;
  if (interrupted) {
    std::lock_guard<std::mutex> lock(sample_mutex_);
    c.note = "not checked: the link was interrupted in trial " + std::to_string(c.trial);
    c.state_ext_ok = ext_trusted_;
    c.gyro_ok = gyro_trusted_;
    checks_.push_back(c);
    return "";
  }
  auto rms = [](double sq, int n) { return n > 0 ? std::sqrt(sq / n) : 0.0; };
  c.encoder_rms_deg_s = rms(w.enc_sq, w.n);
  const bool moving = c.encoder_rms_deg_s >= options_.velocity_floor_deg_s;
  const double allowed =
      options_.velocity_tolerance * c.encoder_rms_deg_s + options_.velocity_floor_deg_s;
  char buf[400];
  std::string ext_note, gyro_note;
  auto verdict = [&](const char* what, int n, double sq, double err_sq, bool previous,
                     double* out_rms, double* out_err, std::string* note) {
    *out_rms = rms(sq, n);
    *out_err = rms(err_sq, n);
    if (!moving) return previous;  // a still head tells nothing
    const bool constant = *out_rms < 0.05 * c.encoder_rms_deg_s;
    const bool ok = !constant && *out_err <= allowed;
    if (!ok) {
      std::snprintf(
          buf, sizeof buf,
          "%s %s in trial %d: its %s velocity RMS %.2f deg/s, the encoders' %.2f "
          "deg/s (difference RMS %.2f, allowed %.2f)",
          what, constant ? "is constant while the encoders move" : "disagrees with the encoders",
          c.trial, joint, *out_rms, c.encoder_rms_deg_s, *out_err, allowed);
      *note = buf;
      c.note += (c.note.empty() ? "" : "; ") + *note;
    }
    return ok;
  };
  c.have_state_ext = w.ext_n > w.n / 2;
  c.have_gyro = w.gyro_n > w.n / 2;
  bool ext_ok = false, gyro_ok = false;
  {
    std::lock_guard<std::mutex> lock(sample_mutex_);
    ext_ok = ext_trusted_;
    gyro_ok = gyro_trusted_;
  }
  if (c.have_state_ext) {
    ext_ok = verdict("stateExt:o", w.ext_n, w.ext_sq, w.ext_err_sq, ext_ok, &c.state_ext_rms_deg_s,
                     &c.state_ext_error_rms_deg_s, &ext_note);
  } else {
    ext_ok = false;
  }
  if (c.have_gyro) {
    gyro_ok = verdict("the IMU gyro", w.gyro_n, w.gyro_sq, w.gyro_err_sq, gyro_ok,
                      &c.gyro_rms_deg_s, &c.gyro_error_rms_deg_s, &gyro_note);
  } else {
    gyro_ok = false;
  }
  c.state_ext_ok = ext_ok;
  c.gyro_ok = gyro_ok;
  // Did the head follow the motion?
  std::string problem;
  {
    c.measured_amplitude_deg = 0.5 * (w.p_max - w.p_min);
    c.motion_amplitude_deg = 0.5 * (w.w_max - w.w_min);
    c.tracking_rms_deg = rms(w.track_sq, w.n);
    if (c.motion_amplitude_deg >= 0.5) {
      const double ratio = c.measured_amplitude_deg / c.motion_amplitude_deg;
      const double track_allowed =
          options_.follow_tracking_tolerance * c.motion_amplitude_deg + 0.5;
      if (std::abs(ratio - 1.0) > options_.follow_amplitude_tolerance ||
          c.tracking_rms_deg > track_allowed) {
        c.followed = false;
        std::snprintf(buf, sizeof buf,
                      "the head did not follow the motion in trial %d: %s swung %.2f deg "
                      "(amplitude, from the encoders) where the motion asks %.2f deg "
                      "(tolerance %.0f %%), tracking error RMS %.2f deg (allowed %.2f). Is the "
                      "E-stop pressed, the board idle or faulted, or --robot another robot's?",
                      c.trial, joint, c.measured_amplitude_deg, c.motion_amplitude_deg,
                      100 * options_.follow_amplitude_tolerance, c.tracking_rms_deg, track_allowed);
        problem = buf;
      }
    }
  }
  const VelocitySource source = options_.velocity_source;
  bool ext_changed, gyro_changed;
  {
    std::lock_guard<std::mutex> lock(sample_mutex_);
    ext_changed = ext_ok != ext_trusted_ || checks_.empty();
    gyro_changed = gyro_ok != gyro_trusted_ || checks_.empty();
    ext_trusted_ = ext_ok;
    gyro_trusted_ = gyro_ok;
    checks_.push_back(c);
  }
  // Said when a verdict changes (and after the first trial), not every trial.
  if ((ext_changed && c.have_state_ext) || (gyro_changed && c.have_gyro)) {
    std::fprintf(stderr,
                 "yarp backend: trial %d: velocities of %s: encoders RMS %.2f deg/s; stateExt:o "
                 "%s; IMU gyro %s; using %s\n",
                 c.trial, joint, c.encoder_rms_deg_s,
                 !c.have_state_ext ? "absent" : (ext_ok ? "agrees" : "disagrees, not used"),
                 !c.have_gyro ? "absent" : (gyro_ok ? "agrees" : "disagrees, not used"),
                 source == VelocitySource::kStateExt ? "stateExt:o (--velocity-source stateext)"
                 : source == VelocitySource::kGyro   ? "the gyro (--velocity-source gyro)"
                 : source == VelocitySource::kEncoders
                     ? "the encoders (--velocity-source encoders)"
                     : (ext_ok ? "stateExt:o for the joints" : "the encoders for the joints"));
    if (!c.note.empty()) std::fprintf(stderr, "yarp backend: %s\n", c.note.c_str());
  }
  if (!problem.empty()) return problem;
  if (moving && source == VelocitySource::kStateExt && !ext_ok) {
    return "--velocity-source stateext, but " +
           (ext_note.empty() ? "stateExt:o is absent" : ext_note) +
           ". Fix: --velocity-source auto (or encoders)";
  }
  if (moving && source == VelocitySource::kGyro && !gyro_ok) {
    return "--velocity-source gyro, but " + (gyro_note.empty() ? "the IMU is absent" : gyro_note) +
           ". Fix: --velocity-source auto (or encoders)";
  }
  return "";
}

void YarpBackendImpl::stop() {
  abort_move_ = true;  // a start() moving to its pose (holding the link) stops the move and ends
  std::lock_guard<std::mutex> lock(link_mutex_);
  armed_ = false;
  {
    std::lock_guard<std::mutex> samples(sample_mutex_);
    checking_ = false;
  }
  if (!running_) return;
  running_ = false;
  send_zero_best_effort();
  if (link_broken_) return;
  try {
    set_modes(saved_modes_);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "yarp backend: could not restore the control modes: %s\n", e.what());
  }
}

bool YarpBackendImpl::capture(Camera camera, CameraFrame* frame) {
  if (!options_.cameras || camera == Camera::kScene) return false;
  const int eye = camera == Camera::kLeftEye ? 0 : 1;
  const auto until = Clock::now() + std::chrono::milliseconds(500);
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(sample_mutex_);
      if (frames_[eye]) {
        *frame = *frames_[eye];
        return true;
      }
    }
    if (Clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void YarpBackendImpl::watchdog_loop() {
  const auto timeout = std::chrono::duration<double, std::milli>(options_.watchdog_timeout_ms);
  bool tripped = false;
  auto last_zero = Clock::time_point{};
  std::unique_lock<std::mutex> wlock(watchdog_mutex_);
  while (!quit_) {
    watchdog_cv_.wait_for(wlock, std::chrono::milliseconds(10));
    if (quit_) break;
    if (!armed_) {
      tripped = false;
      continue;
    }
    const auto now = Clock::now();
    const auto last_command = Clock::time_point(Clock::duration(last_command_ticks_.load()));
    const StateSample s = newest_state();
    std::string why;
    if (interrupts_ && g_interrupted != 0) {
      why = "interrupted";
    } else if (now - last_command > timeout) {
      why = "no fresh command for " +
            std::to_string(static_cast<int>(seconds(now - last_command) * 1000)) + " ms";
    } else if (now - s.received > timeout) {
      why = "the state stream " + port_name("/head/state:o") + " stalled for " +
            std::to_string(static_cast<int>(seconds(now - s.received) * 1000)) + " ms";
    }
    if (why.empty()) {
      tripped = false;
      continue;
    }
    if (!tripped) {
      tripped = true;
      ++watchdog_trips;
      watchdog_message_ = "watchdog: " + why + "; joints stopped";
      std::fprintf(stderr, "yarp backend: %s\n", watchdog_message_.c_str());
    }
    if (now - last_zero > std::chrono::milliseconds(50)) {
      last_zero = now;
      wlock.unlock();
      {
        std::unique_lock<std::mutex> link(link_mutex_, std::try_to_lock);
        // When step() holds the link it is sending a fresh command anyway.
        if (link.owns_lock() && armed_) send_zero_best_effort();
      }
      wlock.lock();
    }
  }
}

YarpBackend::YarpBackend(YarpBackendOptions options)
    : impl_(std::make_unique<YarpBackendImpl>(std::move(options))) {}
YarpBackend::~YarpBackend() = default;
HeadState YarpBackend::start(const HeadMotion& motion) { return impl_->start(motion); }
HeadState YarpBackend::step(const EyeVelocityCommand& command, double dt_s) {
  return impl_->step(command, dt_s);
}
void YarpBackend::stop() { impl_->stop(); }
bool YarpBackend::capture(Camera camera, CameraFrame* frame) {
  return impl_->capture(camera, frame);
}
int YarpBackend::watchdog_trips() const { return impl_->watchdog_trips; }
int YarpBackend::reconnects() const { return impl_->reconnects; }
std::string YarpBackend::last_watchdog_message() const { return impl_->last_watchdog_message(); }
SensedVelocities YarpBackend::sensed() const { return impl_->sensed(); }
std::vector<VelocityCheck> YarpBackend::velocity_checks() const { return impl_->velocity_checks(); }

SensedVelocities YarpBackendImpl::sensed() const {
  std::lock_guard<std::mutex> lock(sample_mutex_);
  SensedVelocities out;
  out.encoders_deg_s = state_.velocity_deg_s;
  const auto fresh = std::chrono::milliseconds(50);
  out.have_state_ext = Clock::now() - ext_received_ < fresh;
  out.state_ext_deg_s = ext_velocity_deg_s_;
  out.have_gyro = have_gyro_ && Clock::now() - gyro_received_ < fresh;
  out.gyro_deg_s = gyro_deg_s_;
  return out;
}

std::unique_ptr<HeadBackend> make_yarp_backend(const YarpBackendOptions& options) {
  return std::make_unique<YarpBackend>(options);
}

}  // namespace vorbench::robot
