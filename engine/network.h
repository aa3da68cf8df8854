// The cerebellar network of paper §II.B and Table I: 100 MF, 2000 GC, 200 PC, 200 IO, 200 VN.
//
//   GC -> PC   400,000 AMPA, plastic (eq. 19-21), initial 4 nS, [0, 10]
//   IO -> PC       200 AMPA 40 nS (climbing fibres, one per PC)
//   MF -> VN    20,000 AMPA, plastic (eq. 22-24), initial 0 nS, [0, 1]
//   PC -> VN       200 GABA 1.5 nS
//   IO -> VN       200 AMPA 1 nS + NMDA 7 nS
//   IO <-> IO      320 gap junctions 3 nS (5x5 squares, nearest neighbours)
//
// PC, IO and VN cells i < 100 form the agonist group, 100..199 the antagonist group; IO i, PC i
// and VN i form one microzone. Scheduling: the sparse input layers (GC state generator, MF
// encoder, teaching input) are event-driven; the dense layers (PC, IO, VN) are time-driven on a
// fixed step dt. A spike is delivered to its targets, and seen by plasticity, at the end of the
// step in which it occurs (a synaptic delay of at most one step).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/calibration.h"
#include "engine/float_env.h"
#include "engine/gc_state_generator.h"
#include "engine/io_teacher.h"
#include "engine/mf_encoder.h"
#include "engine/neuron_io.h"
#include "engine/neuron_layer.h"
#include "engine/neuron_pc_full.h"
#include "engine/neuron_pc_reduced.h"
#include "engine/neuron_vn.h"
#include "engine/state_fields.h"
#include "engine/stdp_mfvn.h"
#include "engine/stdp_pfpc.h"
#include "engine/thread_pool.h"

namespace vorbench {

class ParamRegistry;

struct NetworkParams {
  double dt_ms = 0.25;            // time-driven step of PC, IO and VN
  double teaching_step_ms = 2.0;  // the teaching input draws eta once per this step
  int cells_per_group = 100;      // agonist and antagonist groups of PC, IO and VN
  // Network size factor: multiplies MF, GC, the GCs active per state and the PC, IO and VN
  // groups, and divides the convergent efficacies (PF -> PC, MF -> VN) by itself, so that each
  // PC and VN receives the same input as at 1 (scaled()). 1 is the paper's network.
  int scale = 1;
  // Threads of one network's steps (the caller and threads - 1 workers of a persistent pool):
  // the PF-PC and MF-VN weight rows split into equal ranges of PCs and VNs, the PC, IO and VN
  // layers and the LTD rows run side by side. The results are bitwise those of one thread.
  int threads = 1;

  // Table I weights, nS.
  double pfpc_w_initial_nS = 4.0;
  double io_pc_w_nS = 40.0;
  double mfvn_w_initial_nS = 0.0;
  double pc_vn_w_nS = 1.5;
  double io_vn_ampa_w_nS = 1.0;
  double io_vn_nmda_w_nS = 7.0;
  double gap_junction_w_nS = 3.0;

  bool pfpc_plasticity = true;
  bool mfvn_plasticity = true;
  // PC model: the reduced eq. (18) (default) or the full five-current eq. (12)-(17).
  bool pc_full_model = false;

  VnParams vn;
  IoParams io;
  PcReducedParams pc;
  PcFullParams pc_full;
  MfParams mf;
  GcParams gc;
  PfPcRuleParams pfpc;
  MfVnRuleParams mfvn;
  Calibration calibration;

  void validate() const;
  void register_params(ParamRegistry& registry);  // keys "network.*", "plasticity.*", ...
  // The parameters of the network this describes: sizes multiplied by `scale`, scale left as it is
  // (the efficacies divide by it at delivery, Network). Idempotent: sizes are multiplied only
  // when `sizes_scaled` is false.
  NetworkParams scaled() const;
  bool sizes_scaled = false;  // set by scaled(): cells_per_group, mf, gc already at the scale
};

// The IO-IO gap junctions of Table I: each group of 100 cells as four 5x5 squares, each cell
// coupled to its horizontal and vertical neighbours (40 junctions per square, 320 in all).
std::vector<GapJunction> io_gap_junctions(int cells, double w_nS);

enum class Population { kMf = 0, kGc, kPc, kIo, kVn };
const char* population_name(Population p);

struct SpikeEvent {
  double t_ms;
  Population population;
  int neuron;
};

// Spike counts over one advance_to() interval.
struct SpikeCounts {
  int mf = 0, gc = 0;
  std::array<int, 2> pc{}, io{}, vn{};  // [agonist, antagonist]
};

// Switches the RT supervisor pulls (paper Table III).
struct NetworkSwitches {
  bool learning = true;     // level >= 2 turns off: both plasticity rules
  bool propagation = true;  // level >= 3 turns off: spike delivery between layers
  bool generation = true;   // level >= 4 turns off: input spike generation, recording
};

// Extra busy work per step charged to each component, for testing the supervisor (microseconds
// per network step; 0 in normal use).
struct InjectedLoad {
  double always_us = 0, learning_us = 0, propagation_us = 0, generation_us = 0;
};

// Wall time spent per component (nanoseconds), when profiling is on.
struct ComponentTimes {
  double inputs_ns = 0, propagation_ns = 0, pfpc_ns = 0, mfvn_ns = 0, pc_ns = 0, io_ns = 0,
         vn_ns = 0;
};

class Network {
 public:
  Network(const NetworkParams& params, std::uint64_t seed);

  // Inputs held until the next call: head velocity for the MF encoder, normalised errors for
  // the teaching input.
  void set_inputs(double head_velocity_deg_s, double eps_agonist, double eps_antagonist);
  // The granular state to replay (engine/gc_state_generator.h), held until the next call; -1
  // (the default) runs the paper's clock.
  // `plastic` false: the state's PF spikes drive the PCs but are not seen by PF-PC plasticity.
  void set_gc_state(int state, bool plastic = true) {
    gc_state_ = state;
    gc_plastic_ = plastic;
  }

  // Advances the network to t_ms (rounded to the step grid) and returns the spike counts.
  SpikeCounts advance_to(double t_ms);
  double time_ms() const { return step_index_ * params_.dt_ms; }

  NetworkSwitches switches;
  InjectedLoad injected_load;
  bool profile = false;
  const ComponentTimes& component_times() const { return times_; }

  // Rasters: every spike is appended to raster() while recording is on.
  void set_recording(bool on) { recording_ = on; }
  const std::vector<SpikeEvent>& raster() const { return raster_; }
  void clear_raster() { raster_.clear(); }

  // The parameters in effect: NetworkParams::scaled() of the constructor's (sizes at the scale).
  const NetworkParams& params() const { return params_; }
  const PfPcPlasticity& pfpc() const { return pfpc_; }
  const MfVnPlasticity& mfvn() const { return mfvn_; }
  PfPcPlasticity& pfpc_mutable() { return pfpc_; }
  MfVnPlasticity& mfvn_mutable() { return mfvn_; }
  const NeuronLayer& pc() const { return *pc_; }  // the model of engine/neuron_models.h
  const IoLayer& io() const { return io_; }
  const VnLayer& vn() const { return vn_; }
  IoLayer& io_mutable() { return io_; }

  // Weight snapshots as .npy files (float32), written atomically: PF-PC as 2000 x 200 (GC x PC),
  // MF-VN as 100 x 200 (MF x VN).
  void write_weight_snapshots(const std::string& pfpc_path, const std::string& mfvn_path) const;
  // The weights as the snapshot files hold them: float32, row-major, PF-PC GC x PC and MF-VN
  // MF x VN.
  std::vector<float> pfpc_weight_snapshot() const;
  std::vector<float> mfvn_weight_snapshot() const;

  // The network's complete dynamic state as named sections (engine/state_io.h writes and reads
  // them): time, inputs and spikes awaiting delivery, every layer, both rules, the input
  // generators' random streams. The fields point into this network: use them at once.
  // Restoring "network" also takes the seed of the network that was saved and draws the PF gains
  // (a fixed-but-drawn part) from it with this network's calibration constants.
  void state_sections(std::vector<StateSection>* out);

 private:
  void step();
  // The time-driven layers and the LTD rows of this step, side by side on the pool's threads.
  void step_layers_and_ltd(double t, bool pfpc_ltd, bool mfvn_ltd);
  // Runs task(0) .. task(count - 1): over the pool when there is one and `spread`, else one by
  // one (the same results: the tasks are independent).
  template <class Task>
  void run_tasks(int count, Task&& task, bool spread = true) {
    if (pool_ && spread)
      pool_->run(count, [&task](int k) {
        const FlushSubnormals flush;  // a worker's arithmetic as the caller's (advance_to)
        task(k);
      });
    else
      for (int k = 0; k < count; ++k) task(k);
  }
  void busy_wait_us(double us) const;
  void draw_pf_gains();  // pf_gain_per_pc_ from seed_ and the calibration

  std::uint64_t seed_;

  NetworkParams params_;
  GcStateGenerator gc_;
  MfEncoder mf_;
  IoTeacher teacher_;
  std::unique_ptr<NeuronLayer> pc_;  // the PC model the parameters select (pc_model_name)
  IoLayer io_;
  VnLayer vn_;
  PfPcPlasticity pfpc_;
  MfVnPlasticity mfvn_;

  double mfvn_gain_ = 1.0;              // MF->VN conductance per nS of weight: 1 / scale
  std::vector<double> pf_gain_per_pc_;  // PF->PC conductance per nS of weight, per PC
  long long step_index_ = 0;
  long long teaching_every_ = 8;
  double head_velocity_deg_s_ = 0, eps_ag_ = 0, eps_ant_ = 0;
  int gc_state_ = -1;
  bool gc_plastic_ = true;
  bool recording_ = false;
  std::vector<SpikeEvent> raster_;
  ComponentTimes times_;
  SpikeCounts counts_;

  // Spikes of the previous step, delivered at the start of this one.
  std::vector<int> pc_spikes_, io_spikes_, vn_spikes_;
  std::vector<double> pc_times_, io_times_, vn_times_;
  std::vector<int> gc_now_, mf_now_, teach_now_;
  std::vector<int> pc_delivered_, io_delivered_;  // this step's delivered spikes, for the LTD

  std::unique_ptr<ThreadPool> pool_;  // network.threads > 1
  int parts_ = 1;                     // row ranges per weight matrix: network.threads
  std::vector<double> task_ns_;       // profiling: the time of each task of a parallel section
};

}  // namespace vorbench
