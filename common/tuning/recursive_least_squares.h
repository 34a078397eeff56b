#pragma once
// Recursive least squares with exponential forgetting (Ljung, "System Identification", 11.2),
// for a model linear in its parameters:
//
//   y(t) = Φ(t) θ + e(t),   y ∈ R^O, Φ ∈ R^(O×P), θ ∈ R^P
//
//   K = P Φᵀ (λ I + Φ P Φᵀ)⁻¹,   θ ← θ + K (y − Φ θ),   P ← (P − K Φ P) / λ
//
// Three guards make it safe to run unattended beside a live loop:
//   excitation  an update whose regressor carries too little information (‖Φ‖_F below
//               `min_regressor_norm`) is skipped, forgetting included: forgetting without
//               information lets P grow without bound ("covariance wind-up") until one noisy
//               sample throws θ anywhere.
//   bounds      θ is clamped into [lower, upper] after every update (physical ranges).
//   divergence  θ held at a bound by the clamp for `divergence_samples` updates in a row (the
//               data ask for a plant outside its physical range), or a non-finite value
//               anywhere, freezes the estimator: it keeps its last θ and takes no more data
//               (frozen(), why()). A large prediction error alone is no reason: it is what a
//               plant that just changed (a damaged rotor) looks like, and forgetting is there
//               to follow it.
// Fixed sizes, no allocation: safe to call every control period.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace aero {

enum class RlsOutcome { kUpdated, kNotExcited, kFrozen };

template <int P, int O>
class RecursiveLeastSquares {
 public:
  using Parameters = Eigen::Matrix<double, P, 1>;
  using Regressor = Eigen::Matrix<double, O, P>;
  using Output = Eigen::Matrix<double, O, 1>;
  using Covariance = Eigen::Matrix<double, P, P>;

  struct Config {
    double forgetting = 0.995;  // λ in (0, 1]: memory ≈ 1 / (1 − λ) updates
    Parameters initial_variance = Parameters::Ones();  // P(0) = diag: how little θ(0) is trusted
    double min_regressor_norm = 0.0;                   // ‖Φ‖_F below this: no update
    int divergence_samples = 20;                       // updates in a row held at a bound: frozen
    double initial_error_rms = 1.0;                    // the running RMS before the first update
    Parameters lower = Parameters::Constant(-INFINITY);
    Parameters upper = Parameters::Constant(INFINITY);
  };
  enum class Why { kNone, kNonFinite, kDiverged };

  RecursiveLeastSquares(const Config& config, const Parameters& theta0)
      : config_(config), theta_(theta0) {
    reset(theta0);
  }

  void reset(const Parameters& theta0) {
    theta_ = theta0.cwiseMax(config_.lower).cwiseMin(config_.upper);
    p_ = config_.initial_variance.asDiagonal();
    error_ms_ = config_.initial_error_rms * config_.initial_error_rms;
    clamped_ = 0;
    updates_ = 0;
    why_ = Why::kNone;
  }

  RlsOutcome update(const Regressor& phi, const Output& y) {
    if (why_ != Why::kNone) return RlsOutcome::kFrozen;
    if (!phi.allFinite() || !y.allFinite()) return freeze(Why::kNonFinite);
    if (phi.norm() < config_.min_regressor_norm) return RlsOutcome::kNotExcited;
    const Output e = y - phi * theta_;
    const double e2 = e.squaredNorm() / O;
    const double lambda = config_.forgetting;
    const Eigen::Matrix<double, O, O> s =
        lambda * Eigen::Matrix<double, O, O>::Identity() + phi * p_ * phi.transpose();
    const Eigen::Matrix<double, P, O> k = p_ * phi.transpose() * s.inverse();
    const Parameters free = theta_ + k * e;
    theta_ = free.cwiseMax(config_.lower).cwiseMin(config_.upper);
    clamped_ = theta_ == free ? 0 : clamped_ + 1;
    p_ = (p_ - k * phi * p_) / lambda;
    p_ = 0.5 * (p_ + p_.transpose());  // keeps P symmetric against rounding
    // The error's mean square over the same memory as θ (all samples alike while fewer than
    // 1 / (1 − λ) have come, and forever without forgetting).
    const double w = std::max(1.0 - lambda, 1.0 / static_cast<double>(updates_ + 1));
    error_ms_ = (1.0 - w) * error_ms_ + w * e2;
    if (!free.allFinite() || !p_.allFinite()) return freeze(Why::kNonFinite);
    if (clamped_ >= config_.divergence_samples) return freeze(Why::kDiverged);
    ++updates_;
    return RlsOutcome::kUpdated;
  }

  const Parameters& theta() const { return theta_; }
  const Covariance& covariance() const { return p_; }
  // Standard deviation of each parameter: sqrt(diag P) × the running RMS prediction error.
  Parameters standard_deviation() const {
    return (p_.diagonal().cwiseMax(0.0) * error_ms_).cwiseSqrt();
  }
  double error_rms() const { return std::sqrt(error_ms_); }
  long updates() const { return updates_; }
  bool frozen() const { return why_ != Why::kNone; }
  Why why() const { return why_; }

 private:
  RlsOutcome freeze(Why why) {
    why_ = why;
    return RlsOutcome::kFrozen;
  }

  Config config_;
  Parameters theta_;
  Covariance p_;
  double error_ms_ = 1.0;
  int clamped_ = 0;
  long updates_ = 0;
  Why why_ = Why::kNone;
};

}  // namespace aero
