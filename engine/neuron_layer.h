// The interface of a time-driven neuron layer (PC, IO, VN): what the network needs of a
// population advanced on a fixed step dt in internal sub-steps. The network calls it once per
// step per layer; each model's per-cell loops stay inside its own step().
//
// A new neuron model is one file pair in engine/ (a layer implementing NeuronLayer) plus a
// registration in engine/neuron_models.cpp's table.
#pragma once

#include <vector>

#include "engine/state_fields.h"

namespace vorbench {

// The conductances synapses add to, by receptor.
enum class SynapseKind { kAmpa, kNmda, kGaba };

class NeuronLayer {
 public:
  virtual ~NeuronLayer() = default;

  virtual int size() const = 0;
  // Advances every cell from t_ms to t_ms + dt; appends the index and the interpolated time of
  // every spike in the step.
  virtual void step(double t_ms, std::vector<int>* spiking,
                    std::vector<double>* spike_times_ms) = 0;
  // The conductances (nS, one per cell) that synapses of `kind` add to between steps, or nullptr
  // when the model has no such synapse.
  virtual std::vector<double>* conductances(SynapseKind kind) = 0;
  // Internal sub-steps per step (each model's default follows from its sub-step bound).
  virtual void set_substeps(int count) = 0;
  virtual int substep_count() const = 0;
  // The per-cell arrays that carry the layer from one step to the next (what a step reads before
  // it writes it), for saving and restoring a run's state (engine/state_io.h).
  virtual void state_fields(StateFields* out) = 0;

 protected:
  // conductances() of a model with these arrays (nullptr for a receptor it does not have).
  static std::vector<double>* by_kind(SynapseKind kind, std::vector<double>* ampa,
                                      std::vector<double>* nmda, std::vector<double>* gaba) {
    return kind == SynapseKind::kAmpa ? ampa : kind == SynapseKind::kNmda ? nmda : gaba;
  }
  NeuronLayer() = default;
  NeuronLayer(const NeuronLayer&) = default;
  NeuronLayer& operator=(const NeuronLayer&) = default;
};

}  // namespace vorbench
