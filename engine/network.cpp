#include "engine/network.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "common/atomic_file.h"
#include "common/number_format.h"
#include "common/param_registry.h"
#include "engine/neuron_models.h"

namespace vorbench {

const char* population_name(Population p) {
  switch (p) {
    case Population::kMf:
      return "MF";
    case Population::kGc:
      return "GC";
    case Population::kPc:
      return "PC";
    case Population::kIo:
      return "IO";
    case Population::kVn:
      return "VN";
  }
  return "?";
}

namespace {
// Throws unless `step_ms` is a whole number of network.dt_ms steps (the event-driven inputs
// act at step boundaries).
void require_whole_steps(const char* key, double step_ms, double dt_ms) {
  const double per = step_ms / dt_ms;
  require_param(std::fabs(per - std::round(per)) < 1e-9, "network.dt_ms", dt_ms,
                ("must divide " + std::string(key) + " (" + format_number(step_ms) +
                 " ms) exactly. Fix: choose network.dt_ms = " + key + " / n")
                    .c_str());
}
}  // namespace

void NetworkParams::validate() const {
  check_registered_ranges(*this);
  require_whole_steps("network.gc.state_ms", gc.state_ms, dt_ms);
  require_whole_steps("network.teaching_step_ms", teaching_step_ms, dt_ms);
  // The IO gap junctions couple each group's cells in 5x5 squares (Table I).
  require_param(cells_per_group % 25 == 0, "network.cells_per_group", cells_per_group,
                "must be a positive multiple of 25 (5x5 IO squares). Fix: for example 50, 100 "
                "or 200");
  vn.validate("network.vn.");
  io.validate("network.io.");
  pc.validate("network.pc.");
  if (pc_full_model) pc_full.validate("network.pc_full.");
  mf.validate("network.mf.");
  gc.validate("network.gc.");
  pfpc.validate("plasticity.");
  mfvn.validate("plasticity.");
  calibration.validate("calibration.");
  auto within = [](const char* key, double w, const char* min_key, double min, const char* max_key,
                   double max) {
    require_param(w >= min && w <= max, key, w,
                  ("must lie within [" + std::string(min_key) + ", " + max_key + "] = [" +
                   format_number(min) + ", " + format_number(max) + "] nS. Fix: change " + key +
                   " or the bounds")
                      .c_str());
  };
  within("network.pfpc_w_initial_nS", pfpc_w_initial_nS, "plasticity.pfpc_w_min_nS", pfpc.w_min_nS,
         "plasticity.pfpc_w_max_nS", pfpc.w_max_nS);
  within("network.mfvn_w_initial_nS", mfvn_w_initial_nS, "plasticity.mfvn_w_min_nS", mfvn.w_min_nS,
         "plasticity.mfvn_w_max_nS", mfvn.w_max_nS);
}

void NetworkParams::register_params(ParamRegistry& r) {
  const char* kTable1 = "paper Table I";
  r.add("network.dt_ms", &dt_ms,
        {0.001, 2.0, "ms", "choice", "time-driven integration step of PC, IO and VN"});
  r.add("network.teaching_step_ms", &teaching_step_ms,
        {0.001, 1000, "ms", "choice", "the teaching input draws its spikes once per this step"});
  r.add("network.cells_per_group", &cells_per_group,
        {25, 100000, "", kTable1,
         "PC, IO and VN cells per group (agonist, antagonist); a multiple of 25"});
  r.add("network.scale", &scale,
        {1, 16, "", "choice",
         "network size factor: MF, GC (and GCs per state), PC, IO and VN x scale, PF-PC and "
         "MF-VN efficacy / scale"});
  r.add("network.threads", &threads,
        {1, 64, "", "choice",
         "threads of the network's steps (a persistent pool): weight rows, layers and LTD side by "
         "side; results bitwise those of 1"});
  r.add("network.pfpc_w_initial_nS", &pfpc_w_initial_nS,
        {0, 1000, "nS", kTable1, "initial PF-PC weight"});
  r.add("network.io_pc_w_nS", &io_pc_w_nS,
        {0, 1000, "nS", kTable1, "IO-PC (climbing fibre) weight"});
  r.add("network.mfvn_w_initial_nS", &mfvn_w_initial_nS,
        {0, 1000, "nS", kTable1, "initial MF-VN weight"});
  r.add("network.pc_vn_w_nS", &pc_vn_w_nS, {0, 1000, "nS", kTable1, "PC-VN weight"});
  r.add("network.io_vn_ampa_w_nS", &io_vn_ampa_w_nS, {0, 1000, "nS", kTable1, "IO-VN AMPA weight"});
  r.add("network.io_vn_nmda_w_nS", &io_vn_nmda_w_nS, {0, 1000, "nS", kTable1, "IO-VN NMDA weight"});
  r.add("network.gap_junction_w_nS", &gap_junction_w_nS,
        {0, 1000, "nS", kTable1, "IO-IO gap-junction weight"});
  r.add("network.pc_full_model", &pc_full_model, "paper eq. (12)-(18)",
        "use the full five-current PC model (eq. 12-17) instead of the reduced eq. (18)");
  r.add("plasticity.pfpc", &pfpc_plasticity, "paper eq. (19)-(21)", "PF-PC STDP on");
  r.add("plasticity.mfvn", &mfvn_plasticity, "paper eq. (22)-(24)", "MF-VN STDP on");
  vn.register_params(r, "network.vn.");
  io.register_params(r, "network.io.");
  pc.register_params(r, "network.pc.");
  pc_full.register_params(r, "network.pc_full.");
  mf.register_params(r, "network.mf.");
  gc.register_params(r, "network.gc.");
  pfpc.register_params(r, "plasticity.");
  mfvn.register_params(r, "plasticity.");
  calibration.register_params(r, "calibration.");
}

NetworkParams NetworkParams::scaled() const {
  NetworkParams p = *this;
  if (p.sizes_scaled) return p;
  p.sizes_scaled = true;
  p.cells_per_group *= scale;
  p.mf.fibres *= scale;
  p.gc.cells *= scale;
  p.gc.active_per_state *= scale;
  return p;
}

std::vector<GapJunction> io_gap_junctions(int cells, double w_nS) {
  std::vector<GapJunction> junctions;
  for (int square = 0; square < cells / 25; ++square) {
    const int base = 25 * square;
    for (int r = 0; r < 5; ++r) {
      for (int c = 0; c < 5; ++c) {
        const int cell = base + 5 * r + c;
        if (c < 4) junctions.push_back({cell, cell + 1, w_nS});
        if (r < 4) junctions.push_back({cell, cell + 5, w_nS});
      }
    }
  }
  return junctions;
}

Network::Network(const NetworkParams& params, std::uint64_t seed)
    : seed_(seed),
      params_((params.validate(), params.scaled())),
      gc_(params_.gc),
      mf_(params_.mf, Rng::stream(seed, 1)),
      teacher_(params_.cells_per_group, Rng::stream(seed, 2)),
      pc_(make_pc_layer(pc_model_name(params_), params_, 2 * params_.cells_per_group,
                        params_.dt_ms)),
      io_(params_.io, 2 * params_.cells_per_group, params_.dt_ms,
          io_gap_junctions(2 * params_.cells_per_group, params_.gap_junction_w_nS)),
      vn_(params_.vn, 2 * params_.cells_per_group, params_.dt_ms),
      pfpc_(params_.pfpc, params_.gc.cells, 2 * params_.cells_per_group, params_.pfpc_w_initial_nS),
      mfvn_(params_.mfvn, params_.mf.fibres, 2 * params_.cells_per_group,
            params_.mfvn_w_initial_nS),
      mfvn_gain_(1.0 / params_.scale) {
  teaching_every_ = std::llround(params_.teaching_step_ms / params_.dt_ms);
  if (pc_->conductances(SynapseKind::kAmpa) == nullptr)
    throw std::logic_error("the PC model " + pc_model_name(params_) + " has no AMPA synapses");
  draw_pf_gains();
  parts_ = params_.threads;
  if (params_.threads > 1) pool_ = std::make_unique<ThreadPool>(params_.threads);
}

void Network::draw_pf_gains() {
  Rng heterogeneity = Rng::stream(seed_, 3);
  const Calibration& cal = params_.calibration;
  pf_gain_per_pc_.resize(pc_->size());
  for (double& g : pf_gain_per_pc_)
    g = cal.pfpc_conductance_scale *
        (1.0 + cal.pc_pf_gain_spread * (2.0 * heterogeneity.uniform() - 1.0)) / params_.scale;
}

void Network::set_inputs(double h, double eps_ag, double eps_ant) {
  head_velocity_deg_s_ = h;
  eps_ag_ = eps_ag;
  eps_ant_ = eps_ant;
}

void Network::busy_wait_us(double us) const {
  if (us <= 0) return;
  const auto end =
      std::chrono::steady_clock::now() + std::chrono::nanoseconds(static_cast<long long>(us * 1e3));
  while (std::chrono::steady_clock::now() < end) {
  }
}

namespace {
using Clock = std::chrono::steady_clock;
// Weight updates of a step's deliveries from which they are spread over the threads.
constexpr double kSpreadUpdates = 2000;
// The tasks of step_layers_and_ltd before the LTD parts: the PC and IO layers, the MF-VN
// traces' decay and the VN layer.
constexpr int kLayerTasks = 4;
inline double elapsed_ns(Clock::time_point& mark) {
  const auto now = Clock::now();
  const double ns = std::chrono::duration<double, std::nano>(now - mark).count();
  mark = now;
  return ns;
}
}  // namespace

void Network::step() {
  const double t = time_ms();
  const double dt = params_.dt_ms;
  const int n_group = params_.cells_per_group;
  const bool learn = switches.learning;
  Clock::time_point mark;
  if (profile) mark = Clock::now();
  busy_wait_us(injected_load.always_us);

  // Event-driven inputs at t.
  gc_now_.clear();
  mf_now_.clear();
  teach_now_.clear();
  if (switches.generation) {
    if (gc_state_ < 0)
      gc_.spikes_at(t, &gc_now_);
    else
      gc_.spikes_of_state(t, gc_state_, &gc_now_);
    mf_.spikes(head_velocity_deg_s_, dt, &mf_now_);
    if (step_index_ % teaching_every_ == 0) teacher_.spikes(eps_ag_, eps_ant_, &teach_now_);
    busy_wait_us(injected_load.generation_us);
    if (recording_) {
      for (int j : gc_now_) raster_.push_back({t, Population::kGc, j});
      for (int j : mf_now_) raster_.push_back({t, Population::kMf, j});
    }
  }
  counts_.gc += static_cast<int>(gc_now_.size());
  counts_.mf += static_cast<int>(mf_now_.size());
  if (profile) times_.inputs_ns += elapsed_ns(mark);

  bool pfpc_ltd = false, mfvn_ltd = false;  // LTD rows due this step (CF, PC spikes)
  if (switches.propagation) {
    busy_wait_us(injected_load.propagation_us);
    // GC -> PC and MF -> VN, with the LTP of these spikes in the same pass over each PC's (VN's)
    // weight row when it is on (deliver_pf_rows, deliver_mf_rows): each weight is read for
    // transmission before its update, as before this spike's LTP. At x8 the PF-PC weights leave
    // the caches, and one pass instead of two halves their traffic. With threads, each part is a
    // range of PCs and one of VNs: every row and conductance is summed as by one thread.
    const bool learn_pfpc = learn && params_.pfpc_plasticity;
    const bool learn_mfvn = learn && params_.mfvn_plasticity;
    std::vector<double>& pc_g_ampa = *pc_->conductances(SynapseKind::kAmpa);
    const bool pf_learn = learn_pfpc && gc_plastic_;
    pfpc_.begin_pf_delivery(t, gc_now_, pf_learn);
    // The MF efficacy / network.scale: x * 1.0 is exact, so scale 1 adds the weights.
    if (!gc_now_.empty() || !mf_now_.empty()) {
      // Over the threads only when the rows' work outweighs waking them (a few microseconds):
      // a step of x1 delivers a few hundred (a GC state: 800), one of x2 a GC state to 3,200.
      const double updates = static_cast<double>(gc_now_.size()) * pfpc_.n_pc() +
                             static_cast<double>(mf_now_.size()) * mfvn_.n_vn();
      run_tasks(
          parts_,
          [&](int part) {
            int b0, b1;
            ThreadPool::split(pfpc_.n_pc(), parts_, part, &b0, &b1);
            pfpc_.deliver_pf_rows(gc_now_, pf_gain_per_pc_.data(), pc_g_ampa.data(), pf_learn, b0,
                                  b1);
            ThreadPool::split(mfvn_.n_vn(), parts_, part, &b0, &b1);
            mfvn_.deliver_mf_rows(mf_now_, mfvn_gain_, vn_.g_ampa_nS.data(), learn_mfvn, b0, b1);
          },
          updates >= kSpreadUpdates);
    }
    // Teaching input -> IO.
    for (int i : teach_now_) io_.g_ampa_nS[i] += params_.calibration.teaching_w_nS;
    // Climbing fibres: IO i -> PC i and VN i.
    for (int i : io_spikes_) {
      pc_g_ampa[i] += params_.io_pc_w_nS;
      vn_.g_ampa_nS[i] += params_.io_vn_ampa_w_nS;
      vn_.g_nmda_nS[i] += params_.io_vn_nmda_w_nS;
    }
    // PC i -| VN i.
    for (int i : pc_spikes_) vn_.g_gaba_nS[i] += params_.pc_vn_w_nS;
    if (profile) times_.propagation_ns += elapsed_ns(mark);

    // Plasticity sees the spikes as delivered (their LTP is done: the traces only). The LTD rows
    // of the CF and PC spikes run with the layers below (they touch only weights).
    if (learn) busy_wait_us(injected_load.learning_us);
    static const std::vector<int> kNoPlasticSpikes;
    if (!gc_now_.empty()) pfpc_.on_pf_spikes(t, gc_plastic_ ? gc_now_ : kNoPlasticSpikes, false);
    // The balanced LTP's CF rates count the CF spikes also while learning is held off.
    if (params_.pfpc_plasticity) pfpc_ltd = pfpc_.begin_cf_spikes(t, io_spikes_, learn_pfpc);
    if (profile) times_.pfpc_ns += elapsed_ns(mark);
    mfvn_.on_mf_spikes(mf_now_, false);
    mfvn_ltd = mfvn_.begin_pc_spikes(pc_spikes_, learn_mfvn);
    if (profile) times_.mfvn_ns += elapsed_ns(mark);
  }

  step_layers_and_ltd(t, pfpc_ltd, mfvn_ltd);
  if (profile) mark = Clock::now();

  for (int i : pc_spikes_) ++counts_.pc[i >= n_group];
  for (int i : io_spikes_) ++counts_.io[i >= n_group];
  for (int i : vn_spikes_) ++counts_.vn[i >= n_group];
  if (recording_ && switches.generation) {
    for (size_t k = 0; k < pc_spikes_.size(); ++k)
      raster_.push_back({pc_times_[k], Population::kPc, pc_spikes_[k]});
    for (size_t k = 0; k < io_spikes_.size(); ++k)
      raster_.push_back({io_times_[k], Population::kIo, io_spikes_[k]});
    for (size_t k = 0; k < vn_spikes_.size(); ++k)
      raster_.push_back({vn_times_[k], Population::kVn, vn_spikes_[k]});
  }
  ++step_index_;
}

void Network::step_layers_and_ltd(double t, bool pfpc_ltd, bool mfvn_ltd) {
  // Time-driven layers, t -> t + dt, and the LTD rows: tasks 0-3 the PC layer, the IO layer,
  // the MF-VN traces' decay and the VN layer, then one task per part of the weight rows. Each
  // writes only its own layer's state and spikes, or its own rows, so the order in which threads
  // take them is immaterial. The LTD rows read the spikes delivered this step while the layers
  // write the next ones. The pool gives thread j the tasks j, j + threads, ... first (as in the
  // deliveries above, part j of the rows): with two threads, the caller the PC layer, the decay
  // and the LTD's first part (its own delivery rows, still in its caches), the worker the IO
  // and VN layers and the second part, about the same time each at x8.
  pc_delivered_.swap(pc_spikes_);
  io_delivered_.swap(io_spikes_);
  pc_spikes_.clear();
  pc_times_.clear();
  io_spikes_.clear();
  io_times_.clear();
  vn_spikes_.clear();
  vn_times_.clear();
  const int ltd_tasks = pfpc_ltd || mfvn_ltd ? parts_ : 0;
  const int tasks = kLayerTasks + ltd_tasks;
  // Profiling: each task's own time (with threads they overlap, so the parts add up to more
  // than the wall time); the LTD tasks' PF-PC and MF-VN parts apart.
  if (profile) task_ns_.assign(kLayerTasks + 2 * ltd_tasks, 0.0);
  run_tasks(tasks, [&](int k) {
    Clock::time_point mark;
    if (profile) mark = Clock::now();
    if (k == 0) {
      pc_->step(t, &pc_spikes_, &pc_times_);
    } else if (k == 1) {
      io_.step(t, &io_spikes_, &io_times_);
    } else if (k == 2) {
      // The MF-VN traces to t + dt. Nothing else in this section reads them (the LTD rows use
      // the MF traces taken in begin_pc_spikes; the PC traces are read by the next step's LTP),
      // and after the section the other threads would wait for it: at x8 its 57 KB come from
      // the shared cache (4 % of a step on one thread).
      mfvn_.advance(params_.dt_ms);
    } else if (k == 3) {
      vn_.step(t, &vn_spikes_, &vn_times_);
    } else {
      // Part k mod threads: the pool gives task k to thread k mod threads first, and thread j
      // delivers part j of the MF-VN rows above (the LTD tasks k cover each part once).
      const int part = k % parts_;
      int b0, b1;
      if (pfpc_ltd) {
        // By PFs, in whole cache lines (8 weights) so that no two parts write one line.
        ThreadPool::split(pfpc_.n_pf() / 8, parts_, part, &b0, &b1);
        pfpc_.cf_ltd_columns(io_delivered_, 8 * b0, part + 1 == parts_ ? pfpc_.n_pf() : 8 * b1);
      }
      if (profile) task_ns_[k] += elapsed_ns(mark);
      if (mfvn_ltd) {
        ThreadPool::split(mfvn_.n_vn(), parts_, part, &b0, &b1);
        mfvn_.pc_ltd_rows(pc_delivered_, b0, b1);
      }
      if (profile) task_ns_[k + ltd_tasks] += elapsed_ns(mark);
      return;
    }
    if (profile) task_ns_[k] += elapsed_ns(mark);
  });
  if (profile) {
    times_.pc_ns += task_ns_[0];
    times_.io_ns += task_ns_[1];
    times_.mfvn_ns += task_ns_[2];
    times_.vn_ns += task_ns_[3];
    for (int part = 0; part < ltd_tasks; ++part) {
      times_.pfpc_ns += task_ns_[kLayerTasks + part];
      times_.mfvn_ns += task_ns_[kLayerTasks + ltd_tasks + part];
    }
  }
}

SpikeCounts Network::advance_to(double t_ms) {
  counts_ = SpikeCounts{};
  const long long target = std::llround(t_ms / params_.dt_ms);
  const FlushSubnormals flush;  // engine/float_env.h: silent sources' decays cost no more
  while (step_index_ < target) step();
  return counts_;
}

std::vector<float> Network::pfpc_weight_snapshot() const {
  const int n_pf = pfpc_.n_pf(), n_pc = pfpc_.n_pc();
  std::vector<float> pfpc(static_cast<size_t>(n_pf) * n_pc);
  for (int j = 0; j < n_pf; ++j)
    for (int i = 0; i < n_pc; ++i)
      pfpc[static_cast<size_t>(j) * n_pc + i] = static_cast<float>(pfpc_.weight(j, i));
  return pfpc;
}

std::vector<float> Network::mfvn_weight_snapshot() const {
  const std::vector<double> w = mfvn_.weights();
  return std::vector<float>(w.begin(), w.end());
}

void Network::write_weight_snapshots(const std::string& pfpc_path,
                                     const std::string& mfvn_path) const {
  write_npy_atomically(pfpc_path, pfpc_weight_snapshot().data(), pfpc_.n_pf(), pfpc_.n_pc());
  write_npy_atomically(mfvn_path, mfvn_weight_snapshot().data(), mfvn_.n_mf(), mfvn_.n_vn());
}

void Network::state_sections(std::vector<StateSection>* out) {
  StateFields* f = add_section(out, "network");
  f->value("seed", &seed_, [this] { draw_pf_gains(); });
  f->value("step_index", &step_index_);
  f->value("head_velocity_deg_s", &head_velocity_deg_s_);
  f->value("eps_agonist", &eps_ag_);
  f->value("eps_antagonist", &eps_ant_);
  f->value("gc_state", &gc_state_);
  f->value("gc_plastic", &gc_plastic_);
  // Spikes of the last step, delivered at the start of the next one.
  f->sequence("pc_spikes", &pc_spikes_);
  f->sequence("pc_spike_times_ms", &pc_times_);
  f->sequence("io_spikes", &io_spikes_);
  f->sequence("io_spike_times_ms", &io_times_);
  f->sequence("vn_spikes", &vn_spikes_);
  f->sequence("vn_spike_times_ms", &vn_times_);
  mf_.state_fields(add_section(out, "mf_encoder"));
  add_section(out, "teacher")->value("rng", &teacher_.rng);
  pc_->state_fields(add_section(out, "pc"));
  io_.state_fields(add_section(out, "io"));
  vn_.state_fields(add_section(out, "vn"));
  pfpc_.state_fields(add_section(out, "pfpc"));
  mfvn_.state_fields(add_section(out, "mfvn"));
}

}  // namespace vorbench
