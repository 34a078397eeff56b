#pragma once
// State estimators: sensor readings (and the applied input) → the state controllers use.
//
// Every estimator applies the same input rules (SampleGate):
//   - a sample whose k or t_ns is not after the last accepted one (duplicate, out of order)
//     is counted and skipped: never integrated twice;
//   - a sample with a non-finite value the estimator uses is counted, resets the filter's
//     confidence (its covariance), and is not integrated;
//   - both give an Estimate with valid = false and mode kInvalid: not published as state.
// By config: make_estimator (config/estimator_loader.h).
#include <cstdint>
#include <string>

#include "aero/estimation/sensor_reading.h"

namespace aero {

enum class EstimatorMode : std::uint8_t {
  kPassthrough = 0,       // encoder angles, gyro rates
  kKalman = 1,            // encoders + gyro + input fused
  kEncoderOnly = 2,       // Kalman without the gyro
  kFiniteDifference = 3,  // encoder angles, rates by differences (the baseline)
  kInvalid = 255,         // no valid estimate (bad or repeated input); nothing is published
};

const char* to_string(EstimatorMode mode);

struct Estimate {
  std::uint64_t k = 0;
  std::int64_t t_ns = 0;
  StateVector x = StateVector::Zero();
  double quality = 0.0;  // trace of the covariance of x [rad², (rad/s)²]; 0 when not estimated
  EstimatorMode mode = EstimatorMode::kPassthrough;
  bool valid = true;
};

// What an estimator saw, for the service to log (never logged in the core).
struct EstimatorCounters {
  std::uint64_t accepted = 0;
  std::uint64_t duplicates = 0;    // same k or same t_ns as the last accepted sample
  std::uint64_t out_of_order = 0;  // k or t_ns before the last accepted sample
  std::uint64_t non_finite = 0;    // a non-finite value in a used field
  std::uint64_t covariance_resets = 0;
  std::uint64_t gaps = 0;          // accepted after a gap longer than the estimator allows
  std::uint64_t encoder_only = 0;  // accepted samples estimated without the gyro
};

class StateEstimator {
 public:
  virtual ~StateEstimator() = default;
  // One sample. Real-time safe: no allocation, no I/O, never throws.
  virtual Estimate update(const SensorReading& reading) = 0;
  // Back to the state right after construction (counters included).
  virtual void reset() = 0;
  virtual std::string name() const = 0;
  virtual EstimatorCounters counters() const { return {}; }
};

enum class SampleVerdict : std::uint8_t { kFirst, kNext, kDuplicate, kOutOfOrder, kNonFinite };

// The ordering and finiteness rules shared by all estimators.
class SampleGate {
 public:
  // Classifies a reading and counts it. `uses_gyro`: the gyro values are checked too.
  // kFirst/kNext advance the time base; dt_s() is then the time since the previous one.
  SampleVerdict check(const SensorReading& r, bool uses_gyro);
  double dt_s() const { return dt_s_; }
  EstimatorCounters& counters() { return counters_; }
  const EstimatorCounters& counters() const { return counters_; }
  void reset() { *this = SampleGate(); }

 private:
  bool started_ = false;
  std::uint64_t last_k_ = 0;
  std::int64_t last_t_ns_ = 0;
  double dt_s_ = 0.0;
  EstimatorCounters counters_;
};

// True when the fields an estimator uses are all finite.
bool is_finite(const SensorReading& r, bool uses_gyro);

// The estimate given for a sample that is skipped: marked invalid, carrying the last state.
Estimate rejected_estimate(const SensorReading& r, const StateVector& last_x);

struct PassthroughConfig {
  // Gyro calibration as sec. 6.1 does it: the mean gyro over the first calibration_s
  // seconds (the rig at rest) is the bias, subtracted afterwards. 0: no calibration.
  double gyro_calibration_s = 0.0;
  void validate() const;  // throws std::invalid_argument naming the field
};

// Angles from the encoders, pitch rate from gyro y, yaw rate from gyro x and z through the
// pitch angle (sec. 6.1):  θ̇y = −sin θp g_x + cos θp g_z. Without a gyro, rates are zero.
class PassthroughEstimator final : public StateEstimator {
 public:
  PassthroughEstimator() = default;
  explicit PassthroughEstimator(const PassthroughConfig& config);
  Estimate update(const SensorReading& r) override;
  void reset() override;
  std::string name() const override { return "passthrough"; }
  EstimatorCounters counters() const override { return gate_.counters(); }
  const Eigen::Vector3d& gyro_bias_rad_s() const { return bias_rad_s_; }

 private:
  PassthroughConfig config_;
  SampleGate gate_;
  StateVector last_x_ = StateVector::Zero();
  std::int64_t t0_ns_ = 0;
  Eigen::Vector3d bias_sum_ = Eigen::Vector3d::Zero();
  std::uint64_t bias_samples_ = 0;
  Eigen::Vector3d bias_rad_s_ = Eigen::Vector3d::Zero();
};

// The baseline: encoder angles, rates by the backward difference of the encoder angles,
//   θ̇_k = (θ_enc,k − θ_enc,k−1) / Δt_k   (0 at the first sample; the gyro is not used).
class FiniteDifferenceEstimator final : public StateEstimator {
 public:
  Estimate update(const SensorReading& r) override;
  void reset() override;
  std::string name() const override { return "finite_difference"; }
  EstimatorCounters counters() const override { return gate_.counters(); }

 private:
  SampleGate gate_;
  StateVector last_x_ = StateVector::Zero();
};

}  // namespace aero
