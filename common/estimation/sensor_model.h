#pragma once
// The simulated AERO's sensors: encoders and gyro computed from the true state.
// IdealSensors: no quantisation, no noise. AeroSensors (aero_sensors.h): the real ones.
// By config: make_sensor_model (config/sensor_loader.h).
#include "aero/estimation/sensor_reading.h"

namespace aero {

class SensorModel {
 public:
  virtual ~SensorModel() = default;
  virtual SensorReading measure(std::uint64_t k, std::int64_t t_ns, const StateVector& x,
                                const InputVector& applied) = 0;
  // Back to the state right after construction (start position, bias, random streams).
  virtual void reset() {}
};

class IdealSensors final : public SensorModel {
 public:
  SensorReading measure(std::uint64_t k, std::int64_t t_ns, const StateVector& x,
                        const InputVector& applied) override {
    SensorReading r;
    r.k = k;
    r.t_ns = t_ns;
    r.pitch_rad = x[kPitch];
    r.yaw_rad = x[kYaw];
    r.gyro_rad_s = body_rates_rad_s(x);
    r.applied = applied;
    return r;
  }
};

}  // namespace aero
