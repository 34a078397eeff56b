#pragma once
// Kalman filter of the AERO: the linear design model (Eq. 158) for the motion, the encoders
// and the body-frame gyro as measurements, the applied voltages as the known input.
// Why linear dynamics and not an EKF on the nonlinear model: docs/ESTIMATION.md.
//
// State (9):  z = (θp, θy, θ̇p, θ̇y, d_p, d_y, b_x, b_y, b_z)
//   θ̇  = ω
//   ω̇  = A₂ x + B₂ u + d + w_a        rows 3-4 of Eq. 158 (x = z₀..₃), w_a white, PSD σ_a²
//   ḋ  = w_d                          d: acceleration the design model misses (gravity,
//                                     friction, dead zone, another rig), random walk σ_d²
//   ḃ  = w_b                          gyro bias, random walk σ_b² (as the sensor model)
// Discrete (ZOH, u held over [t_{k−1}, t_k), the applied voltages of SensorReading):
//   z⁻ = Φ z + Γ u,  P⁻ = Φ P Φᵀ + Q_d,
//   Q_d = Q_c Δt + (F Q_c + Q_c Fᵀ) Δt²/2 + F Q_c Fᵀ Δt³/3     (Van Loan to O(Δt⁴))
// Measurements (one joint update, Joseph form):
//   encoders  y = (θp, θy) + v,  R = (c q)², q the quantisation step (c = 1/√12: uniform)
//   gyro      y = (−sin θp θ̇y + b_x, θ̇p + b_y, cos θp θ̇y + b_z) + n,  R = σ_g² I
//             (the body rates of sec. 4, Fig. 8; the Jacobian at z⁻: an extended update)
// Without a gyro (not configured, or has_gyro false) only the encoders update: mode
// kEncoderOnly. quality = trace of the covariance of (θp, θy, θ̇p, θ̇y).
#include <Eigen/Core>

#include "aero/estimation/estimator.h"
#include "aero/model/plant_params.h"

namespace aero {

struct KalmanConfig {
  SystemMatrix a = SystemMatrix::Zero();  // design model, continuous time
  InputMatrix b = InputMatrix::Zero();
  bool use_gyro = true;
  double pitch_step_rad = 2.0 * kPi / 2048.0;  // encoder quantisation step
  double yaw_step_rad = 2.0 * kPi / 4096.0;
  double gyro_noise_rad_s = 0.01;                                     // σ_g per sample
  double gyro_bias_walk_rad_s_sqrt_s = 5e-5;                          // σ_b
  Eigen::Vector3d gyro_bias_initial_rad_s = Eigen::Vector3d::Zero();  // prior mean
  double gyro_bias_initial_std_rad_s = 0.02;
  double accel_noise_rad_s2_sqrt_s = 0.03;      // σ_a
  double disturbance_walk_rad_s2_sqrt_s = 0.3;  // σ_d [rad/s² per √s]
  double initial_rate_std_rad_s = 0.5;
  double initial_disturbance_std_rad_s2 = 1.0;
  double max_gap_s = 0.5;  // a longer pause between samples restarts the filter
  // Encoder noise std in quantisation steps (R = (c q)²); 1/√12 for uniform rounding.
  double encoder_noise_counts = 0.2886751345948129;

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

class KalmanEstimator final : public StateEstimator {
 public:
  static constexpr int kN = 9;
  using StateZ = Eigen::Matrix<double, kN, 1>;
  using Covariance = Eigen::Matrix<double, kN, kN>;

  explicit KalmanEstimator(const KalmanConfig& config);

  Estimate update(const SensorReading& r) override;  // no allocation
  void reset() override;
  std::string name() const override { return "kalman"; }
  EstimatorCounters counters() const override { return gate_.counters(); }

  const KalmanConfig& config() const { return config_; }
  const StateZ& state() const { return z_; }
  const Covariance& covariance() const { return p_; }
  Eigen::Vector3d gyro_bias_rad_s() const { return z_.tail<3>(); }
  Eigen::Vector2d disturbance_rad_s2() const { return z_.segment<2>(4); }

 private:
  double encoder_variance(double step_rad) const;
  void initialise(const SensorReading& r);
  void set_period(double dt_s);
  void predict(const InputVector& u);
  template <int M>
  void correct(const Eigen::Matrix<double, M, 1>& innovation, const Eigen::Matrix<double, M, kN>& h,
               const Eigen::Matrix<double, M, M>& r);
  Estimate make_estimate(const SensorReading& r, EstimatorMode mode) const;

  KalmanConfig config_;
  Covariance f_;                    // continuous-time system matrix of z
  Eigen::Matrix<double, kN, 2> g_;  // input matrix of z
  Covariance qc_;                   // continuous process noise PSD
  Covariance p0_;
  // Discretisation for the last Δt (recomputed only when Δt changes).
  double dt_s_ = -1.0;
  Covariance phi_;
  Eigen::Matrix<double, kN, 2> gamma_;
  Covariance qd_;

  SampleGate gate_;
  StateZ z_ = StateZ::Zero();
  Covariance p_;
  StateVector last_x_ = StateVector::Zero();
  bool restart_ = false;
};

}  // namespace aero
