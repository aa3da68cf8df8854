#include "engine/gc_state_generator.h"

#include <cmath>
#include <stdexcept>

#include "common/param_registry.h"
#include "engine/membrane.h"

namespace vorbench {

void GcParams::validate(const std::string& p) const {
  check_registered_ranges(*this, p);
  // Paper §II.B: each state activates its own cells, none shared, so the states need
  // states x active_per_state distinct cells.
  require_param(static_cast<long long>(states) * active_per_state <= cells, p + "cells", cells,
                ("must be at least " + p + "states x " + p + "active_per_state (" +
                 std::to_string(states) + " x " + std::to_string(active_per_state) +
                 "). Fix: raise it, or lower " + p + "active_per_state or " + p + "states")
                    .c_str());
}

void GcParams::register_params(ParamRegistry& r, const std::string& p) {
  r.add(p + "cells", &cells, {1, 1000000, "", "paper Table I", "number of granule cells (PFs)"});
  r.add(p + "states", &states,
        {1, 1000000, "", "paper §II.B", "GC states per trial (one per state step)"});
  r.add(p + "active_per_state", &active_per_state,
        {1, 2000, "", "paper §II.B", "GCs spiking at the start of each state"});
  r.add(p + "state_ms", &state_ms,
        {0.01, 1000, "ms", "paper §II.B", "duration of one GC state (states x this = one trial)"});
}

GcStateGenerator::GcStateGenerator(const GcParams& p) : params(p) { params.validate(); }

namespace {
// The state step at t_ms, or -1 when t_ms is not on the state grid.
long long state_step(double t_ms, double state_ms) {
  const double k = t_ms / state_ms;
  const double k_round = std::round(k);
  if (std::fabs(k - k_round) > 1e-6) return -1;
  return static_cast<long long>(k_round);
}
}  // namespace

void GcStateGenerator::spikes_at(double t_ms, std::vector<int>* cells) const {
  const long long step = state_step(t_ms, params.state_ms);
  if (step < 0) return;
  const int state = static_cast<int>(((step % params.states) + params.states) % params.states);
  for (int a = 0; a < params.active_per_state; ++a)
    cells->push_back(state * params.active_per_state + a);
}

void GcStateGenerator::spikes_of_state(double t_ms, int state, std::vector<int>* cells) const {
  if (state_step(t_ms, params.state_ms) < 0) return;
  state = ((state % params.states) + params.states) % params.states;
  for (int a = 0; a < params.active_per_state; ++a)
    cells->push_back(state * params.active_per_state + a);
}

}  // namespace vorbench
