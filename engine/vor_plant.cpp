#include "engine/vor_plant.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "common/param_registry.h"
#include "common/validation.h"

namespace vorbench {

namespace {

// For x' = A x + B u with u constant over [0, t]: returns [e^{At}, int_0^t e^{As} ds B] from the
// exponential of the augmented matrix [[A, B], [0, 0]] t (Van Loan's construction).
void zoh(const Eigen::Matrix2d& a, const Eigen::Vector2d& b, double t_s, Eigen::Matrix2d& phi,
         Eigen::Vector2d& gamma) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  m.topLeftCorner<2, 2>() = a * t_s;
  m.topRightCorner<2, 1>() = b * t_s;
  const Eigen::Matrix3d e = m.exp();
  phi = e.topLeftCorner<2, 2>();
  gamma = e.topRightCorner<2, 1>();
}

}  // namespace

void VorPlantParams::validate(const std::string& p) const { check_registered_ranges(*this, p); }

void VorPlantParams::register_params(ParamRegistry& r, const std::string& p) {
  r.add(p + "gain", &gain,
        {1e-3, 100, "", "paper eq. (27) (fitted by a GA)", "VOR plant eye/head gain K"});
  r.add(p + "t1_s", &t1_s,
        {1e-3, 1000, "s", "paper eq. (27)", "VOR plant T_C1, canal high-pass time constant"});
  r.add(p + "t2_s", &t2_s,
        {1e-4, 10, "s", "paper eq. (27)", "VOR plant T_C2, oculomotor low-pass time constant"});
  // A zero delay is a valid plant.
  r.add(p + "delay_s", &delay_s,
        {0, 1, "s", "paper eq. (27)-(29)", "VOR plant transport delay tau_delay"});
}

std::complex<double> vor_plant_frequency_response(const VorPlantParams& p, double frequency_hz) {
  const std::complex<double> s(0.0, 2.0 * std::numbers::pi * frequency_hz);
  return p.gain * p.t1_s * s / ((p.t1_s * s + 1.0) * (p.t2_s * s + 1.0)) * std::exp(-s * p.delay_s);
}

VorPlant::VorPlant(const VorPlantParams& params, double dt_s) : params_(params), dt_s_(dt_s) {
  params_.validate();
  if (!std::isfinite(dt_s) || dt_s <= 0.0)
    throw std::invalid_argument("VOR plant step 'dt_s' = " + std::to_string(dt_s) +
                                " is invalid: it must be a finite number > 0");
  const double a0 = 1.0 / (params_.t1_s * params_.t2_s);
  const double a1 = (params_.t1_s + params_.t2_s) / (params_.t1_s * params_.t2_s);
  Eigen::Matrix2d a;
  a << 0.0, 1.0, -a0, -a1;
  const Eigen::Vector2d b(0.0, 1.0);
  output_gain_ = params_.gain / params_.t2_s;  // b0 = 0, b1 = K/T2

  // tau = N dt + r, 0 <= r < dt. Over [k dt, (k+1) dt) the delayed input is u[k-N-1] on
  // [k dt, k dt + r) and u[k-N] on [k dt + r, (k+1) dt). The tiny tolerance keeps a delay that is
  // a whole number of steps up to rounding (5 ms / 1 ms) from becoming N-1 steps plus ~dt.
  const double steps = params_.delay_s / dt_s_;
  double whole = std::floor(steps);
  if (steps - whole > 1.0 - 1e-9) whole += 1.0;
  delay_steps_ = static_cast<std::size_t>(whole);
  const double remainder_s = std::max(0.0, params_.delay_s - whole * dt_s_);

  Eigen::Matrix2d phi, phi_tail, phi_head;
  Eigen::Vector2d gamma_full_step, gamma_tail, gamma_head;  // gamma_full_step: unused
  zoh(a, b, dt_s_, phi, gamma_full_step);
  zoh(a, b, dt_s_ - remainder_s, phi_tail, gamma_tail);
  zoh(a, b, remainder_s, phi_head, gamma_head);
  const Eigen::Vector2d gamma_off = phi_tail * gamma_head;
  phi_ = {phi(0, 0), phi(0, 1), phi(1, 0), phi(1, 1)};
  gamma_on_ = {gamma_tail(0), gamma_tail(1)};
  gamma_off_ = {gamma_off(0), gamma_off(1)};

  history_.assign(delay_steps_ + 2, 0.0);
  reset();
}

void VorPlant::reset() {
  x_ = {0.0, 0.0};
  std::fill(history_.begin(), history_.end(), 0.0);
  head_ = 0;
  steps_ = 0;
}

double VorPlant::delayed_input(std::size_t steps_back) const {
  if (steps_back > steps_) return 0.0;  // before the start: the plant was at rest
  const std::size_t n = history_.size();
  return history_[(head_ + n - steps_back % n) % n];
}

double VorPlant::step(double input) {
  head_ = (head_ + 1) % history_.size();
  history_[head_] = input;  // u[k], k = steps_
  const double on = delayed_input(delay_steps_), off = delayed_input(delay_steps_ + 1);
  const double x1 = phi_[0] * x_[0] + phi_[1] * x_[1] + gamma_on_[0] * on + gamma_off_[0] * off;
  const double x2 = phi_[2] * x_[0] + phi_[3] * x_[1] + gamma_on_[1] * on + gamma_off_[1] * off;
  x_ = {x1, x2};
  ++steps_;
  return output();
}

void VorPlant::state_fields(StateFields* out) {
  out->value("x", &x_);
  out->fixed("input_history", &history_);
  out->value("head", &head_);
  out->value("steps", &steps_);
}

}  // namespace vorbench
