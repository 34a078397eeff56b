#pragma once
// MRAC of thesis sec. 5.4 and 6.5.4: the cascade of sec. 6.5.1 with adaptive "KV" inner
// loops. Per axis (pitch, yaw), with θ the angle and ω = θ̇:
//
//   outer loop   u_c = clamp(Kp (θ_ref − θ) + I, ±ω_max)         (P as the cascade; I is our
//                İ  = Ki (θ_ref − θ), frozen while u_c or a motor saturates, Ki = 0: thesis)
//   inner loop   u   = θ1 u_c − θ2 ω                                   (Eq. 124)
//   plant view   ω̇  = −a ω + b u   (first order, Eq. 122; a, b from the design model)
//   ref. model   ω̇m = −a ωm + b sat(u_m),  u_m = (a_m u_c − (a_m − a) ωm) / b, |u_m| ≤ 24 V:
//                unsaturated ω̇m = a_m (u_c − ωm) (Eq. 123, unit gain); saturated it cannot
//                outrun the real actuators (sec. 6.5.4)
//   error        e = ω − ωm
//   laws (Table 3), s = [u_c; −ω], s_f = a_m/(p + a_m) s (unit-gain filter, Eq. 129):
//     MIT           θ̇ = −γ e s_f
//     normalized    θ̇ = −γ e s_f / (α + s_fᵀ s_f)                         (Eq. 17)
//     Lyapunov      θ̇ = −γ e s                                           (Eq. 135-136)
//   θ is frozen while either motor voltage saturates, and floored at 0 (sec. 9).
//   mixing and pitch feed-forward as the cascade: V0 = u_p + V_ff − m u_y, V1 = u_p + V_ff + u_y.
//
// Sec. 9's steady-state error under saturation: without the integral, any constant moment
// the inner loop must supply (friction, feed-forward error, a changed propeller) needs
// u_c = u/θ1 ≠ 0, i.e. a position error u_c/Kp. Ki > 0 supplies that u_c from the integral
// instead (variant mrac_fixed).
// Shadow/bumpless: when the applied input differs from this controller's output, adaptation
// is frozen for that period (the law's gradient assumes its own u drove the plant), the
// reference models restart at the measured rates, and I is back-calculated from the applied
// voltages.
#include <functional>

#include "aero/control/controller.h"

namespace aero {

enum class MracLaw { kMit, kNormalizedMit, kLyapunov };

struct MracAxisConfig {
  double kp_outer_1_s = 4.0;        // outer P [rad/s per rad]
  double rate_limit_rad_s = 1.5;    // |u_c| limit
  double ki_outer_1_s2 = 0.0;       // outer integral [rad/s per rad s]; 0 = thesis
  double reference_pole_1_s = 8.0;  // a_m
  double model_damping_1_s = 0.2;   // a of the first-order rate model
  double model_gain = 0.1;          // b [rad/s² per V of axis effort]
  double theta1_initial = 80.0;     // [V s/rad]
  double theta2_initial = 78.0;     // [V s/rad]
  double gamma = 10.0;              // adaptation gain
  double alpha = 1.0;               // normalized MIT only, > 0
};

struct MracConfig {
  MracLaw law = MracLaw::kLyapunov;
  MracAxisConfig pitch;
  MracAxisConfig yaw;
  double mixing_factor = 0.9;
  double voltage_limit_v = 24.0;
  double reference_effort_limit_v = 24.0;
  bool freeze_when_saturated = true;
  double theta_max = 1000.0;  // upper clamp on θ1, θ2 [V s/rad] (a bound, not a tuning)
  std::function<double(double)> gravity_feedforward_v;
};

class MracController final : public Controller {
 public:
  explicit MracController(MracConfig config);  // throws std::invalid_argument

  ControlOutput step(const ControlInput& in) override;
  void reset() override;
  std::string algorithm() const override { return "mrac"; }
  std::unique_ptr<Controller> clone() const override {
    return std::make_unique<MracController>(*this);
  }

  struct AxisState {
    double theta1 = 0.0, theta2 = 0.0;
    double model_rate = 0.0;                            // ωm
    double filtered_uc = 0.0, filtered_neg_rate = 0.0;  // s_f
    double integral_rad_s = 0.0;                        // I
    double last_uc = 0.0;
  };
  struct State {
    bool started = false;
    AxisState pitch, yaw;
    double last_feedforward_v = 0.0;
    InputVector last_output = InputVector::Zero();
    bool last_saturated = false;
  };
  const State& state() const { return state_; }
  const MracConfig& config() const { return config_; }

 private:
  double outer(const MracAxisConfig& c, AxisState& s, double error_rad, double period_s,
               bool saturated) const;
  void adapt(const MracAxisConfig& c, AxisState& s, double uc, double rate, double limit_v,
             double period_s, bool adapt_now) const;

  const MracConfig config_;
  State state_;
};

}  // namespace aero
