#include "aero/model/nonlinear_model.h"

#include <cmath>
#include <stdexcept>

namespace aero {
namespace {

void require_positive(double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("nonlinear model: ") + name + " must be > 0");
  }
}

void require_non_negative(double value, const char* name) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("nonlinear model: ") + name + " must be >= 0");
  }
}

}  // namespace

NonlinearModel::NonlinearModel(const NonlinearParams& params) : p_(params) {
  require_positive(p_.j_p_kg_m2, "j_p_kg_m2");
  require_positive(p_.j_y0_kg_m2, "j_y0_kg_m2");
  require_non_negative(p_.mass_moment_kg_m, "mass_moment_kg_m");
  require_positive(p_.arm_m, "arm_m");
  require_non_negative(p_.coulomb_pitch_n_m, "coulomb_pitch_n_m");
  require_non_negative(p_.coulomb_yaw_n_m, "coulomb_yaw_n_m");
  require_non_negative(p_.damping_pitch_n_m_s, "damping_pitch_n_m_s");
  require_non_negative(p_.damping_yaw_n_m_s, "damping_yaw_n_m_s");
  require_non_negative(p_.damping_yaw_quad_n_m_s2, "damping_yaw_quad_n_m_s2");
  require_non_negative(p_.centrifugal_kg_m2, "centrifugal_kg_m2");
  require_positive(p_.pitch_limit_rad, "pitch_limit_rad");
  if (p_.pitch_limit_rad >= kPi / 2) {
    throw std::invalid_argument("nonlinear model: pitch_limit_rad must be below 90 deg");
  }
  const double a2 = p_.thrust_a2_n_per_v2, a1 = p_.thrust_a1_n_per_v, a0 = p_.thrust_a0_n;
  if (a0 > 0.0) {
    throw std::invalid_argument("nonlinear model: thrust a0_n must be <= 0 (no thrust at 0 V)");
  }
  if (a2 == 0.0) {
    require_positive(a1, "thrust a1_n_per_v (with a2 = 0)");
    dead_zone_v_ = -a0 / a1;
  } else {
    const double disc = a1 * a1 - 4.0 * a2 * a0;
    if (disc < 0.0) throw std::invalid_argument("nonlinear model: thrust curve has no root");
    dead_zone_v_ = (-a1 + std::sqrt(disc)) / (2.0 * a2);
  }
}

double NonlinearModel::thrust_n(double voltage_v) const {
  const double v = std::abs(voltage_v);
  if (v <= dead_zone_v_) return 0.0;
  const double f = (p_.thrust_a2_n_per_v2 * v + p_.thrust_a1_n_per_v) * v + p_.thrust_a0_n;
  return std::copysign(f, voltage_v);
}

double NonlinearModel::motor_thrust_n(double voltage_v, const PropellerGains& gains) const {
  const double f = thrust_n(voltage_v);
  return f * (voltage_v >= 0.0 ? gains.thrust_positive : gains.thrust_negative);
}

double NonlinearModel::yaw_inertia_kg_m2(double pitch_rad) const {
  return p_.j_y0_kg_m2 * std::pow(std::cos(pitch_rad), p_.yaw_inertia_pitch_exponent);
}

NonlinearModel::Moments NonlinearModel::driving_moments(const StateVector& x,
                                                        const InputVector& u) const {
  const double pitch = x[kPitch], pitch_rate = x[kPitchRate], yaw_rate = x[kYawRate];
  const double d = p_.arm_m;
  const double c = std::cos(pitch), s = std::sin(pitch);
  // Cross-torque: the same curve as the thrust moment (Eq. 141), scaled per propeller.
  const double cross_from_v1 = thrust_n(u[kV1]) * d * p_.yaw_motor.cross_torque;
  const double cross_from_v0 = thrust_n(u[kV0]) * d * p_.pitch_motor.cross_torque;
  Moments m;
  m.pitch_n_m = motor_thrust_n(u[kV0], p_.pitch_motor) * d + cross_from_v1 -
                p_.damping_pitch_n_m_s * pitch_rate - p_.mass_moment_kg_m * p_.gravity_m_s2 * s -
                p_.centrifugal_kg_m2 * yaw_rate * yaw_rate * s * c;
  m.yaw_n_m = motor_thrust_n(u[kV1], p_.yaw_motor) * d * c - cross_from_v0 * c -
              p_.damping_yaw_n_m_s * yaw_rate -
              p_.damping_yaw_quad_n_m_s2 * yaw_rate * std::abs(yaw_rate);
  return m;
}

// Coulomb friction moment opposing the motion; while still, it holds up to `limit`.
double NonlinearModel::coulomb(double velocity, double driving, double limit) {
  if (std::abs(velocity) > kStictionVelocity_rad_s) return std::copysign(limit, velocity);
  if (std::abs(driving) <= limit) return driving;
  return std::copysign(limit, driving);
}

StateVector NonlinearModel::derivative(const StateVector& x, const InputVector& u) const {
  const Moments m = driving_moments(x, u);
  double pitch_acc =
      (m.pitch_n_m - coulomb(x[kPitchRate], m.pitch_n_m, p_.coulomb_pitch_n_m)) / p_.j_p_kg_m2;
  const double yaw_acc = (m.yaw_n_m - coulomb(x[kYawRate], m.yaw_n_m, p_.coulomb_yaw_n_m)) /
                         yaw_inertia_kg_m2(x[kPitch]);
  // On a stop, the structure takes whatever pushes further into it.
  if ((x[kPitch] >= p_.pitch_limit_rad && pitch_acc > 0.0 && x[kPitchRate] >= 0.0) ||
      (x[kPitch] <= -p_.pitch_limit_rad && pitch_acc < 0.0 && x[kPitchRate] <= 0.0)) {
    pitch_acc = 0.0;
  }
  StateVector dx;
  dx << x[kPitchRate], x[kYawRate], pitch_acc, yaw_acc;
  return dx;
}

void NonlinearModel::constrain(StateVector& x, const InputVector& u) const {
  // Inelastic stop: the pitch body stays on the stop and loses its velocity into it.
  if (x[kPitch] > p_.pitch_limit_rad) {
    x[kPitch] = p_.pitch_limit_rad;
    x[kPitchRate] = std::min(x[kPitchRate], 0.0);
  } else if (x[kPitch] < -p_.pitch_limit_rad) {
    x[kPitch] = -p_.pitch_limit_rad;
    x[kPitchRate] = std::max(x[kPitchRate], 0.0);
  }
  // Stiction: a joint that has (nearly) stopped stays stopped while friction can hold it.
  const Moments m = driving_moments(x, u);
  if (std::abs(x[kPitchRate]) <= kStictionVelocity_rad_s &&
      std::abs(m.pitch_n_m) <= p_.coulomb_pitch_n_m) {
    x[kPitchRate] = 0.0;
  }
  if (std::abs(x[kYawRate]) <= kStictionVelocity_rad_s &&
      std::abs(m.yaw_n_m) <= p_.coulomb_yaw_n_m) {
    x[kYawRate] = 0.0;
  }
}

}  // namespace aero

namespace aero {

double hover_voltage_v(const NonlinearModel& model, double pitch_rad) {
  const NonlinearParams& p = model.params();
  const double torque_n_m = p.mass_moment_kg_m * p.gravity_m_s2 * std::sin(pitch_rad);
  const double force_n = std::abs(torque_n_m) / (2.0 * p.arm_m);
  if (force_n == 0.0) return 0.0;
  const double a2 = p.thrust_a2_n_per_v2, a1 = p.thrust_a1_n_per_v, a0 = p.thrust_a0_n - force_n;
  const double v = a2 == 0.0 ? -a0 / a1 : (-a1 + std::sqrt(a1 * a1 - 4.0 * a2 * a0)) / (2.0 * a2);
  return std::copysign(v, pitch_rad);
}

}  // namespace aero
