#include "aero/model/plant_model.h"

#include <cmath>
#include <stdexcept>

namespace aero {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("plant model: " + what);
}

void require_positive(double value, const std::string& name) {
  if (!(value > 0.0) || !std::isfinite(value)) fail(name + " must be > 0");
}

void require_non_negative(double value, const std::string& name) {
  if (!(value >= 0.0) || !std::isfinite(value)) fail(name + " must be >= 0");
}

void require_finite(double value, const std::string& name) {
  if (!std::isfinite(value)) fail(name + " must be finite");
}

// Eq. 140's positive root: no thrust below it.
double thrust_root_v(const ThrustCurve& t) {
  if (t.a0_n > 0.0) fail("thrust a0_n must be <= 0 (no thrust at 0 V)");
  if (t.a2_n_per_v2 == 0.0) {
    require_positive(t.a1_n_per_v, "thrust a1_n_per_v (with a2 = 0)");
    return -t.a0_n / t.a1_n_per_v;
  }
  const double disc = t.a1_n_per_v * t.a1_n_per_v - 4.0 * t.a2_n_per_v2 * t.a0_n;
  if (disc < 0.0) fail("thrust curve has no root");
  return (-t.a1_n_per_v + std::sqrt(disc)) / (2.0 * t.a2_n_per_v2);
}

double dead_zone(double u, double d) { return u > d ? u - d : (u < -d ? u + d : 0.0); }

}  // namespace

PlantModel::PlantModel(PlantParams params, std::string name, HeldAxes held)
    : p_(std::move(params)), name_(std::move(name)), held_(held) {
  validate();
  if (p_.body == BodyKind::kRigid) dead_zone_v_ = thrust_root_v(p_.rigid.thrust);
  for (int a = 0; a < 2; ++a) {
    const FrictionParams& f = p_.friction[a];
    stribeck_[a] = f.breakaway > f.coulomb && f.stribeck_velocity_rad_s > 0.0;
  }
}

std::shared_ptr<const PlantModel> PlantModel::linear(const SystemMatrix& a, const InputMatrix& b,
                                                     std::string name) {
  return std::make_shared<PlantModel>(linear_params(a, b), std::move(name));
}

void PlantModel::validate() const {
  const bool rigid = p_.body == BodyKind::kRigid;
  if (rigid) {
    const RigidBodyParams& r = p_.rigid;
    require_positive(r.j_p_kg_m2, "j_p_kg_m2");
    require_positive(r.j_y0_kg_m2, "j_y0_kg_m2");
    require_non_negative(r.mass_moment_kg_m, "mass_moment_kg_m");
    require_positive(r.arm_m, "arm_m");
    require_non_negative(r.centrifugal_kg_m2, "centrifugal_kg_m2");
    require_finite(r.gravity_m_s2, "gravity_m_s2");
    require_finite(r.yaw_inertia_pitch_exponent, "yaw_inertia_pitch_exponent");
    if (r.inertia_coupling && !(r.centrifugal_kg_m2 < r.j_y0_kg_m2)) {
      fail(
          "centrifugal_kg_m2 must be below j_y0_kg_m2 with inertia_coupling (the yaw inertia "
          "J_y0 - c sin^2 pitch stays positive)");
    }
  } else {
    const LinearBodyParams& l = p_.linear;
    if (!l.a.allFinite() || !l.b.allFinite()) fail("linear A and B must be finite");
    require_finite(l.gravity_sine_rad_s2, "gravity_sine");
    require_non_negative(l.centrifugal_gain, "centrifugal_gain");
    require_finite(l.yaw_inertia_pitch_exponent, "yaw_inertia_pitch exponent");
  }
  require_non_negative(p_.pitch_limit_rad, "pitch_limit_rad");
  if (p_.pitch_limit_rad >= kPi / 2) fail("pitch_limit_rad must be below 90 deg");
  require_finite(p_.sensor_offset_rad, "sensor_offset offset_rad");
  static const char* const kAxis[2] = {"pitch", "yaw"};
  for (int a = 0; a < 2; ++a) {
    const FrictionParams& f = p_.friction[a];
    const std::string axis = kAxis[a];
    require_non_negative(f.coulomb, "coulomb_" + axis);
    require_non_negative(f.viscous, "damping_" + axis);
    require_non_negative(f.quadratic, "quadratic damping " + axis);
    require_non_negative(f.breakaway, "stribeck_friction " + axis + " breakaway");
    require_non_negative(f.stribeck_velocity_rad_s, "stribeck_friction " + axis + " velocity");
  }
  for (int m = 0; m < 2; ++m) {
    const MotorParams& mp = p_.motor[m];
    const std::string motor = m == 0 ? "v0" : "v1";
    require_non_negative(mp.thrust_gain_positive, "thrust_gain_positive of " + motor);
    require_non_negative(mp.thrust_gain_negative, "thrust_gain_negative of " + motor);
    require_finite(mp.cross_torque_gain, "cross_torque_gain of " + motor);
    require_non_negative(mp.delay_s, "input_delay " + motor + " delay_s");
    require_positive(mp.speed_gain_rad_s_v, "speed_gain_rad_s_v of " + motor);
    if (mp.lag) require_positive(mp.time_constant_s, "motor_lag " + motor + " time_constant_s");
    if (mp.reaction && !mp.lag) fail("rotor_reaction " + motor + " needs motor_lag " + motor);
    require_non_negative(mp.rotor_inertia_kg_m2, "rotor_reaction " + motor + " inertia_kg_m2");
    require_non_negative(mp.inflow_s_rad, "thrust_inflow " + motor + " inflow_s_rad");
    require_non_negative(mp.dead_zone_v, "dead_zone " + motor + " dead_zone_v");
    require_non_negative(mp.yaw_friction_gain, "thrust_friction " + motor + " gain");
    if (!rigid && mp.yaw_friction_gain != 0.0) {
      fail("thrust_friction " + motor + " needs the rigid body (a thrust)");
    }
    require_finite(mp.quadratic_gain_1_v, "quadratic_thrust " + motor + " quad_gain_1_v");
    if (rigid && (mp.dead_zone_v != 0.0 || mp.quadratic_gain_1_v != 0.0)) {
      fail("dead_zone and quadratic_thrust " + motor +
           " are parts of a linear model (the rigid body's thrust curve, Eq. 140, has both)");
    }
    if (!rigid && (mp.reaction || mp.inflow)) {
      fail("rotor_reaction and thrust_inflow " + motor +
           " need the rigid body (a rotor inertia and a thrust)");
    }
  }
}

int PlantModel::delay_periods(int motor, double period_s) const {
  return static_cast<int>(std::lround(p_.motor[motor].delay_s / period_s));
}

double PlantModel::thrust_n(double voltage_v) const {
  const double v = std::abs(voltage_v);
  if (v <= dead_zone_v_) return 0.0;
  const ThrustCurve& t = p_.rigid.thrust;
  const double f = (t.a2_n_per_v2 * v + t.a1_n_per_v) * v + t.a0_n;
  return std::copysign(f, voltage_v);
}

double PlantModel::yaw_inertia_kg_m2(double pitch_rad) const {
  const RigidBodyParams& b = p_.rigid;
  if (b.inertia_coupling) {
    const double s = std::sin(pitch_rad);
    return b.j_y0_kg_m2 - b.centrifugal_kg_m2 * s * s;
  }
  return b.j_y0_kg_m2 * std::pow(std::cos(pitch_rad), b.yaw_inertia_pitch_exponent);
}

double PlantModel::rotor_speed_rad_s(const ModelState& s, int motor, double v_v) const {
  const MotorParams& m = p_.motor[motor];
  return m.lag ? s[kRotor0 + motor] : m.speed_gain_rad_s_v * v_v;
}

PlantModel::Moments PlantModel::moments(const ModelState& s, const InputVector& v_v) const {
  double e[2] = {v_v[kV0], v_v[kV1]}, dw[2] = {0.0, 0.0};
  for (int m = 0; m < 2; ++m) {
    const MotorParams& mp = p_.motor[m];
    if (!mp.lag) continue;
    const double w = s[kRotor0 + m];
    dw[m] = (mp.speed_gain_rad_s_v * v_v[m] - w) / mp.time_constant_s;
    e[m] = w / mp.speed_gain_rad_s_v;
  }
  Moments mo = p_.body == BodyKind::kRigid ? rigid_moments(s, e, dw) : linear_moments(s, e);
  mo.rotor_acc[0] = dw[0];
  mo.rotor_acc[1] = dw[1];
  return mo;
}

PlantModel::Moments PlantModel::rigid_moments(const ModelState& s, const double e[2],
                                              const double dw[2]) const {
  const RigidBodyParams& b = p_.rigid;
  const MotorParams& m0 = p_.motor[0];
  const MotorParams& m1 = p_.motor[1];
  double f0 = thrust_n(e[0]), f1 = thrust_n(e[1]);
  // Inflow: the main rotor moves along its axis when the pitch turns, the tail rotor when the
  // yaw turns; moving with the thrust lowers it, and the drag torque with it.
  if (m0.inflow) {
    const double loss = m0.inflow_s_rad * s[kPitchRate] * (f0 >= 0.0 ? 1.0 : -1.0);
    f0 *= std::max(0.0, 1.0 - loss);
  }
  if (m1.inflow) {
    const double loss = m1.inflow_s_rad * s[kYawRate] * (f1 >= 0.0 ? 1.0 : -1.0);
    f1 *= std::max(0.0, 1.0 - loss);
  }
  const double g0 = e[0] >= 0.0 ? m0.thrust_gain_positive : m0.thrust_gain_negative;
  const double g1 = e[1] >= 0.0 ? m1.thrust_gain_positive : m1.thrust_gain_negative;
  const double d = b.arm_m;
  const double pitch = s[kPitch] - p_.sensor_offset_rad, yaw_rate = s[kYawRate];
  const double c = std::cos(pitch), sn = std::sin(pitch);
  // Cross-torque: the same curve as the thrust moment (Eq. 141), scaled per propeller.
  const double cross_from_v1 = f1 * d * m1.cross_torque_gain;
  const double cross_from_v0 = f0 * d * m0.cross_torque_gain;
  const FrictionParams& fp = p_.friction[0];
  const FrictionParams& fy = p_.friction[1];
  const double pitch_rate = s[kPitchRate];
  Moments mo;
  mo.pitch_velocity = pitch_rate;
  mo.yaw_velocity = yaw_rate;
  // Viscous and quadratic damping drive a moving joint as the other moments do; the terms
  // keep Eq. 18-19's order, so the thesis' model gives its digits of before to the last bit.
  mo.pitch = g0 * f0 * d + cross_from_v1 - fp.viscous * pitch_rate -
             b.mass_moment_kg_m * b.gravity_m_s2 * sn -
             b.centrifugal_kg_m2 * yaw_rate * yaw_rate * sn * c;
  if (fp.quadratic != 0.0) mo.pitch -= fp.quadratic * pitch_rate * std::abs(pitch_rate);
  mo.yaw = g1 * f1 * d * c - cross_from_v0 * c - fy.viscous * yaw_rate -
           fy.quadratic * yaw_rate * std::abs(yaw_rate);
  // A motor drives its rotor and the body takes the opposite: the reaction has the sign of
  // the rotor's steady drag (its cross-torque). The tail rotor's axis is parallel to the pitch
  // axis, the main rotor's to the yaw axis when level.
  if (m1.reaction) mo.pitch += m1.rotor_inertia_kg_m2 * dw[1];
  if (m0.reaction) {
    // The main rotor's angular momentum H = J_r ω n (n its axis, up when level) turned by the
    // body: the body takes −Ω × H, −J_r ω θ̇y sin θ about the pitch axis and +J_r ω θ̇p sin θ
    // about the yaw axis (the tail rotor's axis is the pitch axis: turning it about yaw acts on
    // the roll the rig does not have).
    const double h = m0.rotor_inertia_kg_m2 * e[0] * m0.speed_gain_rad_s_v;
    mo.yaw -= m0.rotor_inertia_kg_m2 * dw[0] * c;
    mo.pitch -= h * yaw_rate * sn;
    mo.yaw += h * pitch_rate * sn;
  }
  // −J_y'(θ) θ̇p θ̇y of d(J_y θ̇y)/dt = M_y with J_y = J_y0 − c sin²θ: what the centrifugal
  // moment takes from the yaw's energy comes back here when the pitch moves.
  if (b.inertia_coupling) mo.yaw += 2.0 * b.centrifugal_kg_m2 * sn * c * pitch_rate * yaw_rate;
  mo.cos_pitch = c;
  mo.sin_pitch = sn;
  if (m0.yaw_friction_gain != 0.0 || m1.yaw_friction_gain != 0.0) {
    mo.friction_load[1] =
        (m0.yaw_friction_gain * std::abs(g0 * f0) + m1.yaw_friction_gain * std::abs(g1 * f1)) * d;
  }
  return mo;
}

PlantModel::Moments PlantModel::linear_moments(const ModelState& s, const double e[2]) const {
  const LinearBodyParams& l = p_.linear;
  InputVector u(e[0], e[1]);
  for (int m = 0; m < 2; ++m) {
    const MotorParams& mp = p_.motor[m];
    if (mp.dead_zone_v == 0.0 && mp.thrust_gain_negative == 1.0 && mp.quadratic_gain_1_v == 0.0) {
      continue;
    }
    double x = dead_zone(u[m], mp.dead_zone_v);
    if (x < 0.0) x *= mp.thrust_gain_negative;
    u[m] = x + mp.quadratic_gain_1_v * x * std::abs(x);
  }
  const StateVector x = s.head<4>();
  const StateVector dx = l.a * x + l.b * u;  // the whole product, as the linear models always had
  Moments mo;
  mo.pitch_velocity = dx[kPitch];
  mo.yaw_velocity = dx[kYaw];
  mo.pitch = dx[kPitchRate];
  mo.yaw = dx[kYawRate];
  const double pitch = s[kPitch];
  if (l.gravity_sine_rad_s2 != 0.0) mo.pitch += l.gravity_sine_rad_s2 * (pitch - std::sin(pitch));
  if (l.centrifugal_gain != 0.0) {
    mo.pitch -= l.centrifugal_gain * s[kYawRate] * s[kYawRate] * std::sin(pitch) * std::cos(pitch);
  }
  if (p_.sensor_offset_rad != 0.0) mo.pitch -= l.a(kPitchRate, kPitch) * p_.sensor_offset_rad;
  for (int a = 0; a < 2; ++a) {
    const FrictionParams& f = p_.friction[a];
    const double w = s[kPitchRate + a];
    double& m = a == 0 ? mo.pitch : mo.yaw;
    if (f.viscous != 0.0) m -= f.viscous * w;
    if (f.quadratic != 0.0) m -= f.quadratic * w * std::abs(w);
  }
  mo.cos_pitch = l.yaw_inertia_pitch_exponent != 0.0 ? std::cos(pitch) : 1.0;
  return mo;
}

double PlantModel::friction_level(int axis, double speed, double load) const {
  const FrictionParams& f = p_.friction[axis];
  if (!stribeck_[axis]) return f.coulomb + load;
  const double r = speed / f.stribeck_velocity_rad_s;
  return f.coulomb + load + (f.breakaway - f.coulomb) * std::exp(-r * r);
}

double PlantModel::hold_level(int axis, double load) const {
  const FrictionParams& f = p_.friction[axis];
  return (stribeck_[axis] ? f.breakaway : f.coulomb) + load;
}

// The dry friction moment against the motion; while still, it holds up to the breakaway level.
double PlantModel::dry_friction(int axis, double velocity, double driving, double load) const {
  if (std::abs(velocity) > kStictionVelocity_rad_s) {
    return std::copysign(friction_level(axis, std::abs(velocity), load), velocity);
  }
  const double hold = hold_level(axis, load);
  if (std::abs(driving) <= hold) return driving;
  return std::copysign(hold, driving);
}

ModelState PlantModel::derivative(const ModelState& s, const InputVector& v_v) const {
  const Moments m = moments(s, v_v);
  const bool rigid = p_.body == BodyKind::kRigid;
  const double j_p = rigid ? p_.rigid.j_p_kg_m2 : 1.0;
  double pitch_acc = (m.pitch - dry_friction(0, s[kPitchRate], m.pitch, m.friction_load[0])) / j_p;
  double j_y = 1.0;
  if (rigid && p_.rigid.inertia_coupling) {
    j_y = p_.rigid.j_y0_kg_m2 - p_.rigid.centrifugal_kg_m2 * m.sin_pitch * m.sin_pitch;
  } else if (rigid) {
    // Eq. 144 has the exponent 1: skip pow (the simulation's cost is in these lines).
    const double n = p_.rigid.yaw_inertia_pitch_exponent;
    j_y = p_.rigid.j_y0_kg_m2 * (n == 1.0 ? m.cos_pitch : std::pow(m.cos_pitch, n));
  } else if (p_.linear.yaw_inertia_pitch_exponent != 0.0) {
    j_y = std::pow(m.cos_pitch, p_.linear.yaw_inertia_pitch_exponent);
  }
  double yaw_acc = (m.yaw - dry_friction(1, s[kYawRate], m.yaw, m.friction_load[1])) / j_y;
  const double limit = p_.pitch_limit_rad;
  const double pitch = s[kPitch] - p_.sensor_offset_rad;
  // On a stop, the structure takes whatever pushes further into it.
  if (limit > 0.0 && ((pitch >= limit && pitch_acc > 0.0 && s[kPitchRate] >= 0.0) ||
                      (pitch <= -limit && pitch_acc < 0.0 && s[kPitchRate] <= 0.0))) {
    pitch_acc = 0.0;
  }
  ModelState ds;
  ds[kPitch] = m.pitch_velocity;
  ds[kYaw] = m.yaw_velocity;
  ds[kPitchRate] = pitch_acc;
  ds[kYawRate] = yaw_acc;
  if (held_.pitch) ds[kPitch] = ds[kPitchRate] = 0.0;
  if (held_.yaw) ds[kYaw] = ds[kYawRate] = 0.0;
  ds[kRotor0] = m.rotor_acc[0];
  ds[kRotor1] = m.rotor_acc[1];
  return ds;
}

void PlantModel::constrain(ModelState& s, const InputVector& v_v) const {
  const double limit = p_.pitch_limit_rad, o = p_.sensor_offset_rad;
  // Inelastic stop: the pitch body stays on the stop and loses its velocity into it.
  if (limit > 0.0) {
    if (s[kPitch] - o > limit) {
      s[kPitch] = limit + o;
      s[kPitchRate] = std::min(s[kPitchRate], 0.0);
    } else if (s[kPitch] - o < -limit) {
      s[kPitch] = -limit + o;
      s[kPitchRate] = std::max(s[kPitchRate], 0.0);
    }
  }
  // Stiction: a joint that has (nearly) stopped stays stopped while friction can hold it.
  const auto can_hold = [&](int a) {
    return hold_level(a, 0.0) > 0.0 ||
           (a == 1 && (p_.motor[0].yaw_friction_gain > 0.0 || p_.motor[1].yaw_friction_gain > 0.0));
  };
  const bool slow_p = std::abs(s[kPitchRate]) <= kStictionVelocity_rad_s && can_hold(0);
  const bool slow_y = std::abs(s[kYawRate]) <= kStictionVelocity_rad_s && can_hold(1);
  if (!slow_p && !slow_y) return;
  const Moments m = moments(s, v_v);
  if (slow_p && std::abs(m.pitch) <= hold_level(0, m.friction_load[0])) s[kPitchRate] = 0.0;
  if (slow_y && std::abs(m.yaw) <= hold_level(1, m.friction_load[1])) s[kYawRate] = 0.0;
}

void PlantModel::integrate(ModelState& s, const InputVector& v_v, double dt_s,
                           int substeps) const {
  const double h = dt_s / substeps;
  for (int i = 0; i < substeps; ++i) {
    const ModelState k1 = derivative(s, v_v);
    const ModelState k2 = derivative(s + 0.5 * h * k1, v_v);
    const ModelState k3 = derivative(s + 0.5 * h * k2, v_v);
    const ModelState k4 = derivative(s + h * k3, v_v);
    s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    constrain(s, v_v);
  }
}

StateVector PlantModel::body_derivative(const StateVector& x, const InputVector& v_v) const {
  ModelState s = ModelState::Zero();
  s.head<4>() = x;
  for (int m = 0; m < 2; ++m) {
    if (p_.motor[m].lag) s[kRotor0 + m] = p_.motor[m].speed_gain_rad_s_v * v_v[m];
  }
  return derivative(s, v_v).head<4>();
}

double hover_voltage_v(const PlantModel& model, double pitch_rad) {
  if (model.body() != BodyKind::kRigid) {
    throw std::invalid_argument("hover_voltage_v: '" + model.name() + "' is not a rigid-body model");
  }
  const PlantParams& p = model.params();
  const RigidBodyParams& b = p.rigid;
  const double torque_n_m = b.mass_moment_kg_m * b.gravity_m_s2 * std::sin(pitch_rad);
  const double gains = p.motor[0].thrust_gain_positive + p.motor[1].cross_torque_gain;
  const double force_n = std::abs(torque_n_m) / (gains * b.arm_m);
  if (force_n == 0.0) return 0.0;
  const ThrustCurve& t = b.thrust;
  const double a2 = t.a2_n_per_v2, a1 = t.a1_n_per_v, a0 = t.a0_n - force_n;
  const double v = a2 == 0.0 ? -a0 / a1 : (-a1 + std::sqrt(a1 * a1 - 4.0 * a2 * a0)) / (2.0 * a2);
  return std::copysign(v, pitch_rad);
}

PlantParams thesis_rigid_params() {
  PlantParams p;
  p.body = BodyKind::kRigid;
  p.friction[0].coulomb = 3.72e-4;
  p.friction[0].viscous = 0.0023;
  p.friction[1].coulomb = 0.00538;
  p.friction[1].viscous = 9.43e-4;
  p.friction[1].quadratic = 3.99e-5;
  return p;
}

PlantParams linear_params(const SystemMatrix& a, const InputMatrix& b) {
  PlantParams p;
  p.body = BodyKind::kLinear;
  p.linear.a = a;
  p.linear.b = b;
  p.pitch_limit_rad = 0.0;
  return p;
}

}  // namespace aero
