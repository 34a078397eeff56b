#include "aero/estimation/aero_sensors.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace aero {
namespace {

void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("AeroSensorConfig: ") + field + " " + what);
}

}  // namespace

void AeroSensorConfig::validate() const {
  require(std::isfinite(gyro_noise_rad_s) && gyro_noise_rad_s >= 0.0, "gyro_noise_rad_s",
          "must be finite and >= 0");
  require(std::isfinite(gyro_bias_walk_rad_s_sqrt_s) && gyro_bias_walk_rad_s_sqrt_s >= 0.0,
          "gyro_bias_walk_rad_s_sqrt_s", "must be finite and >= 0");
  require(gyro_bias_initial_rad_s.allFinite(), "gyro_bias_initial_rad_s", "must be finite");
}

double encoder_step_rad(std::uint32_t counts_per_rev) {
  return counts_per_rev == 0 ? 0.0 : 2.0 * kPi / static_cast<double>(counts_per_rev);
}

double quantise_rad(double angle_rad, double step_rad) {
  if (step_rad == 0.0) return angle_rad;
  return step_rad * std::floor(angle_rad / step_rad + 0.5);
}

AeroSensors::AeroSensors(const AeroSensorConfig& config)
    : config_(config),
      pitch_step_rad_(encoder_step_rad(config.pitch_counts_per_rev)),
      yaw_step_rad_(encoder_step_rad(config.yaw_counts_per_rev)),
      noise_(config.seed),
      bias_rad_s_(config.gyro_bias_initial_rad_s) {
  config_.validate();
}

void AeroSensors::reset() {
  noise_.reseed(config_.seed);
  bias_rad_s_ = config_.gyro_bias_initial_rad_s;
  started_ = false;
}

SensorReading AeroSensors::measure(std::uint64_t k, std::int64_t t_ns, const StateVector& x,
                                   const InputVector& applied) {
  double dt_s = 0.0;
  if (!started_) {
    started_ = true;
    pitch_start_rad_ = x[kPitch];
    yaw_start_rad_ = x[kYaw];
  } else if (t_ns > last_t_ns_) {
    dt_s = static_cast<double>(t_ns - last_t_ns_) * 1e-9;
  }
  last_t_ns_ = t_ns;

  SensorReading r;
  r.k = k;
  r.t_ns = t_ns;
  r.pitch_rad = quantise_rad(x[kPitch] - pitch_start_rad_, pitch_step_rad_);
  r.yaw_rad = quantise_rad(x[kYaw] - yaw_start_rad_, yaw_step_rad_);
  r.applied = applied;
  r.has_gyro = config_.gyro_present;
  if (r.has_gyro) {
    const double walk = config_.gyro_bias_walk_rad_s_sqrt_s * std::sqrt(dt_s);
    for (int i = 0; i < 3; ++i) bias_rad_s_[i] += walk * noise_.next();
    const Eigen::Vector3d ideal = body_rates_rad_s(x);
    for (int i = 0; i < 3; ++i) {
      r.gyro_rad_s[i] = ideal[i] + bias_rad_s_[i] + config_.gyro_noise_rad_s * noise_.next();
    }
  }
  return r;
}

}  // namespace aero
