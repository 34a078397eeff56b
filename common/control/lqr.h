#pragma once
// LQR with integral action, pre-filter and Luenberger observer, thesis sec. 5.2 and 6.5.2.
//
// Design (design_lqr_controller, at construction), on the design model ẋ = A x + B u (Eq. 158):
//   augmented with z = ∫(y − r) dt, y = C x = (θp, θy)                           (Eq. 40)
//     A_a = [A 0; C 0],  B_a = [B; 0],  Q = diag(q), R = diag(r)
//   K = [K_x K_z] = LQR(A_a, B_a, Q, R) (solve_care, design.h)                   (Eq. 38-43)
//   pre-filter  V = (C (B K_x − A)⁻¹ B)⁻¹                                        (Eq. 44)
//   observer    poles = f · eig(A − B K_p), K_p the LQR of the plant states alone with the
//               same Q, R (the thesis designed the observer before adding the integrators),
//               f = 7; mapped to z = exp(s T) and placed on the ZOH model (Ad, Bd) at the
//               control period T: x̂(k+1) = Ad x̂ + Bd u + L (y − C x̂)             (Eq. 50-53)
// Control law:  u = V r − K_x x̂ − K_z z                                          (Eq. 42)
//
// Bumpless: the observer is advanced with the input really applied, and when that differs
// from this controller's output (another controller in charge) the integrators are
// back-calculated, z = K_z⁻¹ (V r − K_x x̂ − u_applied), so the law would have produced
// exactly what was applied. Anti-windup: the integrators hold while a motor saturates
// (back-calculating there instead dumps the whole saturated error into z and leaves a long
// tail after every large step).
#include <array>

#include "aero/control/controller.h"
#include "aero/control/design.h"
#include "aero/model/plant_params.h"

namespace aero {

struct LqrConfig {
  SystemMatrix a = SystemMatrix::Zero();
  InputMatrix b = InputMatrix::Zero();
  // Q on (θp, θy, θ̇p, θ̇y, z_p, z_y) [1/rad², 1/(rad/s)², 1/(rad s)²]; R on (V0, V1) [1/V²].
  std::array<double, 6> q_diag = {100, 100, 1, 1, 100, 100};
  std::array<double, 2> r_diag = {0.01, 0.01};
  double observer_speed_factor = 7.0;
  bool use_observer = true;
  bool use_prefilter = true;
  double control_period_s = 0.002;  // the observer's discretisation period
  double integrator_limit_rad_s = 5.0;
  double voltage_limit_v = 24.0;
};

struct LqrControllerDesign {
  LqrDesign lqr;  // on (A_a, B_a): K = [K_x K_z], 2 x 6
  Eigen::MatrixXd a_aug, b_aug;
  Eigen::MatrixXd k_x, k_z;   // 2 x 4, 2 x 2
  Eigen::MatrixXd prefilter;  // V, 2 x 2 (identity-free: zero when disabled)
  LqrDesign plant_lqr;        // the plant-only design that sets the observer speed
  Eigen::VectorXcd observer_poles_continuous;
  Eigen::VectorXcd observer_poles_discrete;
  DiscreteModel observer_model;   // Ad, Bd at control_period_s
  Eigen::MatrixXd observer_gain;  // L, 4 x 2
};

// Throws std::invalid_argument "lqr: <field> ..." naming the LqrConfig field at fault.
LqrControllerDesign design_lqr_controller(const LqrConfig& config);

class LqrController final : public Controller {
 public:
  explicit LqrController(const LqrConfig& config);

  ControlOutput step(const ControlInput& in) override;
  void reset() override;
  std::string algorithm() const override { return "lqr"; }
  std::unique_ptr<Controller> clone() const override {
    return std::make_unique<LqrController>(*this);
  }
  const LqrControllerDesign& design() const { return design_; }

  struct State {
    bool started = false;
    StateVector x_hat = StateVector::Zero();
    Eigen::Vector2d z = Eigen::Vector2d::Zero();  // ∫(y − r) dt [rad s]
    Eigen::Vector2d y_prev = Eigen::Vector2d::Zero();
    Eigen::Vector2d last_free = Eigen::Vector2d::Zero();       // V r − K_x x̂ of the last step
    Eigen::Vector2d last_increment = Eigen::Vector2d::Zero();  // T (y − r) of the last step
    InputVector last_output = InputVector::Zero();             // after clamping
  };
  const State& state() const { return state_; }

 private:
  const LqrConfig config_;
  const LqrControllerDesign design_;
  Eigen::Matrix4d ad_;
  Eigen::Matrix<double, 4, 2> bd_, l_;
  Eigen::Matrix<double, 2, 4> k_x_;
  Eigen::Matrix2d k_z_, k_z_inv_, v_;
  State state_;
};

}  // namespace aero
