#pragma once
// What the AERO's sensors give in one period (the core form of the aero/sensors sample).
#include <Eigen/Core>
#include <cstdint>

#include "aero/model/types.h"

namespace aero {

struct SensorReading {
  std::uint64_t k = 0;
  std::int64_t t_ns = 0;
  double pitch_rad = 0.0;  // encoder, relative to the start position
  double yaw_rad = 0.0;
  bool has_gyro = true;
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();  // pitch-body frame x, y, z
  InputVector applied = InputVector::Zero();             // voltages of the previous period
};

// Body rates of the gyro on the pitch body for a given joint state (sec. 4, Fig. 8): the
// body y axis is the pitch axis; rotating about the vertical yaw axis, seen in the body
// frame pitched by θp, gives x = −sin θp θ̇y, z = cos θp θ̇y.
inline Eigen::Vector3d body_rates_rad_s(const StateVector& x) {
  const double s = std::sin(x[kPitch]), c = std::cos(x[kPitch]);
  return {-s * x[kYawRate], x[kPitchRate], c * x[kYawRate]};
}

// The inverse, as sec. 6.1 recovers the yaw rate from gyro x and z through the pitch angle.
inline double yaw_rate_from_gyro_rad_s(const Eigen::Vector3d& gyro, double pitch_rad) {
  return -std::sin(pitch_rad) * gyro.x() + std::cos(pitch_rad) * gyro.z();
}

}  // namespace aero
