#pragma once
// Constrained Laguerre MPC with observer, thesis sec. 5.3 and 6.5.3 (after Wang, ch. 3).
//
// Design (design_mpc, at construction):
//   Am, Bm      ZOH of the design model (Eq. 158) at Ts                       (Eq. 55)
//   A, B, C     augmented model, state x = [Δx_m(k); y(k)], input Δu          (Eq. 57-58)
//                 A = [Am 0; Cm Am I],  B = [Bm; Cm Bm],  C = [0 I],  Cm picks (θp, θy)
//   Δu(k+i)     = L(i)ᵀ η, L = blockdiag(L_1, L_2), N_j terms with pole a_j per input
//                 (Eq. 119-120)
//   φ(m)        = Σ_{i<m} A^(m−i−1) B L(i)ᵀ: x(k+m) = A^m x(k) + φ(m) η
//   J           = Σ_{m=1..Np} x(k+m)ᵀ Q x(k+m) + ηᵀ R_L η,  Q = Cᵀ W_y C, R_L = blockdiag(r_j I)
//               = ηᵀ Ω η + 2 ηᵀ Ψ x(k) + const                                  (Eq. 117)
//                 Ω = Σ φ(m)ᵀ Q φ(m) + R_L,  Ψ = Σ φ(m)ᵀ Q A^m
//   The set-point enters through the y part of the state: x(k) = [Δx̂_m; ŷ − r].
//   Unconstrained: η = −Ω⁻¹Ψ x, Δu(k) = −K_mpc x with K_mpc = L(0)ᵀ Ω⁻¹ Ψ      (Eq. 121)
//   Constraints over the first n_c samples i (Eq. 93-96 in Laguerre form):
//     u_min ≤ u(k−1) + Σ_{j≤i} L(j)ᵀ η ≤ u_max,   |L(i)ᵀ η| ≤ Δu_max
//   Observer (Eq. 78) on the augmented model: x̂(k+1) = A x̂ + B Δu + K_ob (y − C x̂), with
//   eig(A − K_ob C) = the configured poles (Eq. 161: 0.5985 … 0.6030).
//
// Run time: the MPC samples every Ts inside the faster control loop (the first step, then
// whenever k·T crosses the next multiple of Ts) and holds its output in between. The QP
// (qp.h) is solved each MPC sample. Bumpless: u(k−1) is the applied input, and the observer is
// advanced with the applied Δu, so the MPC in shadow tracks what another controller does.
#include <array>
#include <vector>

#include "aero/control/controller.h"
#include "aero/control/design.h"
#include "aero/control/qp.h"
#include "aero/model/plant_params.h"

namespace aero {

struct MpcConfig {
  SystemMatrix a = SystemMatrix::Zero();  // design model, continuous (Eq. 158)
  InputMatrix b = InputMatrix::Zero();
  double sample_time_s = 0.02;
  int prediction_horizon = 150;
  std::array<int, 2> laguerre_n = {5, 5};
  std::array<double, 2> laguerre_a = {0.85, 0.85};
  std::array<double, 2> output_weight = {1.0, 1.0};  // W_y on (θp, θy) [1/rad²]
  std::array<double, 2> input_weight = {0.1, 0.1};   // r_j on η [1/V²]
  double u_min_v = -24.0;
  double u_max_v = 24.0;
  double du_max_v = 24.0;      // |Δu| per MPC sample
  int constraint_samples = 5;  // n_c
  std::vector<double> observer_poles = {0.5985, 0.5990, 0.6000, 0.6010, 0.6020, 0.6030};
  QpSolver qp_solver = QpSolver::kActiveSet;
  int qp_max_iterations = 200;
  double qp_tolerance = 1e-10;
  double voltage_limit_v = 24.0;
};

struct MpcDesign {
  DiscreteModel plant;                 // Am, Bm
  Eigen::MatrixXd a, b, c;             // augmented, 6x6, 6x2, 2x6
  Eigen::MatrixXd omega, psi;          // Nt x Nt, Nt x 6
  Eigen::MatrixXd k_mpc;               // 2 x 6
  Eigen::VectorXcd closed_loop_poles;  // eig(A − B K_mpc), unconstrained
  Eigen::MatrixXd observer_gain;       // K_ob, 6 x 2
  Eigen::VectorXcd observer_poles;     // eig(A − K_ob C)
  Eigen::MatrixXd l0;                  // 2 x Nt: Δu(k) = L0 η
  Eigen::MatrixXd m;                   // constraint matrix, rows = 8 n_c
  int variables = 0;                   // Nt = N_1 + N_2
};

// Throws std::invalid_argument "mpc: <field> ..." naming the MpcConfig field at fault.
MpcDesign design_mpc(const MpcConfig& config);

class MpcController final : public Controller {
 public:
  explicit MpcController(const MpcConfig& config);  // throws std::invalid_argument

  ControlOutput step(const ControlInput& in) override;
  void reset() override;
  std::string algorithm() const override { return "mpc"; }
  std::unique_ptr<Controller> clone() const override {
    return std::make_unique<MpcController>(*this);
  }

  const MpcDesign& design() const { return design_; }
  const MpcConfig& config() const { return config_; }
  int last_qp_iterations() const { return state_.last_qp_iterations; }
  QpStatus last_qp_status() const { return state_.last_qp_status; }

  using AugmentedVector = Eigen::Matrix<double, 6, 1>;
  struct State {
    bool started = false;
    double next_sample_s = 0.0;
    AugmentedVector x_hat = AugmentedVector::Zero();   // x̂(k) = [Δx̂_m; ŷ]
    Eigen::Vector2d y_prev = Eigen::Vector2d::Zero();  // y at the previous MPC sample
    InputVector u_before = InputVector::Zero();        // u in force before the last sample
    InputVector u_out = InputVector::Zero();           // held output
    int last_qp_iterations = 0;
    QpStatus last_qp_status = QpStatus::kUnconstrained;
  };
  const State& state() const { return state_; }

 private:
  void sample(const ControlInput& in);

  const MpcConfig config_;
  const MpcDesign design_;
  const QuadraticProgram qp_;
  Eigen::Matrix<double, 6, 6> a_;
  Eigen::Matrix<double, 6, 2> b_, k_ob_;
  State state_;
};

}  // namespace aero
