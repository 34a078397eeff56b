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
//   divergence  a prediction error beyond `divergence_sigmas` × its running RMS for
//               `divergence_samples` updates in a row, or a non-finite value anywhere, freezes
//               the estimator: it keeps its last θ and takes no more data (frozen(), why()).
// Fixed sizes, no allocation: safe to call every control period.
#include <Eigen/Dense>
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
    double forgetting = 0.995;        // λ in (0, 1]: memory ≈ 1 / (1 − λ) updates
    double initial_covariance = 1.0;  // P(0) = p0 I: how little θ(0) is trusted
    double min_regressor_norm = 0.0;  // ‖Φ‖_F below this: no update
    double divergence_sigmas = 50.0;  // |e| past this many running RMS ...
    int divergence_samples = 20;      // ... this many updates in a row: frozen
    double initial_error_rms = 1.0;   // the running RMS before the first update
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
    p_ = Covariance::Identity() * config_.initial_covariance;
    error_ms_ = config_.initial_error_rms * config_.initial_error_rms;
    outliers_ = 0;
    updates_ = 0;
    why_ = Why::kNone;
  }

  RlsOutcome update(const Regressor& phi, const Output& y) {
    if (why_ != Why::kNone) return RlsOutcome::kFrozen;
    if (!phi.allFinite() || !y.allFinite()) return freeze(Why::kNonFinite);
    if (phi.norm() < config_.min_regressor_norm) return RlsOutcome::kNotExcited;
    const Output e = y - phi * theta_;
    const double e2 = e.squaredNorm() / O;
    const double limit = config_.divergence_sigmas * config_.divergence_sigmas * error_ms_;
    if (updates_ > 0 && e2 > limit) {
      // An outlier is not learnt from; a run of them means the model no longer holds.
      if (++outliers_ >= config_.divergence_samples) return freeze(Why::kDiverged);
      return RlsOutcome::kNotExcited;
    }
    outliers_ = 0;
    const double lambda = config_.forgetting;
    const Eigen::Matrix<double, O, O> s =
        lambda * Eigen::Matrix<double, O, O>::Identity() + phi * p_ * phi.transpose();
    const Eigen::Matrix<double, P, O> k = p_ * phi.transpose() * s.inverse();
    theta_ = (theta_ + k * e).cwiseMax(config_.lower).cwiseMin(config_.upper);
    p_ = (p_ - k * phi * p_) / lambda;
    p_ = 0.5 * (p_ + p_.transpose());  // keeps P symmetric against rounding
    error_ms_ = lambda * error_ms_ + (1.0 - lambda) * e2;
    if (!theta_.allFinite() || !p_.allFinite()) return freeze(Why::kNonFinite);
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
  int outliers_ = 0;
  long updates_ = 0;
  Why why_ = Why::kNone;
};

}  // namespace aero
