#include "aero/estimation/estimator.h"

#include <cmath>
#include <stdexcept>

namespace aero {

const char* to_string(EstimatorMode mode) {
  switch (mode) {
    case EstimatorMode::kPassthrough:
      return "passthrough";
    case EstimatorMode::kKalman:
      return "kalman";
    case EstimatorMode::kEncoderOnly:
      return "encoder_only";
    case EstimatorMode::kFiniteDifference:
      return "finite_difference";
    case EstimatorMode::kInvalid:
      return "invalid";
  }
  return "unknown";
}

bool is_finite(const SensorReading& r, bool uses_gyro) {
  return std::isfinite(r.pitch_rad) && std::isfinite(r.yaw_rad) && r.applied.allFinite() &&
         (!uses_gyro || !r.has_gyro || r.gyro_rad_s.allFinite());
}

SampleVerdict SampleGate::check(const SensorReading& r, bool uses_gyro) {
  if (started_) {
    if (r.k == last_k_ || r.t_ns == last_t_ns_) {
      ++counters_.duplicates;
      return SampleVerdict::kDuplicate;
    }
    if (r.k < last_k_ || r.t_ns < last_t_ns_) {
      ++counters_.out_of_order;
      return SampleVerdict::kOutOfOrder;
    }
  }
  if (!is_finite(r, uses_gyro)) {
    ++counters_.non_finite;
    return SampleVerdict::kNonFinite;
  }
  ++counters_.accepted;
  const bool first = !started_;
  dt_s_ = first ? 0.0 : static_cast<double>(r.t_ns - last_t_ns_) * 1e-9;
  started_ = true;
  last_k_ = r.k;
  last_t_ns_ = r.t_ns;
  return first ? SampleVerdict::kFirst : SampleVerdict::kNext;
}

Estimate rejected_estimate(const SensorReading& r, const StateVector& last_x) {
  Estimate e;
  e.k = r.k;
  e.t_ns = r.t_ns;
  e.x = last_x;
  e.mode = EstimatorMode::kInvalid;
  e.valid = false;
  return e;
}

void PassthroughConfig::validate() const {
  if (!std::isfinite(gyro_calibration_s) || gyro_calibration_s < 0.0) {
    throw std::invalid_argument("PassthroughConfig: gyro_calibration_s must be finite and >= 0");
  }
}

PassthroughEstimator::PassthroughEstimator(const PassthroughConfig& config) : config_(config) {
  config_.validate();
}

void PassthroughEstimator::reset() {
  gate_.reset();
  last_x_.setZero();
  bias_sum_.setZero();
  bias_samples_ = 0;
  bias_rad_s_.setZero();
}

Estimate PassthroughEstimator::update(const SensorReading& r) {
  const SampleVerdict v = gate_.check(r, true);
  if (v != SampleVerdict::kFirst && v != SampleVerdict::kNext) return rejected_estimate(r, last_x_);
  if (v == SampleVerdict::kFirst) t0_ns_ = r.t_ns;
  if (r.has_gyro && static_cast<double>(r.t_ns - t0_ns_) * 1e-9 < config_.gyro_calibration_s) {
    bias_sum_ += r.gyro_rad_s;
    ++bias_samples_;
    bias_rad_s_ = bias_sum_ / static_cast<double>(bias_samples_);
  }
  Estimate e;
  e.k = r.k;
  e.t_ns = r.t_ns;
  const Eigen::Vector3d g = r.gyro_rad_s - bias_rad_s_;
  e.x << r.pitch_rad, r.yaw_rad, r.has_gyro ? g.y() : 0.0,
      r.has_gyro ? yaw_rate_from_gyro_rad_s(g, r.pitch_rad) : 0.0;
  e.mode = EstimatorMode::kPassthrough;
  if (!r.has_gyro) ++gate_.counters().encoder_only;
  last_x_ = e.x;
  return e;
}

void FiniteDifferenceEstimator::reset() {
  gate_.reset();
  last_x_.setZero();
}

Estimate FiniteDifferenceEstimator::update(const SensorReading& r) {
  const SampleVerdict v = gate_.check(r, false);
  if (v != SampleVerdict::kFirst && v != SampleVerdict::kNext) return rejected_estimate(r, last_x_);
  Estimate e;
  e.k = r.k;
  e.t_ns = r.t_ns;
  e.x[kPitch] = r.pitch_rad;
  e.x[kYaw] = r.yaw_rad;
  if (v == SampleVerdict::kNext) {
    e.x[kPitchRate] = (r.pitch_rad - last_x_[kPitch]) / gate_.dt_s();
    e.x[kYawRate] = (r.yaw_rad - last_x_[kYaw]) / gate_.dt_s();
  }
  e.mode = EstimatorMode::kFiniteDifference;
  ++gate_.counters().encoder_only;
  last_x_ = e.x;
  return e;
}

}  // namespace aero
