#pragma once
// The sensors of the original Quanser AERO as the simulated plant publishes them (thesis
// sec. 4 and 6.1):
//
//   encoders  θ_enc = q · floor((θ − θ_start)/q + 1/2),  q = 2π / counts_per_rev
//             pitch 2048, yaw 4096 counts/rev; relative to the position at the first
//             measurement (the AERO's zero is its start position); 0 counts: not quantised.
//   gyro      g_k = ω_body(x_k) + b_k + σ_g n_k          (3 axes, pitch-body frame, Fig. 8)
//             b_k = b_{k−1} + σ_b √Δt_k m_k             (bias: a random walk)
//             ω_body = (−sin θp θ̇y, θ̇p, cos θp θ̇y)      (body_rates_rad_s)
//             n_k, m_k independent N(0, I₃) from one seeded GaussianStream.
//
// Same config and seed → the same readings bit for bit (lockstep runs stay deterministic).
// Motor currents are not modelled (SensorReading has no field for them).
#include <Eigen/Core>
#include <cstdint>

#include "aero/estimation/gaussian.h"
#include "aero/estimation/sensor_model.h"

namespace aero {

struct AeroSensorConfig {
  std::uint32_t pitch_counts_per_rev = 0;  // 0: not quantised
  std::uint32_t yaw_counts_per_rev = 0;
  bool gyro_present = true;
  double gyro_noise_rad_s = 0.0;             // σ_g, white noise std per sample
  double gyro_bias_walk_rad_s_sqrt_s = 0.0;  // σ_b, bias random walk
  Eigen::Vector3d gyro_bias_initial_rad_s = Eigen::Vector3d::Zero();  // b_0 (x, y, z)
  std::uint64_t seed = 1;

  // Throws std::invalid_argument naming the field when a value is negative or not finite.
  void validate() const;
};

// Quantisation step of an encoder [rad]; 0 when counts_per_rev is 0.
double encoder_step_rad(std::uint32_t counts_per_rev);
// θ rounded to the nearest count (ties upward), or θ itself when step_rad is 0.
double quantise_rad(double angle_rad, double step_rad);

class AeroSensors final : public SensorModel {
 public:
  explicit AeroSensors(const AeroSensorConfig& config);

  // No allocation.
  SensorReading measure(std::uint64_t k, std::int64_t t_ns, const StateVector& x,
                        const InputVector& applied) override;
  // Forgets the start position, puts the bias back to b_0 and reseeds.
  void reset() override;

  const AeroSensorConfig& config() const { return config_; }
  // Simulation truth: the gyro bias of the last reading [rad/s].
  const Eigen::Vector3d& gyro_bias_rad_s() const { return bias_rad_s_; }
  double pitch_step_rad() const { return pitch_step_rad_; }
  double yaw_step_rad() const { return yaw_step_rad_; }

 private:
  AeroSensorConfig config_;
  double pitch_step_rad_;
  double yaw_step_rad_;
  GaussianStream noise_;
  Eigen::Vector3d bias_rad_s_;
  bool started_ = false;
  double pitch_start_rad_ = 0.0;
  double yaw_start_rad_ = 0.0;
  std::int64_t last_t_ns_ = 0;
};

}  // namespace aero
