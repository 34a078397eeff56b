#include "aero/tuning/input_matrix_identifier.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "aero/control/design.h"

namespace aero {
namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("identifier: " + field + " " + what);
}

InputMatrixIdentifier::Rls::Config rls_config(const InputMatrixIdentifierConfig& c) {
  InputMatrixIdentifier::Rls::Config r;
  r.forgetting = c.forgetting;
  // The prior's weight against the data: the RLS's P is relative to the prediction error's
  // variance, so P(0) = (prior σ / expected error RMS)² I. The error RMS starts at the rate
  // noise a block leaves (about 1 mrad/s); the RLS learns the true one.
  constexpr double kErrorRms0 = 1e-3;
  r.initial_error_rms = kErrorRms0;
  r.initial_variance.head<4>().setConstant(std::pow(c.prior_std_rad_s2_v / kErrorRms0, 2));
  r.initial_variance.tail<2>().setConstant(std::pow(c.offset_prior_std_rad_s2 / kErrorRms0, 2));
  r.min_regressor_norm = 0.0;  // the offset's column is never small: excitation is judged on u
  r.divergence_samples = c.divergence_samples;
  r.lower.head<4>().setConstant(-c.b_limit_rad_s2_v);
  r.upper.head<4>().setConstant(c.b_limit_rad_s2_v);
  r.lower.tail<2>().setConstant(-c.offset_limit_rad_s2);
  r.upper.tail<2>().setConstant(c.offset_limit_rad_s2);
  return r;
}

InputMatrixIdentifier::Rls::Parameters theta0(const InputMatrix& b) {
  InputMatrixIdentifier::Rls::Parameters t;
  t << b(kPitchRate, kV0), b(kYawRate, kV0), b(kPitchRate, kV1), b(kYawRate, kV1), 0.0, 0.0;
  return t;
}

}  // namespace

InputMatrixIdentifier::InputMatrixIdentifier(const InputMatrixIdentifierConfig& config)
    : config_(config), rls_(rls_config(config), theta0(config.b_prior)) {
  require(config.a.allFinite() && config.b_prior.allFinite(), "design model", "must be finite");
  require(config.period_s > 0.0, "period_s", "must be > 0");
  require(config.block_periods >= 1 && config.block_periods <= kMaxBlockPeriods, "block_periods",
          "must be in [1, " + std::to_string(kMaxBlockPeriods) + "]");
  require(config.forgetting > 0.0 && config.forgetting <= 1.0, "forgetting", "must be in (0, 1]");
  require(config.prior_std_rad_s2_v > 0.0, "prior_std_rad_s2_v", "must be > 0");
  require(config.min_input_v >= 0.0, "min_input_v", "must be >= 0");
  require(config.b_limit_rad_s2_v > 0.0, "b_limit_rad_s2_v", "must be > 0");
  const DiscreteModel d = discretize(config.a, Eigen::Matrix4d::Identity(), config.period_s);
  const Eigen::Matrix4d ad = d.a, gamma = d.b;
  Eigen::Matrix4d power = Eigen::Matrix4d::Identity();  // Ad^(N−1−j), j from N−1 down
  for (int j = config.block_periods - 1; j >= 0; --j) {
    g_[j] = (power * gamma).block<2, 2>(kPitchRate, kPitchRate);
    power = ad * power;
  }
  ad_n_v_ = power.block<2, 4>(kPitchRate, 0);
}

void InputMatrixIdentifier::start_block(std::uint64_t k, const StateVector& x) {
  in_block_ = x.allFinite();
  k0_ = k;
  last_k_ = k;
  x0_ = x;
  phi_.setZero();
  input_sum_v_ = 0.0;
}

void InputMatrixIdentifier::observe(std::uint64_t k, const StateVector& x,
                                    const InputVector& applied_prev) {
  if (!in_block_ || k != last_k_ + 1 || !applied_prev.allFinite()) {
    start_block(k, x);
    return;
  }
  last_k_ = k;
  const int j = static_cast<int>(k - 1 - k0_);  // applied_prev is u(k−1) = u(k0 + j)
  phi_.leftCols<2>() += applied_prev[kV0] * g_[j];
  phi_.middleCols<2>(2) += applied_prev[kV1] * g_[j];
  phi_.rightCols<2>() += g_[j];
  input_sum_v_ += applied_prev.cwiseAbs().maxCoeff();
  if (j + 1 < config_.block_periods) return;
  const Eigen::Vector2d y = x.tail<2>() - ad_n_v_ * x0_;
  if (input_sum_v_ < config_.min_input_v * config_.block_periods) {
    ++skipped_;
    start_block(k, x);
    return;
  }
  if (rls_.update(phi_, y) == RlsOutcome::kUpdated) {
    const double w = std::max(1.0 - config_.forgetting, 1.0 / static_cast<double>(rls_.updates()));
    y_ms_ = (1.0 - w) * y_ms_ + w * y.squaredNorm() / 2.0;
  }
  start_block(k, x);
}

InputMatrix InputMatrixIdentifier::b() const {
  const Rls::Parameters t = rls_.theta();
  InputMatrix b = InputMatrix::Zero();
  b(kPitchRate, kV0) = t[0];
  b(kYawRate, kV0) = t[1];
  b(kPitchRate, kV1) = t[2];
  b(kYawRate, kV1) = t[3];
  return b;
}

Eigen::Matrix2d InputMatrixIdentifier::b_std() const {
  const Rls::Parameters s = rls_.standard_deviation();
  Eigen::Matrix2d out;
  out << s[0], s[2], s[1], s[3];
  return out;
}

}  // namespace aero

namespace aero {
Eigen::Vector2d InputMatrixIdentifier::offset_rad_s2() const { return rls_.theta().tail<2>(); }

double InputMatrixIdentifier::explained() const {
  return y_ms_ > 0.0 ? 1.0 - rls_.error_rms() / std::sqrt(y_ms_) : 0.0;
}
}  // namespace aero
