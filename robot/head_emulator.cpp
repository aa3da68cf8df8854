#include "robot/head_emulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "robot/image.h"

namespace vorbench::robot {
namespace {

double wall_time_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

bool known_mode(std::int32_t mode) {
  return mode == kModePosition || mode == kModeVelocity || mode == kModePositionDirect ||
         mode == kModeIdle;
}

List ok() { return {Value::vocab("ok")}; }
List fail() { return {Value::vocab("fail")}; }

// A request word: a vocab ([get]) or the same word as a string (get), as `yarp rpc` sends
// what is typed.
bool is_word_at(const List& l, std::size_t i, std::string_view name) {
  return i < l.size() && (l[i].is_vocab(name) || (l[i].is_string() && l[i].bytes == name));
}

Value mode_value(std::int32_t mode) {
  Value v = Value::int32(mode);
  v.type = ValueType::kVocab;
  return v;
}

// A control mode given as a vocab or a word; 0 for anything else.
std::int32_t mode_of(const Value& v) {
  if (v.type == ValueType::kVocab) return static_cast<std::int32_t>(v.integer);
  if (v.is_string() && v.bytes.size() <= 4) return vocab(v.bytes);
  return 0;
}

// A joint index argument, or -1.
int joint_at(const List& l, std::size_t i) {
  if (i >= l.size() || !l[i].is_int()) return -1;
  const auto j = l[i].integer;
  return j >= 0 && j < kHeadAxes ? static_cast<int>(j) : -1;
}

bool doubles_at(const List& l, std::size_t i, std::size_t n, std::vector<double>* out) {
  if (i >= l.size() || !l[i].is_list() || l[i].list.size() != n) return false;
  out->clear();
  for (const Value& v : l[i].list) {
    if (!v.is_number()) return false;
    out->push_back(v.as_double("value"));
  }
  return true;
}

}  // namespace

HeadEmulator::HeadEmulator(vorbench::HeadBackend& backend, HeadEmulatorOptions options)
    : backend_(backend), options_(std::move(options)), rng_(options_.seed) {
  modes_.fill(kModePosition);
  reference_speed_deg_s_.fill(options_.default_reference_speed_deg_s);
}

HeadEmulator::~HeadEmulator() { stop(); }

void HeadEmulator::start() {
  if (started_) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const HeadState s = backend_.start(vorbench::HeadMotion{});
    backend_time_s_ = s.t_s;
    position_deg_.fill(0.0);
    position_deg_[kEyesTilt] = s.eyes_deg[0];
    position_deg_[kEyesVersion] = s.eyes_deg[1];
    target_deg_ = requested_deg_ = position_deg_;
    CameraFrame probe;
    has_cameras_ = options_.cameras && backend_.capture(Camera::kLeftEye, &probe);
  }
  const NameClient names(options_.name_server);
  PortServerOptions base;
  base.host = options_.listen_host;
  base.limits.max_message_bytes = kHeadMaxMessageBytes;
  base.limits.max_text_bytes = std::min(base.limits.max_text_bytes, kHeadMaxMessageBytes);
  base.connection_limits = options_.connection_limits;
  base.resolve = [names](const std::string& name) { return names.query(name); };
  auto add = [&](const std::string& suffix, PortServer::DataHandler handler) {
    PortServerOptions o = base;
    o.name = options_.robot_prefix + suffix;
    ports_.push_back(std::make_unique<PortServer>(o, std::move(handler)));
    return ports_.back().get();
  };
  add("/head/rpc:i", [this](const List& r, const Message&) { return on_rpc(r); });
  add("/head/command:i", [this](const List& r, const Message&) { return on_command(r); });
  state_port_ = add("/head/state:o", nullptr);
  state_ext_port_ = add("/head/stateExt:o", nullptr);
  imu_port_ = add("/head/inertials/measures:o", nullptr);
  if (has_cameras_) {
    cam_left_port_ = add("/cam/left", nullptr);
    cam_right_port_ = add("/cam/right", nullptr);
  }
  for (auto& p : ports_) p->start();
  try {
    for (auto& p : ports_) names.register_port(p->name(), p->contact().host, p->port());
  } catch (...) {
    for (auto& p : ports_) p->stop();
    ports_.clear();
    throw;
  }
  stopping_ = false;
  started_ = true;
  control_thread_ = std::thread([this] { control_loop(); });
}

void HeadEmulator::stop() {
  if (!started_) return;
  stopping_ = true;
  if (control_thread_.joinable()) control_thread_.join();
  const NameClient names(options_.name_server, 0.5);
  for (auto& p : ports_) {
    try {
      names.unregister(p->name());
    } catch (const std::exception&) {
      // the name server may be gone already; the ports close regardless
    }
  }
  for (auto& p : ports_) p->stop();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    backend_.stop();
  }
  started_ = false;
}

std::vector<Contact> HeadEmulator::ports() const {
  std::vector<Contact> out;
  for (const auto& p : ports_) out.push_back(p->contact());
  return out;
}

std::array<double, kHeadAxes> HeadEmulator::joint_positions() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return position_deg_;
}

std::array<double, kHeadAxes> HeadEmulator::joint_velocities() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return velocity_deg_s_;
}

std::array<std::int32_t, kHeadAxes> HeadEmulator::control_modes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return modes_;
}

double HeadEmulator::quantised(double deg) const {
  const double r = options_.encoder_resolution_deg;
  return r > 0 ? std::round(deg / r) * r : deg;
}

List HeadEmulator::stamp_tail() {
  return {Value::vocab("tsta"), Value::int32(stamp_sequence_), Value::float64(stamp_time_s_)};
}

void HeadEmulator::schedule(std::function<void()> apply) {
  // Called with mutex_ held. Commands keep their order whatever the jitter.
  double delay_ms = options_.command_latency_ms;
  if (options_.command_jitter_ms > 0) {
    std::uniform_real_distribution<double> u(-options_.command_jitter_ms,
                                             options_.command_jitter_ms);
    delay_ms += u(rng_);
  }
  auto due = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double, std::milli>(std::max(0.0, delay_ms)));
  due = std::max(due, last_due_);
  last_due_ = due;
  if (delay_ms <= 0 && pending_.empty()) {
    apply();
    return;
  }
  pending_.push_back({due, std::move(apply)});
}

List HeadEmulator::on_rpc(const List& r) {
  // As YARP's controlBoard_nws_yarp: requests as vocabs ([get] [axes]) or plain words (get
  // axes, as typed into `yarp rpc`); a get reply echoes the request's words as they came,
  // then [tsta] <seq> <time> (the last state:o envelope) and [ok]; anything not served is
  // answered [fail].
  std::lock_guard<std::mutex> lock(mutex_);
  const bool get = is_word_at(r, 0, "get");
  const bool set = is_word_at(r, 0, "set");
  if (!get && !set) return fail();
  auto with_tail = [&](List reply) {
    for (Value& v : stamp_tail()) reply.push_back(std::move(v));
    reply.push_back(Value::vocab("ok"));
    return reply;
  };
  auto is = [&](std::size_t words, List values) {
    List reply = {Value::vocab("is")};
    for (std::size_t i = 1; i <= words && i < r.size(); ++i) reply.push_back(r[i]);
    for (Value& v : values) reply.push_back(std::move(v));
    return with_tail(std::move(reply));
  };
  auto joint_values = [&](const auto& values) {
    std::vector<double> out(values.begin(), values.end());
    return Value::of_doubles(out);
  };
  if (get) {
    if (is_word_at(r, 1, "prot")) {
      return {r[1], Value::int32(kControlBoardProtocolMajor),
              Value::int32(kControlBoardProtocolMinor), Value::int32(0), Value::vocab("ok")};
    }
    if (is_word_at(r, 1, "axes")) return is(1, {Value::int32(kHeadAxes)});
    if (is_word_at(r, 1, "encs")) {
      std::array<double, kHeadAxes> q{};
      for (int j = 0; j < kHeadAxes; ++j) q[j] = quantised(position_deg_[j]);
      return is(1, {joint_values(q)});
    }
    if (is_word_at(r, 1, "vels")) return is(1, {joint_values(reference_speed_deg_s_)});
    if (is_word_at(r, 1, "accs")) return is(1, {joint_values(reference_acceleration_deg_s2_)});
    if (is_word_at(r, 1, "icmd") && is_word_at(r, 2, "cmds")) {
      List modes;
      for (std::int32_t m : modes_) modes.push_back(mode_value(m));
      return with_tail({Value::vocab("is"), r[2], Value::of_list(modes)});
    }
    if (is_word_at(r, 1, "icmd") && is_word_at(r, 2, "cmod")) {
      const int j = joint_at(r, 3);
      if (j < 0) return fail();
      return with_tail({Value::vocab("is"), r[3], mode_value(modes_[j])});
    }
    auto done = [&](int j) {
      return std::abs(requested_deg_[j] - position_deg_[j]) < 0.1 &&
             std::abs(target_deg_[j] - position_deg_[j]) < 0.1;
    };
    if (is_word_at(r, 1, "dons")) {
      bool all = true;
      for (int j = 0; j < kHeadAxes; ++j) all = all && done(j);
      return is(1, {Value::int32(all ? 1 : 0)});
    }
    // Per-joint requests: <word> j; the reply does not echo j.
    const int j = joint_at(r, 2);
    if (j < 0) return fail();
    const bool eye = j >= kEyesTilt;
    if (is_word_at(r, 1, "enc")) return is(1, {Value::float64(quantised(position_deg_[j]))});
    if (is_word_at(r, 1, "vel")) return is(1, {Value::float64(reference_speed_deg_s_[j])});
    if (is_word_at(r, 1, "acc")) return is(1, {Value::float64(reference_acceleration_deg_s2_[j])});
    if (is_word_at(r, 1, "don")) return is(1, {Value::int32(done(j) ? 1 : 0)});
    if (is_word_at(r, 1, "llim")) {
      return is(1, {Value::float64(kHeadJointLimits[j].min_deg),
                    Value::float64(kHeadJointLimits[j].max_deg)});
    }
    if (is_word_at(r, 1, "vlim")) {
      return is(1, {Value::float64(0.0), Value::float64(eye ? options_.eye_velocity_max_deg_s
                                                            : options_.neck_velocity_max_deg_s)});
    }
    if (is_word_at(r, 1, "name")) return is(1, {Value::string(kHeadJointNames[j])});
    return fail();
  }
  // set
  auto hold = [this](int j) {
    target_deg_[j] = requested_deg_[j] = position_deg_[j];
    velocity_command_deg_s_[j] = 0.0;
  };
  if (is_word_at(r, 1, "icmd") && is_word_at(r, 2, "cmod")) {
    const int j = joint_at(r, 3);
    const std::int32_t mode = r.size() > 4 ? mode_of(r[4]) : 0;
    if (j < 0 || !known_mode(mode)) return fail();
    modes_[j] = mode;
    hold(j);
    return ok();
  }
  if (is_word_at(r, 1, "icmd") && is_word_at(r, 2, "cmds")) {
    if (r.size() < 4 || !r[3].is_list() || r[3].list.size() != kHeadAxes) return fail();
    for (const Value& v : r[3].list) {
      if (!known_mode(mode_of(v))) return fail();
    }
    for (int j = 0; j < kHeadAxes; ++j) {
      modes_[j] = mode_of(r[3].list[j]);
      hold(j);
    }
    return ok();
  }
  if (is_word_at(r, 1, "pos")) {
    const int j = joint_at(r, 2);
    if (j < 0 || r.size() < 4 || !r[3].is_number() || modes_[j] != kModePosition) return fail();
    const double deg = r[3].as_double("position");
    requested_deg_[j] = deg;
    schedule([this, j, deg] { target_deg_[j] = deg; });
    return ok();
  }
  if (is_word_at(r, 1, "poss")) {
    std::vector<double> q;
    if (!doubles_at(r, 2, kHeadAxes, &q)) return fail();
    for (int j = 0; j < kHeadAxes; ++j) {
      if (modes_[j] == kModePosition) requested_deg_[j] = q[j];
    }
    schedule([this, q] {
      for (int j = 0; j < kHeadAxes; ++j) {
        if (modes_[j] == kModePosition) target_deg_[j] = q[j];
      }
    });
    return ok();
  }
  const bool speed = is_word_at(r, 1, "vel"), speeds = is_word_at(r, 1, "vels");
  const bool accel = is_word_at(r, 1, "acc"), accels = is_word_at(r, 1, "accs");
  if (speed || accel) {
    const int j = joint_at(r, 2);
    if (j < 0 || r.size() < 4 || !r[3].is_number()) return fail();
    (speed ? reference_speed_deg_s_ : reference_acceleration_deg_s2_)[j] =
        std::abs(r[3].as_double("reference speed"));
    return ok();
  }
  if (speeds || accels) {
    std::vector<double> v;
    if (!doubles_at(r, 2, kHeadAxes, &v)) return fail();
    for (int j = 0; j < kHeadAxes; ++j) {
      (speeds ? reference_speed_deg_s_ : reference_acceleration_deg_s2_)[j] = std::abs(v[j]);
    }
    return ok();
  }
  if (is_word_at(r, 1, "stop") || is_word_at(r, 1, "stos")) {
    // In order with the commands before it: a stop sent after a position move must not be
    // overtaken by that move (which would then run to its end).
    const int only = is_word_at(r, 1, "stop") ? joint_at(r, 2) : -1;  // -1: every joint
    for (int j = 0; j < kHeadAxes; ++j) {
      if (only < 0 || j == only) requested_deg_[j] = position_deg_[j];
    }
    schedule([this, only] {
      for (int j = 0; j < kHeadAxes; ++j) {
        if (only >= 0 && j != only) continue;
        velocity_command_deg_s_[j] = 0.0;
        target_deg_[j] = requested_deg_[j] = position_deg_[j];
      }
    });
    return ok();
  }
  return fail();  // velocity moves are streamed on command:i; the rest is not served
}

List HeadEmulator::on_command(const List& r) {
  // PortablePair<Bottle, Vector>: (head) (values)
  if (r.size() != 2 || !r[0].is_list() || !r[1].is_list() || r[0].list.empty()) return {};
  const List& head = r[0].list;
  std::vector<double> values;
  for (const Value& v : r[1].list) {
    if (!v.is_number()) return {};
    values.push_back(v.as_double("command value"));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  auto velocity = [this](int j, double v) {
    if (modes_[j] != kModeVelocity) return;  // as the board: ignored outside velocity mode
    velocity_command_deg_s_[j] = v;
    velocity_command_time_[j] = Clock::now();
  };
  auto position = [this](int j, double deg, std::int32_t mode) {
    if (modes_[j] == mode) target_deg_[j] = deg;
  };
  if (head[0].is_vocab("vmos") && values.size() == kHeadAxes) {
    schedule([velocity, values] {
      for (int j = 0; j < kHeadAxes; ++j) velocity(j, values[j]);
    });
  } else if (head[0].is_vocab("vmo") && joint_at(head, 1) >= 0 && values.size() == 1) {
    const int j = joint_at(head, 1);
    schedule([velocity, j, values] { velocity(j, values[0]); });
  } else if (head[0].is_vocab("vmog") && head.size() == 3 && head[2].is_list() &&
             head[2].list.size() == values.size()) {
    std::vector<int> joints;
    for (std::size_t i = 0; i < values.size(); ++i) {
      const int j = joint_at(head[2].list, i);
      if (j < 0) return {};
      joints.push_back(j);
    }
    schedule([velocity, joints, values] {
      for (std::size_t i = 0; i < joints.size(); ++i) velocity(joints[i], values[i]);
    });
  } else if ((head[0].is_vocab("poss") || head[0].is_vocab("dpos")) && values.size() == kHeadAxes) {
    const std::int32_t mode = head[0].is_vocab("poss") ? kModePosition : kModePositionDirect;
    schedule([position, values, mode] {
      for (int j = 0; j < kHeadAxes; ++j) position(j, values[j], mode);
    });
  } else if ((head[0].is_vocab("pos") || head[0].is_vocab("dpo")) && joint_at(head, 1) >= 0 &&
             values.size() == 1) {
    const int j = joint_at(head, 1);
    const std::int32_t mode = head[0].is_vocab("pos") ? kModePosition : kModePositionDirect;
    schedule([position, j, values, mode] { position(j, values[0], mode); });
  }
  return {};
}

void HeadEmulator::control_loop() {
  // Fixed steps of the nominal period (a physics backend takes only whole multiples of its own
  // step), scheduled on the wall clock; a late tick is followed at once by the next.
  const double dt_s = 1.0 / options_.control_rate_hz;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt_s));
  auto next = Clock::now();
  std::string last_error;
  long repeated_errors = 0;
  while (!stopping_) {
    next += period;
    std::this_thread::sleep_until(next);
    const auto now = Clock::now();
    if (now - next > 10 * period) next = now;  // fell far behind (debugger, overload): resync
    try {
      tick(dt_s, now);
      // Stamped with the tick's due time, not when it ran: the joints advanced by exactly one
      // period per tick, so a late tick (a loaded machine) must not make the encoders'
      // derivative over the stamps jump, as a real board stamps its encoder reading.
      const double late_s = std::chrono::duration<double>(Clock::now() - next).count();
      if (!streams_paused_) publish(wall_time_s() - std::max(0.0, late_s));
    } catch (const std::exception& e) {
      // Said once, not 100 times a second.
      if (e.what() != last_error) {
        last_error = e.what();
        std::fprintf(stderr, "vorbench serve: control step failed: %s\n", e.what());
      } else if (++repeated_errors % 1000 == 0) {
        std::fprintf(stderr, "vorbench serve: ... %ld times\n", repeated_errors);
      }
    }
  }
}

void HeadEmulator::tick(double dt_s, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mutex_);
  while (!pending_.empty() && pending_.front().due <= now) {
    pending_.front().apply();
    pending_.pop_front();
  }
  const auto timeout = std::chrono::duration<double, std::milli>(options_.velocity_timeout_ms);
  std::array<double, kHeadAxes> demand{};
  for (int j = 0; j < kHeadAxes; ++j) {
    const bool eye = j >= kEyesTilt;
    const double vmax = eye ? options_.eye_velocity_max_deg_s : options_.neck_velocity_max_deg_s;
    double v = 0.0;
    if (modes_[j] == kModeVelocity) {
      v = now - velocity_command_time_[j] <= timeout ? velocity_command_deg_s_[j] : 0.0;
    } else if ((modes_[j] == kModePosition || modes_[j] == kModePositionDirect) && dt_s > 0) {
      const double speed =
          modes_[j] == kModePosition ? std::min(reference_speed_deg_s_[j], vmax) : vmax;
      v = std::clamp((target_deg_[j] - position_deg_[j]) / dt_s, -speed, speed);
    }
    demand[j] = std::clamp(v, -vmax, vmax);
    if (options_.neck_frozen && j <= kNeckYaw) demand[j] = 0.0;
  }
  const std::array<double, kHeadAxes> previous_velocity = velocity_deg_s_;
  for (int j : {kNeckPitch, kNeckRoll, kNeckYaw, kEyesVergence}) {
    const double next = std::clamp(position_deg_[j] + demand[j] * dt_s, kHeadJointLimits[j].min_deg,
                                   kHeadJointLimits[j].max_deg);
    velocity_deg_s_[j] = dt_s > 0 ? (next - position_deg_[j]) / dt_s : 0.0;
    position_deg_[j] = next;
  }
  vorbench::EyeVelocityCommand eyes;
  eyes.tilt_deg_s = demand[kEyesTilt];
  eyes.version_deg_s = demand[kEyesVersion];
  const HeadState s = backend_.step(eyes, dt_s);
  backend_time_s_ = s.t_s;
  position_deg_[kEyesTilt] = s.eyes_deg[0];
  position_deg_[kEyesVersion] = s.eyes_deg[1];
  velocity_deg_s_[kEyesTilt] = s.eyes_vel_deg_s[0];
  velocity_deg_s_[kEyesVersion] = s.eyes_vel_deg_s[1];
  for (int j = 0; j < kHeadAxes; ++j) {
    acceleration_deg_s2_[j] = dt_s > 0 ? (velocity_deg_s_[j] - previous_velocity[j]) / dt_s : 0;
  }
}

void HeadEmulator::publish(double time_s) {
  std::string state, state_ext, imu;
  Envelope envelope;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    envelope.sequence = stamp_sequence_ = static_cast<std::int32_t>(state_sequence_.load());
    envelope.time_s = stamp_time_s_ = time_s;
    std::vector<double> q(kHeadAxes), v(kHeadAxes), a(kHeadAxes), zeros(kHeadAxes, 0.0);
    for (int j = 0; j < kHeadAxes; ++j) {
      q[j] = quantised(position_deg_[j]);
      v[j] = velocity_deg_s_[j];
      a[j] = acceleration_deg_s2_[j];
    }
    state = encode_bottle(Value::of_doubles(q).list);
    // Control and interaction modes go as plain integers (the vocab's value), as YARP's
    // jointData carries them.
    List modes, interaction;
    for (std::int32_t m : modes_) {
      modes.push_back(Value::int32(m));
      interaction.push_back(Value::int32(vocab("stif")));
    }
    if (options_.fake_state_ext) {
      // As fakeMotionControl: velocities and accelerations 0.0, marked valid.
      std::fill(v.begin(), v.end(), 0.0);
      std::fill(a.begin(), a.end(), 0.0);
    }
    // jointData: joint pos/vel/acc, motor pos/vel/acc, torque, pwm, current, control and
    // interaction modes, each followed by its validity.
    const Value valid = Value::vocab("ok");
    const Value invalid = Value::vocab("fail");
    state_ext =
        encode_bottle({Value::of_doubles(q),        valid,   Value::of_doubles(v),     valid,
                       Value::of_doubles(a),        valid,   Value::of_doubles(q),     valid,
                       Value::of_doubles(v),        valid,   Value::of_doubles(a),     valid,
                       Value::of_doubles(zeros),    invalid, Value::of_doubles(zeros), invalid,
                       Value::of_doubles(zeros),    invalid, Value::of_list(modes),    valid,
                       Value::of_list(interaction), valid});
    auto sensor = [&](double x, double y, double z) {
      return Value::of_list({Value::of_list(
          {Value::of_list({Value::float64(x), Value::float64(y), Value::float64(z)}),
           Value::float64(time_s)})});
    };
    // The gyro in the head IMU's frame (robot/icub_head.h): gyro[axis for joint j] = sign * rate j.
    auto gyro_sensor = [&]() {
      std::array<double, 3> gyro{};
      const int joint[3] = {kNeckPitch, kNeckRoll, kNeckYaw};
      for (int j = 0; j < 3; ++j) {
        gyro[kGyroAxisForJoint[j]] = kGyroSignForJoint[j] * velocity_deg_s_[joint[j]];
      }
      if (options_.fake_gyro) gyro.fill(static_cast<double>(state_sequence_.load() % 1000));
      return sensor(gyro[0], gyro[1], gyro[2]);
    };
    List measures = {
        gyro_sensor(), sensor(0.0, 0.0, 9.81), Value::of_list({}),
        sensor(position_deg_[kNeckRoll], position_deg_[kNeckPitch], position_deg_[kNeckYaw])};
    while (measures.size() < 12) measures.push_back(Value::of_list({}));
    imu = encode_bottle(measures);
  }
  ++state_sequence_;
  state_port_->publish(std::move(state), envelope);
  state_ext_port_->publish(std::move(state_ext), envelope);
  imu_port_->publish(std::move(imu), envelope);
  publish_cameras(time_s);
}

void HeadEmulator::publish_cameras(double time_s) {
  if (!has_cameras_) return;
  if (last_camera_time_s_ >= 0 && time_s - last_camera_time_s_ < 1.0 / options_.camera_rate_hz) {
    return;
  }
  if (cam_left_port_->reader_count() == 0 && cam_right_port_->reader_count() == 0) return;
  last_camera_time_s_ = time_s;
  const Envelope envelope{static_cast<std::int32_t>(state_sequence_.load()), time_s};
  for (auto [camera, port] : {std::pair{Camera::kLeftEye, cam_left_port_},
                              std::pair{Camera::kRightEye, cam_right_port_}}) {
    if (port->reader_count() == 0) continue;
    CameraFrame frame;
    bool captured;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      captured = backend_.capture(camera, &frame);
    }
    if (!captured || frame.rgb.size() != static_cast<std::size_t>(frame.width) * frame.height * 3) {
      continue;
    }
    port->publish(encode_rgb_image(frame.width, frame.height, frame.rgb.data()), envelope);
  }
}

}  // namespace vorbench::robot
