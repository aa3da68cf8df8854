// Granule cells as a state generator (paper §II.B): 2000 GCs represent the passage of time
// within a trial by 500 states of 2 ms, each state activating 4 GCs; the pattern repeats every
// trial. State s activates GCs 4s .. 4s+3 (cells in order of their state, so that weight maps
// read as time within the trial along the GC axis).
#pragma once

#include <string>
#include <vector>

namespace vorbench {

class ParamRegistry;

struct GcParams {
  int cells = 2000;
  int states = 500;          // per trial
  int active_per_state = 4;  // cells spiking at the start of each state
  double state_ms = 2.0;

  // Throws std::invalid_argument naming the parameter by its key under `prefix`.
  void validate(const std::string& prefix = "network.gc.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
  double trial_ms() const { return states * state_ms; }
};

struct GcStateGenerator {
  explicit GcStateGenerator(const GcParams& params);

  // The cells spiking at time t_ms, which must be a multiple of state_ms (else none): the
  // paper's clock, state = (t / state_ms) mod states.
  void spikes_at(double t_ms, std::vector<int>* cells) const;
  // The same for a state chosen by the caller (a granular layer driven by the sensed motion,
  // engine/sensed_motion.h, or a clock of another period): the cells of `state` spike at every
  // multiple of state_ms.
  void spikes_of_state(double t_ms, int state, std::vector<int>* cells) const;

  GcParams params;
};

}  // namespace vorbench
