#pragma once
// Online identification of the AERO's input matrix B (how many rad/s² each volt gives) from
// the live state and the input really applied, with A known (the design model's):
//
//   x(k+1) = Ad x(k) + Γ B u(k)                 (zero-order hold at the period T,
//                                                Ad = e^(A T), Γ = ∫₀ᵀ e^(A τ) dτ)
//   over a block of N periods from k0:
//   v(k0+N) − [Ad^N x(k0)]_v = Σ_j G_j B_v u(k0+j),   G_j = [Ad^(N−1−j) Γ]_vv
//
// v = (θ̇p, θ̇y), B_v the lower 2×2 block of B (the upper is zero: voltage drives acceleration).
// The block form is exact for any N; N > 1 averages the estimator's rate noise over N periods
// (a rate difference over one 2 ms period is mostly noise). With vec(G B u) = (uᵀ ⊗ G) vec(B),
// each block is one update of recursive least squares on θ = vec(B_v):
//   y = v(k0+N) − [Ad^N x(k0)]_v,   Φ = Σ_j u(k0+j)ᵀ ⊗ G_j.
// What A and B leave out (gravity and drag beyond Eq. 158 on the nonlinear rig, a trim) is an
// acceleration offset c that drifts with the operating point: it is identified beside B,
//   y = Φ_B vec(B_v) + (Σ_j G_j) c,
// and forgetting lets it follow the rig from one set-point to the next. Without it every
// unmodelled acceleration is read as input gain (B ran to its bound on the nonlinear model).
// A gap in the periods (real time drops one) starts a new block. No allocation.
#include <array>
#include <cstdint>

#include "aero/model/plant_params.h"
#include "aero/tuning/recursive_least_squares.h"

namespace aero {

struct InputMatrixIdentifierConfig {
  SystemMatrix a = SystemMatrix::Zero();      // known: the design model's A
  InputMatrix b_prior = InputMatrix::Zero();  // θ(0): the design model's B
  double period_s = 0.002;
  int block_periods = 5;                 // N, [1, kMaxBlockPeriods]
  double forgetting = 0.999;             // per block: memory ≈ N T / (1 − λ)
  double prior_std_rad_s2_v = 0.05;      // how far from b_prior each element may be, 1σ
  double offset_prior_std_rad_s2 = 0.5;  // the offset c's, about 0
  double offset_limit_rad_s2 = 10.0;     // |c| bound
  double min_input_v = 1.0;              // excitation: blocks with a smaller mean |u| skipped
  double b_limit_rad_s2_v = 0.25;        // |b_ij| bound (Eq. 158: 0.05)
  int divergence_samples = 20;           // updates in a row at the bound: frozen
};

class InputMatrixIdentifier {
 public:
  static constexpr int kMaxBlockPeriods = 32;
  using Rls = RecursiveLeastSquares<6, 2>;  // vec(B_v), c

  // Throws std::invalid_argument naming the field at fault.
  explicit InputMatrixIdentifier(const InputMatrixIdentifierConfig& config);

  // Period k: the state at t_k and the input applied during period k−1.
  void observe(std::uint64_t k, const StateVector& x, const InputVector& applied_prev);

  InputMatrix b() const;                  // the estimate (upper rows zero)
  Eigen::Matrix2d b_std() const;          // 1σ of each element of B_v
  Eigen::Vector2d offset_rad_s2() const;  // c
  // How much of the velocity change A leaves unexplained the model with B̂ and c explains:
  // 1 − RMS(prediction error) / RMS(y), over the RLS's memory. Near 1: the model holds.
  double explained() const;
  const Rls& rls() const { return rls_; }
  long skipped_blocks() const { return skipped_; }

 private:
  void start_block(std::uint64_t k, const StateVector& x);

  InputMatrixIdentifierConfig config_;
  Eigen::Matrix<double, 2, 4> ad_n_v_;  // [Ad^N]_v rows
  std::array<Eigen::Matrix2d, kMaxBlockPeriods> g_{};
  Rls rls_;
  bool in_block_ = false;
  std::uint64_t k0_ = 0, last_k_ = 0;
  StateVector x0_ = StateVector::Zero();
  Rls::Regressor phi_ = Rls::Regressor::Zero();
  double input_sum_v_ = 0.0;
  double y_ms_ = 0.0;  // mean square of y over the RLS's memory
  long skipped_ = 0;
};

}  // namespace aero
