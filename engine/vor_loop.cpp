#include "engine/vor_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>

#include "common/number_format.h"
#include "common/param_registry.h"
#include "engine/membrane.h"

namespace vorbench {

void LoopParams::validate() const {
  check_registered_ranges(*this);
  // Eq. (31): the technological delay is part of the sensorimotor delay.
  require_above("loop.sensorimotor_delay_ms", sensorimotor_delay_ms, "loop.technological_delay_ms",
                technological_delay_ms);
  plant.validate("plant.");
}

void LoopParams::register_params(ParamRegistry& r) {
  r.add("loop.step_ms", &step_ms,
        {0.1, 100, "ms", "paper §II.G", "control loop period (the GC state step)"});
  r.add("loop.sensorimotor_delay_ms", &sensorimotor_delay_ms,
        {0.1, 1000, "ms", "paper §II.G, eq. (29)-(31)", "age of the retinal slip the IO receives"});
  r.add("loop.technological_delay_ms", &technological_delay_ms,
        {0, 1000, "ms", "paper §II.G", "robot <-> network transport delay"});
  r.add("loop.mf_lead_ms", &mf_lead_ms,
        {-500, 500, "ms", "calibration, engine/calibration.h",
         "lead of the MF head-velocity pattern over the network's time (0: in phase)"});
  plant.register_params(r, "plant.");
}

void ExperimentConfig::validate() const {
  network.validate();
  loop.validate();
  supervisor.validate("supervisor.");
  const double per = loop.step_ms / network.dt_ms;
  require_param(std::fabs(per - std::round(per)) < 1e-9, "loop.step_ms", loop.step_ms,
                ("must be a whole number of network.dt_ms steps (" + format_number(network.dt_ms) +
                 " ms). Fix: change loop.step_ms or network.dt_ms")
                    .c_str());
  const double gap_ms = loop.sensorimotor_delay_ms - loop.technological_delay_ms;
  require_param(std::fabs(supervisor.rtgap_ms - gap_ms) < 1e-9 || supervisor.rtgap_ms < gap_ms,
                "supervisor.rtgap_ms", supervisor.rtgap_ms,
                ("must not exceed loop.sensorimotor_delay_ms - loop.technological_delay_ms (" +
                 format_number(gap_ms) + " ms, eq. 31). Fix: lower supervisor.rtgap_ms")
                    .c_str());
}

void ExperimentConfig::register_params(ParamRegistry& r) {
  network.register_params(r);
  loop.register_params(r);
  supervisor.register_params(r, "supervisor.");
}

void TrialTrace::clear() {
  for (auto* v : {&t_s, &head_vel_deg_s, &eye_vel_deg_s, &error_deg_s, &output_deg_s, &io_ag_input,
                  &io_ant_input})
    v->clear();
}

double Harmonic::amplitude() const { return std::hypot(re, im); }
double Harmonic::phase_rad() const { return std::atan2(im, re); }

Harmonic fit_harmonic(const std::vector<double>& t, const std::vector<double>& y, double f) {
  // Least squares of y = m + a cos(wt) + b sin(wt) over the samples (exact for whole periods,
  // robust for partial ones).
  const double w = 2.0 * std::numbers::pi * f;
  double s[3][3] = {}, r[3] = {};
  for (size_t k = 0; k < t.size(); ++k) {
    const double basis[3] = {1.0, std::cos(w * t[k]), std::sin(w * t[k])};
    for (int i = 0; i < 3; ++i) {
      r[i] += basis[i] * y[k];
      for (int j = 0; j < 3; ++j) s[i][j] += basis[i] * basis[j];
    }
  }
  // Solve the 3x3 normal equations (Cramer's rule).
  auto det3 = [](double m[3][3]) {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  };
  const double d = det3(s);
  if (std::fabs(d) < 1e-300) return {};
  double coef[3];
  for (int c = 0; c < 3; ++c) {
    double m[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m[i][j] = j == c ? r[i] : s[i][j];
    coef[c] = det3(m) / d;
  }
  // a cos + b sin = Re((a - i b) e^{iwt}).
  return {coef[1], -coef[2]};
}

void vor_metrics(const TrialTrace& tr, double f, double* gain, double* phase_deg, double* mae) {
  const Harmonic h = fit_harmonic(tr.t_s, tr.head_vel_deg_s, f);
  const Harmonic e = fit_harmonic(tr.t_s, tr.eye_vel_deg_s, f);
  *gain = h.amplitude() > 0 ? e.amplitude() / h.amplitude() : 0.0;
  double ph = (e.phase_rad() - h.phase_rad()) * 180.0 / std::numbers::pi;
  ph = std::fmod(ph, 360.0);
  if (ph < 0) ph += 360.0;
  *phase_deg = ph;
  double sum = 0;
  for (double x : tr.error_deg_s) sum += std::fabs(x);
  *mae = tr.error_deg_s.empty() ? 0.0 : sum / static_cast<double>(tr.error_deg_s.size());
}

namespace {
double wall_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

VorLoop::VorLoop(const ExperimentConfig& config, const HeadMotion& motion, HeadBackend& backend,
                 std::uint64_t seed, bool realtime, int total_trials, LoopClock* clock)
    : config_((config.validate(), config)),
      motion_(motion),
      backend_(backend),
      network_(config.network, seed),
      plant_(config.loop.plant, config.loop.step_ms * 1e-3),
      realtime_(realtime),
      step_s_(config.loop.step_ms * 1e-3),
      total_trials_(total_trials),
      clock_(clock ? clock : &steady_clock_) {
  require_positive("frequency_hz", motion.frequency_hz);
  require_positive("peak_velocity_deg_s", motion.peak_velocity_deg_s);
  steps_per_trial_ = std::llround(1.0 / motion.frequency_hz / step_s_);
  delay_steps_ = std::llround(config.loop.sensorimotor_delay_ms / config.loop.step_ms);
  const Calibration& cal = config.network.calibration;
  error_full_scale_deg_s_ = std::max(cal.error_full_scale_fraction * motion.peak_velocity_deg_s,
                                     cal.error_full_scale_min_deg_s);
  decoder_alpha_ = cal.decoder_alpha_deg_s_per_spike(motion.peak_velocity_deg_s);
  backend_.start(motion_);
}

SpikeCounts& VorLoop::counts_for_trial(int trial) {
  if (static_cast<int>(counts_by_trial_.size()) <= trial) counts_by_trial_.resize(trial + 1);
  return counts_by_trial_[trial];
}

double VorLoop::delayed_slip(long long k) const {
  // slip_history_[j] is the slip at robot time (j + 1) * step; the IO at network step k gets the
  // slip at k * step - sensorimotor delay.
  const long long j = k - delay_steps_ - 1;
  if (j < 0 || slip_history_.empty()) return 0.0;
  return slip_history_[std::min<long long>(j, static_cast<long long>(slip_history_.size()) - 1)];
}

void VorLoop::network_step(long long k) {
  const double t_s = static_cast<double>(k) * step_s_;
  const double slip = delayed_slip(k);
  const double eps_ag = std::clamp(slip / error_full_scale_deg_s_, 0.0, 1.0);
  const double eps_ant = std::clamp(-slip / error_full_scale_deg_s_, 0.0, 1.0);
  network_.set_inputs(motion_.velocity_deg_s(t_s + config_.loop.mf_lead_ms * 1e-3), eps_ag,
                      eps_ant);
  const int trial = static_cast<int>(k / steps_per_trial_);
  const bool record = trial == 0 || trial == total_trials_ - 1;
  network_.set_recording(record);
  const SpikeCounts c = network_.advance_to(static_cast<double>(k + 1) * config_.loop.step_ms);
  SpikeCounts& acc = counts_for_trial(trial);
  acc.mf += c.mf;
  acc.gc += c.gc;
  for (int g = 0; g < 2; ++g) {
    acc.pc[g] += c.pc[g];
    acc.io[g] += c.io[g];
    acc.vn[g] += c.vn[g];
  }
  if (record) {
    auto& out = trial == 0 ? raster_first_ : raster_last_;
    const double t0_ms = static_cast<double>(trial * steps_per_trial_) * config_.loop.step_ms;
    for (SpikeEvent e : network_.raster()) {
      e.t_ms -= t0_ms;
      out.push_back(e);
    }
    network_.clear_raster();
  }
  // Eq. (1)-(2): alpha (sum of agonist VN spikes - sum of antagonist VN spikes) per step, then
  // the VOR plant; the agonist group drives the eyes against positive head velocity.
  const double output = plant_.step(decoder_alpha_ * (c.vn[0] - c.vn[1]));
  commands_.push_back({k, -output, -output, eps_ag, eps_ant});
}

void VorLoop::robot_step(long long k, TrialTrace* trace) {
  // The command computed for this step, if the network has got there (else the last one: the
  // network is late and the RT bound is broken).
  while (!commands_.empty() && commands_.front().step < k) commands_.pop_front();
  Command cmd{k, last_eye_deg_s_, last_eye_deg_s_, 0, 0};
  if (!commands_.empty() && commands_.front().step == k) {
    cmd = commands_.front();
    commands_.pop_front();
  }
  last_eye_deg_s_ = cmd.eye_deg_s;
  EyeVelocityCommand eye;
  if (motion_.plane == Plane::kHorizontal)
    eye.version_deg_s = cmd.eye_deg_s;
  else
    eye.tilt_deg_s = cmd.eye_deg_s;
  const HeadState s = backend_.step(eye, step_s_);
  const double head = s.head_velocity_deg_s(motion_.plane);
  const double eye_v = s.eye_velocity_deg_s(motion_.plane);
  const double encoder_slip = head + eye_v;
  const double slip = slip_hook
                          ? slip_hook(k, static_cast<int>(k / steps_per_trial_), s, encoder_slip)
                          : encoder_slip;
  slip_history_.push_back(slip);
  if (trace) {
    const double t_trial = static_cast<double>(k % steps_per_trial_) * step_s_;
    trace->t_s.push_back(t_trial);
    trace->head_vel_deg_s.push_back(head);
    trace->eye_vel_deg_s.push_back(eye_v);
    trace->error_deg_s.push_back(encoder_slip);
    trace->output_deg_s.push_back(cmd.output_deg_s);
    trace->io_ag_input.push_back(cmd.eps_ag);
    trace->io_ant_input.push_back(cmd.eps_ant);
  }
}

void VorLoop::run_realtime(long long end, TrialTrace* tr) {
  const SupervisorParams& sp = config_.supervisor;
  double last_wall = clock_->now_s();
  if (wall_start_s_ < 0) wall_start_s_ = last_wall - static_cast<double>(robot_step_) * step_s_;
  int last_level = 1;
  double last_sample_wall = last_wall;
  long long last_sample_step = net_step_;
  const long long max_lead_steps = std::llround(sp.rtgap_ms / config_.loop.step_ms) + 1;
  while (robot_step_ < end) {
    const double now = clock_->now_s();
    const double rt_s = now - wall_start_s_;
    supervisor_log_.seconds_at_level[last_level] += now - last_wall;
    last_wall = now;
    // Outer loop: every robot step that is due.
    while (robot_step_ < end && static_cast<double>(robot_step_ + 1) * step_s_ <= rt_s) {
      robot_step(robot_step_, tr);
      ++robot_step_;
    }
    const double gap_ms = (static_cast<double>(net_step_) * step_s_ - rt_s) * 1e3;
    int level = sp.enabled ? contingency_level(sp, gap_ms) : 1;
    // Halt also when one more step would carry ST_net past RT + rtgap (eq. 31).
    if (sp.enabled && gap_ms + config_.loop.step_ms > sp.rtgap_ms) level = 0;
    // Without the supervisor the network still cannot compute past the data it has.
    if (!sp.enabled && net_step_ >= robot_step_ + delay_steps_) level = 0;
    if (now - last_sample_wall >= 0.01) {
      const double speed =
          static_cast<double>(net_step_ - last_sample_step) * step_s_ / (now - last_sample_wall);
      supervisor_log_.samples.push_back({now - wall_start_s_, gap_ms, level, speed});
      last_sample_wall = now;
      last_sample_step = net_step_;
    }
    last_level = level;
    if (level == 0 || net_step_ >= end + max_lead_steps) {
      clock_->sleep_until_s(clock_->now_s() + 200e-6);
      continue;
    }
    if (sp.enabled) apply_contingency_level(level, &network_.switches);
    // The step is on time when it starts no later than RT and ends within RT + rtgap.
    ++supervisor_log_.steps;
    if (gap_ms >= 0 && gap_ms + config_.loop.step_ms <= sp.rtgap_ms)
      ++supervisor_log_.steps_within_bounds;
    network_step(net_step_);
    clock_->network_step_done(net_step_, network_.switches);
    ++net_step_;
  }
}

TrialSummary VorLoop::run_trial(TrialTrace* trace) {
  TrialTrace local;
  TrialTrace* tr = trace ? trace : &local;
  tr->clear();
  const int trial = trials_done_;
  const long long begin = static_cast<long long>(trial) * steps_per_trial_;
  const long long end = begin + steps_per_trial_;
  const double wall0 = realtime_ ? clock_->now_s() : wall_now_s();
  if (!realtime_) {
    network_.switches = NetworkSwitches{};
    for (long long k = begin; k < end; ++k) {
      network_step(k);
      robot_step(k, tr);
    }
    net_step_ = robot_step_ = end;
  } else {
    run_realtime(end, tr);
  }
  ++trials_done_;

  TrialSummary s;
  s.trial = trial + 1;
  vor_metrics(*tr, motion_.frequency_hz, &s.gain, &s.phase_deg, &s.mae_deg_s);
  const SpikeCounts& c = counts_for_trial(trial);
  const double seconds = static_cast<double>(steps_per_trial_) * step_s_;
  const double cells = 2.0 * network_.params().cells_per_group;
  s.cf_rate_hz = (c.io[0] + c.io[1]) / cells / seconds;
  s.pc_rate_hz = (c.pc[0] + c.pc[1]) / cells / seconds;
  s.vn_rate_hz = (c.vn[0] + c.vn[1]) / cells / seconds;
  s.mf_rate_hz = c.mf / static_cast<double>(network_.params().mf.fibres) / seconds;
  s.mean_pfpc_nS = network_.pfpc().mean_weight();
  s.mean_mfvn_nS = network_.mfvn().mean_weight();
  s.wall_s = (realtime_ ? clock_->now_s() : wall_now_s()) - wall0;
  return s;
}

std::vector<StateSection> VorLoop::state_sections(bool with_backend) {
  std::vector<StateSection> sections;
  StateFields* f = add_section(&sections, "loop");
  f->value("net_step", &net_step_);
  f->value("robot_step", &robot_step_);
  f->value("trials_done", &trials_done_);
  f->value("last_eye_deg_s", &last_eye_deg_s_);
  f->sequence("commands", &commands_);
  f->sequence("counts_by_trial", &counts_by_trial_);
  // The slip the IO will still read: the last second (the longest registered
  // loop.sensorimotor_delay_ms) of it, after its total length; older entries load as zero.
  f->add(
      "slip_history",
      [this] {
        const std::size_t keep =
            static_cast<std::size_t>(std::ceil(1000.0 / config_.loop.step_ms)) + 2;
        const std::size_t n = slip_history_.size(), from = n > keep ? n - keep : 0;
        const std::uint64_t total = n;
        std::string b(reinterpret_cast<const char*>(&total), sizeof total);
        b.append(reinterpret_cast<const char*>(slip_history_.data() + from),
                 (n - from) * sizeof(double));
        return b;
      },
      [this](std::string_view b) {
        std::uint64_t total = 0;
        if (b.size() < sizeof total || (b.size() - sizeof total) % sizeof(double) != 0)
          throw std::runtime_error(std::to_string(b.size()) + " bytes, not a length and doubles");
        std::memcpy(&total, b.data(), sizeof total);
        const std::size_t tail = (b.size() - sizeof total) / sizeof(double);
        if (tail > total) throw std::runtime_error("more slips than its length");
        slip_history_.assign(total, 0.0);
        if (tail > 0)
          std::memcpy(slip_history_.data() + (total - tail), b.data() + sizeof total,
                      tail * sizeof(double));
      });
  plant_.state_fields(add_section(&sections, "plant"));
  network_.state_sections(&sections);
  if (with_backend) {
    backend_.state_fields(add_section(&sections, "backend"));
    if (sections.back().fields.fields().empty()) sections.pop_back();  // a backend without state
  }
  return sections;
}

void VorLoop::save_state(const std::string& path, const StateNotes& notes) {
  StateHeader header;
  header.structure = structural_parameters(config_);
  header.notes = {{"trials_done", std::to_string(trials_done_)},
                  {"backend", backend_.name()},
                  {"plane", plane_name(motion_.plane)},
                  {"peak_velocity_deg_s", format_number(motion_.peak_velocity_deg_s)},
                  {"frequency_hz", format_number(motion_.frequency_hz)}};
  header.notes.insert(header.notes.end(), notes.begin(), notes.end());
  write_state_file(path, header, state_sections(true));
}

void VorLoop::load_state(const std::string& path) { load_state(path, read_state_file(path)); }

void VorLoop::load_state(const std::string& path, const StateFile& file) {
  if (trials_done_ != 0 || net_step_ != 0 || robot_step_ != 0)
    throw std::logic_error("VorLoop::load_state after the first trial");
  check_structure(path, file.header, structural_parameters(config_));
  const bool same_backend =
      file.header.note("backend") == backend_.name() && file.sections.count("backend");
  restore_sections(path, file, state_sections(same_backend));
  if (trials_done_ < 0 || net_step_ < 0 || robot_step_ < 0)
    throw StateFileError(path, "holds negative counters. Fix: save the state again");
}

}  // namespace vorbench
