#pragma once
// The model over one control period: the discrete-time plant every loop flies (the simulated
// plant process, the in-process loop, shadow prediction, the bound, identification's runs).
//
//   u_k          the commanded voltages of period k, held over the period (zero-order hold)
//   v_k          = (u0_{k−δ0}, u1_{k−δ1}): what reaches the motors, δ the input delays in
//                  whole periods (0 V before the first command)
//   s_{k+1}      = s_k integrated over the period with v_k in fixed RK4 steps of at most 1 ms,
//                  the stop and stiction after each (fixed steps keep lockstep deterministic)
//
// PlantState is the whole state: the body's, the rotor speeds, and the commands still on their
// way (the delay line). A copy is a complete snapshot, so shooting and forks are exact.
#include <array>
#include <memory>

#include "aero/model/plant_model.h"

namespace aero {

// Commanded inputs on their way to the motors: a ring of the last kCapacity commands.
class InputDelayLine {
 public:
  static constexpr int kCapacity = 128;  // 0.256 s at 500 Hz, 0.128 s at 1 kHz
  InputDelayLine() { ring_.fill(InputVector::Zero()); }  // Eigen leaves its vectors unset
  // Pushes u_k and returns v_k = (u0_{k−δ0}, u1_{k−δ1}).
  InputVector push(const InputVector& u_v, int delay0, int delay1);
  void clear() { *this = InputDelayLine(); }

 private:
  std::array<InputVector, kCapacity> ring_;
  int head_ = 0;  // where the next command goes
};

struct PlantState {
  ModelState s = ModelState::Zero();  // body (θp, θy, θ̇p, θ̇y) and rotor speeds (ω0, ω1)
  InputDelayLine pending;
  StateVector body() const { return s.head<4>(); }
  void set_body(const StateVector& x) { s.head<4>() = x; }
};

class PlantSimulator {
 public:
  // substeps 0: integration_substeps(period_s). Throws std::invalid_argument when period_s is
  // not positive or a delay does not fit the delay line at this period (naming both).
  PlantSimulator(std::shared_ptr<const PlantModel> model, double period_s, int substeps = 0);

  // One period with u held; the command enters the delay line.
  void advance(PlantState& state, const InputVector& u_v) const;
  PlantState advanced(PlantState state, const InputVector& u_v) const {
    advance(state, u_v);
    return state;
  }
  // At rest at the body state x: rotors still, nothing on its way (0 V before).
  PlantState at_rest(const StateVector& x = StateVector::Zero()) const;
  // Only what the commands do to the motors (the delay line and the rotor speeds, which no
  // body state moves): a fork re-synchronised to a measured body keeps its motors this way.
  void advance_motors(PlantState& state, const InputVector& u_v) const;
  // True when the model has state of its own beyond the body (a lag or a delay).
  bool has_motor_state() const { return model_->has_lag() || delay_[0] > 0 || delay_[1] > 0; }
  // One period of a model whose whole state is the body (has_motor_state() false, else
  // std::logic_error): what optimisers that perturb the body state use.
  StateVector advance_body(const StateVector& x, const InputVector& u_v) const;

  const PlantModel& model() const { return *model_; }
  std::shared_ptr<const PlantModel> model_ptr() const { return model_; }
  double period_s() const { return period_s_; }
  int substeps() const { return substeps_; }

 private:
  std::shared_ptr<const PlantModel> model_;
  double period_s_;
  int substeps_;
  int delay_[2] = {0, 0};
};

// RK4 steps per control period: the fewest that keep each step at most max_step_s.
int integration_substeps(double period_s, double max_step_s = 0.001);

}  // namespace aero
