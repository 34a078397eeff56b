#pragma once
// Box-constrained, time-varying linear-quadratic problems over a long horizon: the inner
// solver of the performance bound (docs/CONTROLLERS.md, "The bound").
//
//   minimise   Σ_{k=0}^{N-1} ½ z_kᵀ H_k z_k + g_kᵀ z_k  +  ½ x_Nᵀ H_N x_N + g_Nᵀ x_N
//   subject to x_{k+1} = A_k x_k + B_k u_k,   x_0 given,   lo_k ≤ u_k ≤ hi_k,
//   z_k = (x_k, u_k) ∈ R⁶,  x ∈ R⁴,  u ∈ R²,  H_k ⪰ 0 (6×6),  H_N ⪰ 0 (4×4).
//
// Method: primal-dual interior point (Mehrotra predictor-corrector) in the inputs only: x is
// always the rollout of u, u stays strictly inside its box (slacks s_hi = hi − u,
// s_lo = u − lo), multipliers λ_hi, λ_lo > 0. Each Newton step is itself an LQ problem with
// R_k + Σ_k, Σ_k = diag(λ_hi/s_hi + λ_lo/s_lo), solved by a Riccati recursion in O(N)
// (Rao, Wright & Rawlings 1998; HPIPM does the same). The project's dense active-set QP
// (aero/control/qp.h) holds at most 24 variables, sized for the MPC; a 10 s segment at 2 ms
// has 10 000, whose condensed Hessian alone would be 800 MB.
//
// Optimality is checked, not assumed: the reduced gradient ∇_u J (by an adjoint pass) plus
// λ_hi − λ_lo must vanish and the duality gap Σ sλ must fall below the tolerance; for a
// convex problem the gap bounds the distance of the cost from the optimum.
#include <Eigen/Core>
#include <vector>

namespace aero {

using LqState = Eigen::Matrix<double, 4, 1>;
using LqInput = Eigen::Matrix<double, 2, 1>;

struct BoxLqStage {
  Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
  Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
  Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();  // on z = (x, u)
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  LqInput lo = LqInput::Constant(-1.0);  // lo < hi, elementwise
  LqInput hi = LqInput::Constant(1.0);
};

struct BoxLqProblem {
  std::vector<BoxLqStage> stages;
  Eigen::Matrix4d h_terminal = Eigen::Matrix4d::Zero();
  LqState g_terminal = LqState::Zero();
  LqState x0 = LqState::Zero();
};

enum class BoxLqStatus { kOptimal, kIterationLimit };

struct BoxLqResult {
  std::vector<LqInput> u;  // N inputs, strictly inside their boxes
  std::vector<LqState> x;  // N + 1 states, the rollout of u
  double cost = 0.0;
  double duality_gap = 0.0;     // Σ s λ at the end
  double stationarity = 0.0;    // ‖∇_u J + λ_hi − λ_lo‖∞ at the end
  double gradient_scale = 0.0;  // ‖∇_u J‖∞ at the start, the scale stationarity is judged on
  int iterations = 0;
  BoxLqStatus status = BoxLqStatus::kOptimal;
};

struct BoxLqOptions {
  int max_iterations = 200;
  // Stop when gap ≤ tolerance·max(|cost|, cost_floor) and stationarity ≤
  // tolerance·max(gradient_scale, 1e-300).
  double tolerance = 1e-10;
  double cost_floor = 1e-12;
};

// Throws std::invalid_argument when a box is empty or not finite, or there are no stages.
// `u_start` (optional, N inputs) is a first guess; it is moved strictly inside the boxes.
BoxLqResult solve_box_lq(const BoxLqProblem& problem, const BoxLqOptions& options = {},
                         const std::vector<LqInput>* u_start = nullptr);

// Cost of an input sequence (with its rollout from x0).
double box_lq_cost(const BoxLqProblem& problem, const std::vector<LqInput>& u);

}  // namespace aero
