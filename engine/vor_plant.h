// The VOR plant of the paper's eq. (27)-(29): the mechanical eye/canal dynamics between the
// cerebellar output and the eye-velocity command,
//   VOR(s) = K T1 s / ((T1 s + 1)(T2 s + 1)) e^{-s tau},
// in the state-space form x1' = x2, x2' = -a0 x1 - a1 x2 + u(t - tau), y = b0 x1 + b1 x2 with the
// corrected coefficients a0 = 1/(T1 T2), a1 = (T1 + T2)/(T1 T2), b0 = 0, b1 = K/T2 (the paper's
// printed a1 and b1 are misprints; docs/model.md#the-vor-plant-eq-27-29).
//
// The discretisation is exact for an input held constant over each step (zero-order hold): the
// state transition comes from the matrix exponential, and a transport delay that is not a whole
// number of steps is handled by splitting the step at the instant the delayed input changes
// (the modified z-transform), so the samples equal the continuous solution at every step.
#pragma once

#include <array>
#include <complex>
#include <cstddef>
#include <string>
#include <vector>

#include "engine/state_fields.h"

namespace vorbench {

class ParamRegistry;

struct VorPlantParams {
  double gain = 1.0;       // K, eye/head gain of the plant (paper: 1.0, fitted by a GA)
  double t1_s = 15.0;      // T_C1, canal high-pass time constant (paper: 15 s)
  double t2_s = 0.05;      // T_C2, oculomotor low-pass time constant (paper: 0.05 s)
  double delay_s = 0.005;  // tau_delay, transport delay (paper: ~5 ms)

  // Throws std::invalid_argument naming the parameter by its key under `prefix` when a value is
  // outside its registered range.
  void validate(const std::string& prefix = "plant.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

// The continuous transfer function VOR(j 2 pi f), delay included.
std::complex<double> vor_plant_frequency_response(const VorPlantParams& params,
                                                  double frequency_hz);

class VorPlant {
 public:
  // Throws std::invalid_argument for invalid params or a dt_s that is not finite and positive.
  VorPlant(const VorPlantParams& params, double dt_s);

  // Holds `input` constant over the next step [t, t + dt) and advances; returns the output y at
  // t + dt. The plant starts at rest with zero input history (u = 0 for t < 0).
  double step(double input);
  // Back to rest: state and input history zero, time zero.
  void reset();

  double output() const { return output_gain_ * x_[1]; }  // y at the current time
  double time_s() const { return static_cast<double>(steps_) * dt_s_; }
  double dt_s() const { return dt_s_; }
  const VorPlantParams& params() const { return params_; }
  // Whole steps of the delay (tau = delay_steps * dt + fractional remainder).
  std::size_t delay_steps() const { return delay_steps_; }
  // State and input history, for a run's state file (engine/state_io.h).
  void state_fields(StateFields* out);

 private:
  double delayed_input(std::size_t steps_back) const;  // u[k - steps_back], 0 before the start

  VorPlantParams params_;
  double dt_s_;
  std::size_t delay_steps_ = 0;
  // Plain arrays rather than Eigen fixed-size types: the header then carries no alignment
  // requirements that differ between translation units compiled with other vector ISAs.
  std::array<double, 4> phi_{};        // e^{A dt}, row-major
  std::array<double, 2> gamma_on_{};   // weight of u[k - N] (the input on during the step's tail)
  std::array<double, 2> gamma_off_{};  // weight of u[k - N - 1] (still on at the step's start)
  double output_gain_ = 0.0;           // b1 (b0 = 0): y = b1 x2
  std::array<double, 2> x_{};          // state [x1, x2]
  std::vector<double> history_;        // ring buffer of the last N + 2 inputs
  std::size_t head_ = 0;               // index of the newest input in history_
  std::size_t steps_ = 0;
};

}  // namespace vorbench
