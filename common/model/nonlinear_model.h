#pragma once
// The nonlinear AERO model of the thesis, Eq. 18-19 with the functions of sec. 6.2.1:
//
//   J_p θ̈p       = F(V0)·D + M_py(V1) − M_rp − M_Dp(θ̇p) − m_m g sin θp − M_s(θ̇y, θp)
//   J_y(θp) θ̈y   = F(V1)·D cos θp − M_yp(V0) cos θp − M_ry − M_Dy(θ̇y)
//
//   F(V)     = a2 V² + a1 V + a0 above the root of the quadratic (≈2.46 V), 0 below
//              (dead zone), mirrored for V < 0                               Eq. 140
//   M_py(V1) = F(V1)·D,  M_yp(V0) = F(V0)·D  (cross-torque equals the thrust
//              moment, Eq. 141), scaled by a propeller change for Test 2
//   M_rp, M_ry  Coulomb friction: M_c sign(θ̇) when moving; while the joint is still it
//              matches the other moments up to M_c (stiction)                 Eq. 142
//   M_Dp = d_p θ̇p;  M_Dy = d_y θ̇y + d_y2 θ̇y|θ̇y|  (Eq. 143 made odd)
//   M_s  = c θ̇y² sin θp cos θp  (centrifugal, drives pitch to horizontal)
//   J_y(θp) = J_y0 cos^n θp     (Eq. 144, n = 1)
//   |θp| ≤ 60°: an inelastic mechanical stop.
//
// Decisions on the thesis' typos are in docs/MODEL.md.
#include "aero/model/plant_model.h"

namespace aero {

// Gains of one propeller relative to the original 8-bladed one (Test 2 actuator damage).
struct PropellerGains {
  double thrust_positive = 1.0;
  double thrust_negative = 1.0;
  double cross_torque = 1.0;
};

struct NonlinearParams {
  double j_p_kg_m2 = 0.0219;
  double j_y0_kg_m2 = 0.02255;
  double mass_moment_kg_m = 0.0031;
  double gravity_m_s2 = 9.81;
  double arm_m = 0.158;
  double thrust_a2_n_per_v2 = 0.0002661;
  double thrust_a1_n_per_v = 0.004214;
  double thrust_a0_n = -0.01192;
  double coulomb_pitch_n_m = 3.72e-4;
  double coulomb_yaw_n_m = 0.00538;
  double damping_pitch_n_m_s = 0.0023;
  double damping_yaw_n_m_s = 9.43e-4;
  double damping_yaw_quad_n_m_s2 = 3.99e-5;
  double centrifugal_kg_m2 = 0.018;
  double pitch_limit_rad = 60.0 * kPi / 180.0;
  double yaw_inertia_pitch_exponent = 1.0;
  PropellerGains pitch_motor;
  PropellerGains yaw_motor;
};

// Velocity below which a joint counts as still for stiction [rad/s].
inline constexpr double kStictionVelocity_rad_s = 1e-3;

class NonlinearModel final : public PlantModel {
 public:
  // Throws std::invalid_argument naming the parameter when one is non-physical.
  explicit NonlinearModel(const NonlinearParams& params);

  StateVector derivative(const StateVector& x, const InputVector& u) const override;
  void constrain(StateVector& x, const InputVector& u) const override;
  std::string name() const override { return "nonlinear"; }

  const NonlinearParams& params() const { return p_; }

  // Thrust of the original propeller [N], Eq. 140 with its dead zone, mirrored.
  double thrust_n(double voltage_v) const;
  // Dead-zone edge: the positive root of the thrust quadratic [V].
  double dead_zone_v() const { return dead_zone_v_; }
  double yaw_inertia_kg_m2(double pitch_rad) const;

  // Moments on each axis without friction [N m]; friction is decided from these.
  struct Moments {
    double pitch_n_m;
    double yaw_n_m;
  };
  Moments driving_moments(const StateVector& x, const InputVector& u) const;

 private:
  double motor_thrust_n(double voltage_v, const PropellerGains& gains) const;
  static double coulomb(double velocity, double driving, double limit);

  NonlinearParams p_;
  double dead_zone_v_;
};

}  // namespace aero

namespace aero {
// Voltage on both motors that holds the pitch at `pitch_rad` against gravity (static
// balance of Eq. 18: F(V)·D + M_py(V) = m_m g sin θp). The inverse of the steady-state
// pitch-voltage relation the thesis measured for its feed-forward (sec. 6.5.1).
double hover_voltage_v(const NonlinearModel& model, double pitch_rad);
}  // namespace aero
