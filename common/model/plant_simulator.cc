#include "aero/model/plant_simulator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace aero {

InputVector InputDelayLine::push(const InputVector& u_v, int delay0, int delay1) {
  ring_[head_] = u_v;
  const auto at = [&](int delay) { return ring_[(head_ - delay + kCapacity) % kCapacity]; };
  const InputVector v(at(delay0)[kV0], at(delay1)[kV1]);
  head_ = (head_ + 1) % kCapacity;
  return v;
}

int integration_substeps(double period_s, double max_step_s) {
  return std::max(1, static_cast<int>(std::ceil(period_s / max_step_s - 1e-9)));
}

PlantSimulator::PlantSimulator(std::shared_ptr<const PlantModel> model, double period_s,
                               int substeps)
    : model_(std::move(model)),
      period_s_(period_s),
      substeps_(substeps > 0 ? substeps : integration_substeps(period_s)) {
  if (!model_) throw std::invalid_argument("plant simulator: no model");
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    throw std::invalid_argument("plant simulator: the period must be > 0");
  }
  for (int m = 0; m < 2; ++m) {
    delay_[m] = model_->delay_periods(m, period_s);
    if (delay_[m] >= InputDelayLine::kCapacity) {
      throw std::invalid_argument(
          "plant simulator: input_delay " + std::string(m == 0 ? "v0" : "v1") + " of " +
          std::to_string(model_->params().motor[m].delay_s) + " s is " +
          std::to_string(delay_[m]) + " periods of " + std::to_string(period_s) +
          " s; the model holds at most " + std::to_string(InputDelayLine::kCapacity - 1));
    }
  }
}

void PlantSimulator::advance(PlantState& state, const InputVector& u_v) const {
  const InputVector v = state.pending.push(u_v, delay_[0], delay_[1]);
  model_->integrate(state.s, v, period_s_, substeps_);
}

StateVector PlantSimulator::advance_body(const StateVector& x, const InputVector& u_v) const {
  if (has_motor_state()) {
    throw std::logic_error("plant simulator: '" + model_->name() +
                           "' has a motor lag or an input delay; its state is more than the body");
  }
  ModelState s;
  s << x, 0.0, 0.0;
  model_->integrate(s, u_v, period_s_, substeps_);
  return s.head<4>();
}

PlantState PlantSimulator::at_rest(const StateVector& x) const {
  PlantState state;
  state.set_body(x);
  return state;
}

void PlantSimulator::advance_motors(PlantState& state, const InputVector& u_v) const {
  const InputVector v = state.pending.push(u_v, delay_[0], delay_[1]);
  // ω̇ = (k v − ω)/τ is linear with v held: exact over the period.
  for (int m = 0; m < 2; ++m) {
    const MotorParams& mp = model_->params().motor[m];
    if (!mp.lag) continue;
    const double target = mp.speed_gain_rad_s_v * v[m];
    double& w = state.s[kRotor0 + m];
    w = target + (w - target) * std::exp(-period_s_ / mp.time_constant_s);
  }
}

}  // namespace aero
