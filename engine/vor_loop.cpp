#include "engine/vor_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <type_traits>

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
  sensed.validate("loop.sensed.");
  quick_phase.validate("loop.quick_phase.");
}

void LoopParams::register_params(ParamRegistry& r) {
  r.add("loop.step_ms", &step_ms,
        {0.1, 100, "ms", "paper §II.G", "control loop period (the GC state step)"});
  r.add("loop.sensorimotor_delay_ms", &sensorimotor_delay_ms,
        {0.1, 1000, "ms", "paper §II.G, eq. (29)-(31)", "age of the retinal slip the IO receives"});
  r.add("loop.technological_delay_ms", &technological_delay_ms,
        {0, 1000, "ms", "paper §II.G", "robot <-> network transport delay"});
  r.add("loop.paper_inputs", &paper_inputs, "paper §II.B; stimulus knowledge, off by default",
        "the paper's inputs: MF from the scenario's analytic motion mf_lead_ms ahead, the granular "
        "clock with the motion's period, decoder and error scaled from the scenario's peak");
  r.add("loop.mf_lead_ms", &mf_lead_ms,
        {-500, 500, "ms", "calibration, engine/calibration.h",
         "paper inputs: lead of the MF head-velocity pattern over the network's time"});
  r.add("loop.afferent_lead_ms", &afferent_lead_ms,
        {0, 500, "ms", "calibration, engine/calibration.h",
         "sensed inputs: the MF signal is v + this x dv/dt of the sensed head velocity"});
  r.add("loop.visual_gain", &visual_gain,
        {-3, 4, "", "VOR adaptation paradigms (e.g. x2 / x0.5 spectacles)",
         "the VOR gain the visual world demands: the surround moves at (1 - this) x head "
         "velocity (1: stationary world, 2: x2 magnifying, 0.5: minifying, 0: moves with the "
         "head)"});
  r.add("loop.dark", &dark, "VOR adaptation paradigms",
        "no visual input: the olive receives no retinal slip (trace and MAE keep the slip the "
        "world would give)");
  r.add("loop.match_slip_latency", &match_slip_latency, "choice, docs/results.md",
        "the slip sensor's own latency (the optical flow's: one camera frame) is taken off the "
        "teaching delay, so the IO receives the slip sensorimotor_delay_ms old");
  sensed.register_params(r, "loop.sensed.");
  quick_phase.register_params(r, "loop.quick_phase.");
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

NetworkParams ExperimentConfig::effective_network() const {
  NetworkParams n = network;
  // The paper's variant keeps the paper's rule: eq. (20)'s LTP, not the balanced one.
  if (loop.paper_inputs) n.pfpc.ltp_cf_window_s = 0.0;
  return n;
}

void ExperimentConfig::register_params(ParamRegistry& r) {
  network.register_params(r);
  loop.register_params(r);
  supervisor.register_params(r, "supervisor.");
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
      network_(config_.effective_network(), seed),
      plant_(config.loop.plant, config.loop.step_ms * 1e-3),
      realtime_(realtime),
      step_s_(config.loop.step_ms * 1e-3),
      total_trials_(total_trials),
      clock_(clock ? clock : &steady_clock_),
      sensed_(config.loop.sensed, config.loop.step_ms * 1e-3) {
  require_positive("trial_s", motion.trial_s());
  require_positive("peak_velocity_deg_s", motion.peak_abs_velocity_deg_s());
  steps_per_trial_ = std::llround(motion.trial_s() / step_s_);
  delay_steps_ = std::llround(config.loop.sensorimotor_delay_ms / config.loop.step_ms);
  mf_delay_steps_ = std::llround(config.loop.technological_delay_ms / config.loop.step_ms);
  const Calibration& cal = config.network.calibration;
  const double peak = config.loop.paper_inputs ? motion.peak_abs_velocity_deg_s() : 0.0;
  error_full_scale_deg_s_ = cal.error_full_scale_deg_s(peak);
  decoder_alpha_ = cal.decoder_alpha_deg_s_per_spike(peak);
  if (config.loop.paper_inputs) {
    // The paper's clock runs with the stimulus' period: a motion that does not repeat has none.
    period_s_ = motion.period_s();
    if (period_s_ <= 0)
      throw std::invalid_argument(
          "loop.paper_inputs = true needs a periodic head motion (the paper's granular clock "
          "repeats with the stimulus' period), and " +
          motion.describe() +
          " does not repeat. Fix: set loop.paper_inputs=false (the sensed inputs serve any "
          "motion)");
    const GcParams& gc = config.network.gc;
    native_clock_ = std::fabs(period_s_ - gc.trial_ms() * 1e-3) < 1e-9;
  }
  // The surround is the environment: where the backend can move it (sim's textured target), the
  // cameras see the paradigm's world; the loop's encoder slip subtracts it either way.
  surround_moves_ = backend_.set_surround_velocity_ratio(1.0 - config.loop.visual_gain);
  backend_.start(motion_);
}

void VorLoop::set_slip_latency_ms(double latency_ms) {
  if (!(latency_ms >= 0.0) || !std::isfinite(latency_ms))
    throw std::invalid_argument("the slip sensor's latency must be >= 0 ms, not " +
                                format_number(latency_ms));
  if (ran_trial_) throw std::logic_error("set_slip_latency_ms: call it before the first trial");
  slip_latency_ms_ = latency_ms;
  if (!config_.loop.match_slip_latency) return;
  const double delay_ms = config_.loop.sensorimotor_delay_ms - latency_ms;
  if (delay_ms < config_.loop.step_ms)
    throw std::invalid_argument(
        "the slip sensor's latency (" + format_number(latency_ms) +
        " ms) leaves less than one loop step of loop.sensorimotor_delay_ms (" +
        format_number(config_.loop.sensorimotor_delay_ms) +
        " ms): the IO would need the slip before it is measured. Fix: raise "
        "loop.sensorimotor_delay_ms, a faster camera, or loop.match_slip_latency=false");
  delay_steps_ = std::llround(delay_ms / config_.loop.step_ms);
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

void VorLoop::set_network_inputs(long long k, double slip, double* eps_ag, double* eps_ant) {
  const double t_s = static_cast<double>(k) * step_s_;
  double mf_deg_s = 0;
  if (config_.loop.paper_inputs) {
    mf_deg_s = motion_.velocity_deg_s(t_s + config_.loop.mf_lead_ms * 1e-3);
    if (!native_clock_) {
      // The paper's clock with the motion's period: the state is the phase within the period.
      const int states = config_.network.gc.states;
      const double phase = std::fmod(t_s, period_s_) / period_s_;
      network_.set_gc_state(std::min(states - 1, static_cast<int>(phase * states)));
    }
  } else {
    // What the gyro sensed a technological delay ago (at the start of the run the head is at
    // rest: nothing sensed yet).
    const long long j = k - 1 - mf_delay_steps_;
    SensedSample in;
    if (j >= 0 && !sensed_history_.empty())
      in = sensed_history_[std::min<long long>(j,
                                               static_cast<long long>(sensed_history_.size()) - 1)];
    mf_deg_s = in.mf_deg_s;
    network_.set_gc_state(in.gc_state, !(config_.loop.sensed.teach_once_per_visit && in.repeat));
    const Calibration& cal = config_.network.calibration;
    error_full_scale_deg_s_ = cal.error_full_scale_deg_s(in.peak_deg_s);
    decoder_alpha_ = cal.decoder_alpha_deg_s_per_spike(in.peak_deg_s);
  }
  *eps_ag = std::clamp(slip / error_full_scale_deg_s_, 0.0, 1.0);
  *eps_ant = std::clamp(-slip / error_full_scale_deg_s_, 0.0, 1.0);
  network_.set_inputs(mf_deg_s, *eps_ag, *eps_ant);
}

void VorLoop::network_step(long long k) {
  double eps_ag = 0, eps_ant = 0;
  set_network_inputs(k, delayed_slip(k), &eps_ag, &eps_ant);
  const int trial = trial_of_step(k);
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
    const double t0_ms =
        static_cast<double>(first_step_ + (trial - first_trial_) * steps_per_trial_) *
        config_.loop.step_ms;
    for (SpikeEvent e : network_.raster()) {
      e.t_ms -= t0_ms;
      out.push_back(e);
    }
    network_.clear_raster();
  }
  // Eq. (1)-(2): alpha (sum of agonist VN spikes - sum of antagonist VN spikes) per step, then
  // the VOR plant; the agonist group drives the eyes against positive head velocity. A network
  // of network.scale times the cells has that many times the spikes: alpha per cell of scale 1.
  const double output = plant_.step(decoder_alpha_ * (c.vn[0] - c.vn[1]) /
                                    static_cast<double>(network_.params().scale));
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
  // The slow phase is the reflex's command; a quick phase adds a reset toward the centre.
  const QuickPhaseParams& qp = config_.loop.quick_phase;
  const bool was_quick = quick_phase_.direction != 0;
  const double eye_cmd = quick_phase_command(qp, eye_deg_, cmd.eye_deg_s, &quick_phase_);
  const bool quick = quick_phase_.direction != 0;
  if (quick && !was_quick) ++quick_phases_in_trial_;
  // The mark covers the quick phase and the plant's settling after it (its 5 ms delay and
  // T2 = 50 ms lag on a real or simulated eye; 10 ms on the ideal one).
  if (quick) quick_phase_settle_ = 5;
  const bool marked = quick || quick_phase_settle_ > 0;
  step_marked_ = marked;
  if (!quick && quick_phase_settle_ > 0) --quick_phase_settle_;
  EyeVelocityCommand eye;
  if (motion_.plane == Plane::kHorizontal)
    eye.version_deg_s = eye_cmd;
  else
    eye.tilt_deg_s = eye_cmd;
  const HeadState s = backend_.step(eye, step_s_);
  eye_deg_ = s.eye_position_deg(motion_.plane);
  if (!config_.loop.paper_inputs) {
    // A gyro slower than the loop: only a step with a new sample is one (sensed_motion.h).
    if (s.gyro_sample_t_s < 0) {
      sensed_.update(s.gyro_velocity_deg_s(motion_.plane));
    } else if (s.gyro_sample_t_s != last_gyro_sample_t_s_) {
      const double interval_s = s.gyro_sample_t_s - last_gyro_sample_t_s_;
      // The first sample, or a stamp from another clock (the backend changed source): one step.
      sensed_.update(
          s.gyro_velocity_deg_s(motion_.plane),
          last_gyro_sample_t_s_ >= 0 && interval_s > 0 && interval_s < 0.5 ? interval_s : 0.0);
      last_gyro_sample_t_s_ = s.gyro_sample_t_s;
    } else {
      sensed_.hold();
    }
    const int states = config_.network.gc.states;
    const int state = sensed_.granular_state(states);
    const bool repeat = !sensed_history_.empty() && sensed_history_.back().gc_state == state;
    SensedSample sample;
    sample.mf_deg_s = sensed_.velocity_deg_s() +
                      config_.loop.afferent_lead_ms * 1e-3 * sensed_.acceleration_deg_s2();
    sample.gc_state = state;
    sample.peak_deg_s = sensed_.peak_velocity_estimate_deg_s();
    sample.repeat = repeat;
    sensed_history_.push_back(sample);
  }
  const double head = s.head_velocity_deg_s(motion_.plane);
  const double eye_v = s.eye_velocity_deg_s(motion_.plane);
  // Retinal slip = gaze velocity - surround velocity. The surround is the environment, driven by
  // the head's true motion (its neck encoders), not anything the controller knows: the network
  // still receives only the slip. A stationary world (visual_gain 1) leaves head + eye as it was.
  double encoder_slip = head + eye_v;
  if (config_.loop.visual_gain != 1.0) encoder_slip -= (1.0 - config_.loop.visual_gain) * head;
  const int trial = trial_of_step(k);
  double slip = slip_hook ? slip_hook(k, trial, s, encoder_slip) : encoder_slip;
  // Nothing seen (the dark, or a camera frame without usable flow), nothing taught.
  if (config_.loop.dark || !std::isfinite(slip)) slip = 0.0;
  // Saccadic suppression: the slip of a quick phase does not teach.
  slip_history_.push_back(marked ? 0.0 : slip);
  if (trace) {
    const double t_trial = static_cast<double>((k - first_step_) % steps_per_trial_) * step_s_;
    trace->t_s.push_back(t_trial);
    trace->head_vel_deg_s.push_back(head);
    trace->eye_vel_deg_s.push_back(eye_v);
    trace->error_deg_s.push_back(encoder_slip);
    trace->output_deg_s.push_back(cmd.output_deg_s);
    trace->io_ag_input.push_back(cmd.eps_ag);
    trace->io_ant_input.push_back(cmd.eps_ant);
    trace->eye_pos_deg.push_back(eye_deg_);
    trace->quick_phase.push_back(marked ? 1.0 : 0.0);
  }
}

SupervisorParams VorLoop::effective_supervisor() const {
  SupervisorParams sp = config_.supervisor;
  // Eq. 31 bounds the lead by what the network's inputs allow. The paper's MF input is the
  // stimulus itself, known ahead, so the network may lead by rtgap (85 ms). Sensed inputs are
  // the gyro's samples a technological delay old: the network cannot lead the robot by more than
  // that delay, and Table III's levels are fractions of that smaller bound (else a gap that can
  // never exceed 16 ms would keep the learning off for good: level 2 below 25.5 ms).
  if (!config_.loop.paper_inputs)
    sp.rtgap_ms =
        std::min(sp.rtgap_ms, static_cast<double>(mf_delay_steps_) * config_.loop.step_ms);
  return sp;
}

void VorLoop::run_realtime(long long end, TrialTrace* tr) {
  const SupervisorParams sp = effective_supervisor();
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
    // Sensed inputs: network step k reads the gyro sample of robot step k - 1 - delay.
    if (!config_.loop.paper_inputs && net_step_ > robot_step_ + mf_delay_steps_) level = 0;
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
  ran_trial_ = true;
  TrialTrace local;
  TrialTrace* tr = trace ? trace : &local;
  tr->clear();
  const int trial = trials_done_;
  const long long begin =
      first_step_ + static_cast<long long>(trial - first_trial_) * steps_per_trial_;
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
  // Desaccaded: the metrics of the slow phase.
  const TrialTrace slow = slow_phase(*tr);
  const VorMeasures m =
      measure_trial(slow.t_s.size() >= 2 ? slow : *tr, motion_.component_frequencies_hz());
  s.gain = m.gain;
  s.phase_deg = m.phase_deg;
  s.mae_deg_s = m.mae_deg_s;
  s.slip_ratio = m.slip_ratio;
  s.components = m.components;
  s.quick_phases = quick_phases_in_trial_;
  quick_phases_in_trial_ = 0;
  s.eye_limit_fraction = eye_limit_fraction(*tr, config_.loop.quick_phase.eye_limit_deg);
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

namespace {
// A history indexed from the run's start of which only the tail is still read: saved as its
// total length and the last `keep` entries; older entries load as default values.
template <class T>
void history_tail_field(StateFields* f, const char* name, std::vector<T>* history,
                        std::size_t keep) {
  static_assert(std::is_trivially_copyable_v<T>);
  f->add(
      name,
      [history, keep] {
        const std::size_t n = history->size(), from = n > keep ? n - keep : 0;
        const std::uint64_t total = n;
        std::string b(reinterpret_cast<const char*>(&total), sizeof total);
        b.append(reinterpret_cast<const char*>(history->data() + from), (n - from) * sizeof(T));
        return b;
      },
      [history](std::string_view b) {
        std::uint64_t total = 0;
        if (b.size() < sizeof total || (b.size() - sizeof total) % sizeof(T) != 0)
          throw std::runtime_error(std::to_string(b.size()) + " bytes, not a length and entries");
        std::memcpy(&total, b.data(), sizeof total);
        const std::size_t tail = (b.size() - sizeof total) / sizeof(T);
        if (tail > total) throw std::runtime_error("more entries than its length");
        history->assign(total, T{});
        if (tail > 0)
          std::memcpy(static_cast<void*>(history->data() + (total - tail)), b.data() + sizeof total,
                      tail * sizeof(T));
      });
}
}  // namespace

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
  // loop.sensorimotor_delay_ms) of it, after its total length; older entries load as zero. The
  // sensed inputs likewise (the network reads them a technological delay late, at most a second).
  const std::size_t keep = static_cast<std::size_t>(std::ceil(1000.0 / config_.loop.step_ms)) + 2;
  history_tail_field(f, "slip_history", &slip_history_, keep);
  history_tail_field(f, "sensed_history", &sensed_history_, keep);
  sensed_.state_fields(f);
  f->value("quick_phase_direction", &quick_phase_.direction);
  f->value("eye_deg", &eye_deg_);
  f->value("quick_phase_settle", &quick_phase_settle_);
  f->value("quick_phases_in_trial", &quick_phases_in_trial_);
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
                  {"motion", motion_.describe()}};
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
  // The saved run ended on a trial boundary of its own motion; this loop's trials (perhaps of
  // another period) start there.
  first_step_ = robot_step_;
  first_trial_ = trials_done_;
}

}  // namespace vorbench
