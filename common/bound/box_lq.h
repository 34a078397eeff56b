#pragma once
// Box-constrained, time-varying linear-quadratic problems over a long horizon: the inner
// solver of the performance bound (docs/CONTROLLERS.md, "The bound").
//
//   minimise   Σ_{k=0}^{N-1} ½ z_kᵀ H_k z_k + g_kᵀ z_k  +  ½ x_Nᵀ H_N x_N + g_Nᵀ x_N
//   subject to x_{k+1} = A_k x_k + B_k u_k,   x_0 given,   lo_k ≤ u_k ≤ hi_k,
//   z_k = (x_k, u_k) ∈ R^(n+2),  x ∈ Rⁿ,  u ∈ R²,  H_k ⪰ 0,  H_N ⪰ 0.
//
// n = 4 for the body (θp, θy, θ̇p, θ̇y), 6 with the rotor speeds of a motor lag.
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

enum class BoxLqStatus { kOptimal, kIterationLimit };

template <int NX>
struct BoxLq {
  using State = Eigen::Matrix<double, NX, 1>;
  using Input = Eigen::Matrix<double, 2, 1>;
  using Z = Eigen::Matrix<double, NX + 2, 1>;

  struct Stage {
    Eigen::Matrix<double, NX, NX> a = Eigen::Matrix<double, NX, NX>::Identity();
    Eigen::Matrix<double, NX, 2> b = Eigen::Matrix<double, NX, 2>::Zero();
    Eigen::Matrix<double, NX + 2, NX + 2> h =
        Eigen::Matrix<double, NX + 2, NX + 2>::Zero();  // on z = (x, u)
    Z g = Z::Zero();
    Input lo = Input::Constant(-1.0);  // lo < hi, elementwise
    Input hi = Input::Constant(1.0);
  };

  struct Problem {
    std::vector<Stage> stages;
    Eigen::Matrix<double, NX, NX> h_terminal = Eigen::Matrix<double, NX, NX>::Zero();
    State g_terminal = State::Zero();
    State x0 = State::Zero();
  };

  struct Result {
    std::vector<Input> u;  // N inputs, strictly inside their boxes
    std::vector<State> x;  // N + 1 states, the rollout of u
    double cost = 0.0;
    double duality_gap = 0.0;   // Σ s λ at the end
    double stationarity = 0.0;  // ‖∇_u J + λ_hi − λ_lo‖∞ at the end
    double gradient_scale = 0.0;  // ‖∇_u J‖∞ at the start, the scale stationarity is judged on
    int iterations = 0;
    BoxLqStatus status = BoxLqStatus::kOptimal;
  };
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
// Defined for NX = 4 and 6.
template <int NX>
typename BoxLq<NX>::Result solve_box_lq(
    const typename BoxLq<NX>::Problem& problem, const BoxLqOptions& options = {},
    const std::vector<typename BoxLq<NX>::Input>* u_start = nullptr);

// Cost of an input sequence (with its rollout from x0).
template <int NX>
double box_lq_cost(const typename BoxLq<NX>::Problem& problem,
                   const std::vector<typename BoxLq<NX>::Input>& u);

// The body's problem (n = 4), by its old names.
using LqState = BoxLq<4>::State;
using LqInput = BoxLq<4>::Input;
using BoxLqStage = BoxLq<4>::Stage;
using BoxLqProblem = BoxLq<4>::Problem;
using BoxLqResult = BoxLq<4>::Result;
inline BoxLqResult solve_box_lq(const BoxLqProblem& problem, const BoxLqOptions& options = {},
                                const std::vector<LqInput>* u_start = nullptr) {
  return solve_box_lq<4>(problem, options, u_start);
}
inline double box_lq_cost(const BoxLqProblem& problem, const std::vector<LqInput>& u) {
  return box_lq_cost<4>(problem, u);
}

}  // namespace aero
