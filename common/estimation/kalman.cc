#include "aero/estimation/kalman.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>
#include <string>

#include "aero/estimation/discretize.h"

namespace aero {
namespace {

void require_positive(double v, const char* field) {
  if (!std::isfinite(v) || v <= 0.0) {
    throw std::invalid_argument(std::string("KalmanConfig: ") + field + " must be finite and > 0");
  }
}

}  // namespace

void KalmanConfig::validate() const {
  if (!a.allFinite()) throw std::invalid_argument("KalmanConfig: a (design model) not finite");
  if (!b.allFinite()) throw std::invalid_argument("KalmanConfig: b (design model) not finite");
  if (!gyro_bias_initial_rad_s.allFinite()) {
    throw std::invalid_argument("KalmanConfig: gyro_bias_initial_rad_s not finite");
  }
  require_positive(pitch_step_rad, "pitch_step_rad");
  require_positive(yaw_step_rad, "yaw_step_rad");
  require_positive(gyro_noise_rad_s, "gyro_noise_rad_s");
  require_positive(gyro_bias_walk_rad_s_sqrt_s, "gyro_bias_walk_rad_s_sqrt_s");
  require_positive(gyro_bias_initial_std_rad_s, "gyro_bias_initial_std_rad_s");
  require_positive(accel_noise_rad_s2_sqrt_s, "accel_noise_rad_s2_sqrt_s");
  require_positive(disturbance_walk_rad_s2_sqrt_s, "disturbance_walk_rad_s2_sqrt_s");
  require_positive(initial_rate_std_rad_s, "initial_rate_std_rad_s");
  require_positive(initial_disturbance_std_rad_s2, "initial_disturbance_std_rad_s2");
  require_positive(max_gap_s, "max_gap_s");
  require_positive(encoder_noise_counts, "encoder_noise_counts");
}

double KalmanEstimator::encoder_variance(double step_rad) const {
  const double s = config_.encoder_noise_counts * step_rad;
  return s * s;
}

KalmanEstimator::KalmanEstimator(const KalmanConfig& config) : config_(config) {
  config_.validate();
  const KalmanConfig& c = config_;
  f_.setZero();
  f_.topLeftCorner<4, 4>() = c.a;
  f_.block<2, 2>(2, 4).setIdentity();  // d adds to the accelerations
  g_.setZero();
  g_.topRows<4>() = c.b;
  qc_.setZero();
  const double qa = c.accel_noise_rad_s2_sqrt_s * c.accel_noise_rad_s2_sqrt_s;
  const double qd = c.disturbance_walk_rad_s2_sqrt_s * c.disturbance_walk_rad_s2_sqrt_s;
  const double qb = c.gyro_bias_walk_rad_s_sqrt_s * c.gyro_bias_walk_rad_s_sqrt_s;
  qc_.diagonal() << 0, 0, qa, qa, qd, qd, qb, qb, qb;
  p0_.setZero();
  const double rp = encoder_variance(c.pitch_step_rad);
  const double ry = encoder_variance(c.yaw_step_rad);
  const double w = c.initial_rate_std_rad_s * c.initial_rate_std_rad_s;
  const double d = c.initial_disturbance_std_rad_s2 * c.initial_disturbance_std_rad_s2;
  const double b = c.gyro_bias_initial_std_rad_s * c.gyro_bias_initial_std_rad_s;
  p0_.diagonal() << rp, ry, w, w, d, d, b, b, b;
  reset();
}

void KalmanEstimator::reset() {
  gate_.reset();
  z_.setZero();
  z_.tail<3>() = config_.gyro_bias_initial_rad_s;
  p_ = p0_;
  last_x_.setZero();
  restart_ = false;
}

void KalmanEstimator::initialise(const SensorReading& r) {
  z_.head<6>().setZero();
  z_[0] = r.pitch_rad;
  z_[1] = r.yaw_rad;
  // The biases are kept: they change slowly, a restart should not forget them.
  const Eigen::Matrix3d pb = p_.bottomRightCorner<3, 3>();
  p_ = p0_;
  if (pb.allFinite()) p_.bottomRightCorner<3, 3>() = pb;
  restart_ = false;
}

void KalmanEstimator::set_period(double dt_s) {
  if (dt_s == dt_s_) return;
  dt_s_ = dt_s;
  const auto d = discretize_zoh<kN, 2>(f_, g_, dt_s);
  phi_ = d.phi;
  gamma_ = d.gamma;
  const Covariance fq = f_ * qc_;
  qd_ = qc_ * dt_s + (fq + fq.transpose()) * (dt_s * dt_s / 2.0) +
        f_ * qc_ * f_.transpose() * (dt_s * dt_s * dt_s / 3.0);
}

void KalmanEstimator::predict(const InputVector& u) {
  z_ = phi_ * z_ + gamma_ * u;
  p_ = phi_ * p_ * phi_.transpose() + qd_;
}

template <int M>
void KalmanEstimator::correct(const Eigen::Matrix<double, M, 1>& innovation,
                              const Eigen::Matrix<double, M, kN>& h,
                              const Eigen::Matrix<double, M, M>& r) {
  const Eigen::Matrix<double, kN, M> pht = p_ * h.transpose();
  const Eigen::Matrix<double, M, M> s = h * pht + r;
  // K = P Hᵀ S⁻¹ through the Cholesky factor of the symmetric positive definite S.
  const Eigen::Matrix<double, kN, M> k = s.llt().solve(pht.transpose()).transpose();
  z_ += k * innovation;
  const Covariance ikh = Covariance::Identity() - k * h;
  p_ = ikh * p_ * ikh.transpose() + k * r * k.transpose();
  p_ = 0.5 * (p_ + p_.transpose()).eval();
}

Estimate KalmanEstimator::make_estimate(const SensorReading& r, EstimatorMode mode) const {
  Estimate e;
  e.k = r.k;
  e.t_ns = r.t_ns;
  e.x = z_.head<4>();
  e.quality = p_.topLeftCorner<4, 4>().trace();
  e.mode = mode;
  e.valid = e.x.allFinite() && std::isfinite(e.quality);
  if (!e.valid) e.mode = EstimatorMode::kInvalid;
  return e;
}

Estimate KalmanEstimator::update(const SensorReading& r) {
  const bool gyro = config_.use_gyro && r.has_gyro;
  const SampleVerdict verdict = gate_.check(r, config_.use_gyro);
  if (verdict == SampleVerdict::kNonFinite) {
    p_ = p0_;  // the state may be fine, but nothing vouches for it any more
    ++gate_.counters().covariance_resets;
  }
  if (verdict != SampleVerdict::kFirst && verdict != SampleVerdict::kNext) {
    return rejected_estimate(r, last_x_);
  }
  if (verdict == SampleVerdict::kFirst || restart_) {
    initialise(r);
  } else if (gate_.dt_s() > config_.max_gap_s) {
    ++gate_.counters().gaps;
    ++gate_.counters().covariance_resets;
    initialise(r);
  } else {
    set_period(gate_.dt_s());
    predict(r.applied);
  }

  const double rp = encoder_variance(config_.pitch_step_rad);
  const double ry = encoder_variance(config_.yaw_step_rad);
  if (gyro) {
    const double s = std::sin(z_[0]), c = std::cos(z_[0]), wy = z_[3];
    Eigen::Matrix<double, 5, 1> y;
    y << r.pitch_rad - z_[0], r.yaw_rad - z_[1], r.gyro_rad_s.x() - (-s * wy + z_[6]),
        r.gyro_rad_s.y() - (z_[2] + z_[7]), r.gyro_rad_s.z() - (c * wy + z_[8]);
    Eigen::Matrix<double, 5, kN> h = Eigen::Matrix<double, 5, kN>::Zero();
    h(0, 0) = 1.0;
    h(1, 1) = 1.0;
    h(2, 0) = -c * wy;
    h(2, 3) = -s;
    h(2, 6) = 1.0;
    h(3, 2) = 1.0;
    h(3, 7) = 1.0;
    h(4, 0) = -s * wy;
    h(4, 3) = c;
    h(4, 8) = 1.0;
    const double rg = config_.gyro_noise_rad_s * config_.gyro_noise_rad_s;
    Eigen::Matrix<double, 5, 5> rm = Eigen::Matrix<double, 5, 5>::Zero();
    rm.diagonal() << rp, ry, rg, rg, rg;
    correct<5>(y, h, rm);
  } else {
    ++gate_.counters().encoder_only;
    Eigen::Matrix<double, 2, 1> y(r.pitch_rad - z_[0], r.yaw_rad - z_[1]);
    Eigen::Matrix<double, 2, kN> h = Eigen::Matrix<double, 2, kN>::Zero();
    h(0, 0) = 1.0;
    h(1, 1) = 1.0;
    Eigen::Matrix2d rm = Eigen::Matrix2d::Zero();
    rm.diagonal() << rp, ry;
    correct<2>(y, h, rm);
  }
  const Estimate e = make_estimate(r, gyro ? EstimatorMode::kKalman : EstimatorMode::kEncoderOnly);
  if (!e.valid) {
    // Numerical breakdown (not expected; a guard): start again from the next sample.
    z_.setZero();
    z_.tail<3>() = config_.gyro_bias_initial_rad_s;
    p_ = p0_;
    restart_ = true;
    ++gate_.counters().covariance_resets;
    return rejected_estimate(r, last_x_);
  }
  last_x_ = e.x;
  return e;
}

}  // namespace aero
