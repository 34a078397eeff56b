#pragma once
// Cascade P-PI controller of thesis sec. 6.5.1, one cascade per axis:
//
//   outer P:   ω_ref = clamp(Kp_o (θ_ref − θ), ±ω_max)          (limits the speed)
//   inner PI:  u_a   = Kp_v (ω_ref − ω) + I,  İ = Ki (ω_ref − ω)  (I clamped, and frozen
//              while the output saturates in the direction it would grow)
//   pitch feed-forward: V_ff(θ_ref), the voltage that holds θ_ref against gravity with both
//              motors equal (the inverse of the steady-state pitch-voltage relation)
//   mixing (sec. 4): V0 = u_p + V_ff − m·u_y,  V1 = u_p + V_ff + u_y,  m = 0.9
//
// When the plant applied something else (another controller in charge), the integrators
// are back-calculated from the applied voltages, so taking charge is bumpless.
#include <functional>

#include "aero/control/controller.h"

namespace aero {

struct CascadeConfig {
  double pitch_kp_outer_1_s = 4.0;
  double pitch_rate_limit_rad_s = 1.5;
  double pitch_kp_v_s_rad = 60.0;
  double pitch_ki_v_rad = 40.0;
  double yaw_kp_outer_1_s = 2.5;
  double yaw_rate_limit_rad_s = 2.0;
  double yaw_kp_v_s_rad = 120.0;
  double yaw_ki_v_rad = 60.0;
  double integrator_limit_v = 24.0;
  double mixing_factor = 0.9;
  double voltage_limit_v = 24.0;
  double reference_filter_time_constant_s = 0.0;
  // Pitch reference [rad] → feed-forward voltage per motor [V]. Empty: none.
  std::function<double(double)> gravity_feedforward_v;
};

class CascadeController final : public Controller {
 public:
  explicit CascadeController(CascadeConfig config);  // throws std::invalid_argument

  ControlOutput step(const ControlInput& in) override;
  void reset() override;
  std::string algorithm() const override { return "cascade"; }
  std::unique_ptr<Controller> clone() const override {
    return std::make_unique<CascadeController>(*this);
  }

  struct State {
    double pitch_integral_v = 0.0;
    double yaw_integral_v = 0.0;
    Reference filtered_reference;
    bool started = false;
    // What this controller's integrators saw last period, for back-calculation.
    double last_pitch_p_term_v = 0.0;
    double last_yaw_p_term_v = 0.0;
    double last_feedforward_v = 0.0;
    InputVector last_output = InputVector::Zero();
  };
  const State& state() const { return state_; }

 private:
  void track_applied(const InputVector& applied);

  const CascadeConfig config_;
  State state_;
};

}  // namespace aero
