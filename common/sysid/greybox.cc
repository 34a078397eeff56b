#include "aero/sysid/greybox.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "aero/config/plant_loader.h"
#include "aero/config/text_proto.h"

namespace aero::sysid {
namespace {

double coulomb(double velocity, double driving, double limit) {
  if (std::abs(velocity) > kStictionVelocity_rad_s) return std::copysign(limit, velocity);
  if (std::abs(driving) <= limit) return driving;
  return std::copysign(limit, driving);
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("grey-box model: " + what);
}

}  // namespace

GreyBoxModel::GreyBoxModel(const GreyBoxParams& p, HeldAxes held)
    : p_(p), thrust_(p.body), held_(held) {
  for (int m = 0; m < 2; ++m) {
    const RotorParams& r = p_.rotor[m];
    const std::string motor = m == 0 ? "v0" : "v1";
    require(!r.reaction || r.lag, "rotor_reaction " + motor + " needs motor_lag " + motor);
    require(!r.lag || (r.time_constant_s > 0.0 && std::isfinite(r.time_constant_s)),
            "time_constant_s of " + motor + " must be > 0");
    require(r.speed_gain_rad_s_v > 0.0, "speed_gain_rad_s_v of " + motor + " must be > 0");
    require(r.inertia_kg_m2 >= 0.0, "inertia_kg_m2 of " + motor + " must be >= 0");
    require(r.delay_periods >= 0, "delay of " + motor + " must be >= 0");
  }
}

GreyBoxModel::Moments GreyBoxModel::driving(const GreyState& x, double v0_v, double v1_v,
                                            double* dw0, double* dw1) const {
  const NonlinearParams& b = p_.body;
  double e[2] = {v0_v, v1_v}, dw[2] = {0.0, 0.0};
  const double v[2] = {v0_v, v1_v};
  for (int m = 0; m < 2; ++m) {
    const RotorParams& r = p_.rotor[m];
    if (!r.lag) continue;
    const double w = x[kGRotor0 + m];
    dw[m] = (r.speed_gain_rad_s_v * v[m] - w) / r.time_constant_s;
    e[m] = w / r.speed_gain_rad_s_v;
  }
  *dw0 = dw[0];
  *dw1 = dw[1];
  double f0 = thrust_.thrust_n(e[0]), f1 = thrust_.thrust_n(e[1]);
  // Inflow: the main rotor moves along its axis when the pitch turns, the tail rotor when
  // the yaw turns; moving with the thrust lowers it (and the drag torque with it).
  if (p_.rotor[0].inflow) {
    f0 *= std::max(0.0, 1.0 - p_.rotor[0].inflow_s_rad * x[kGPitchRate] * (f0 >= 0.0 ? 1.0 : -1.0));
  }
  if (p_.rotor[1].inflow) {
    f1 *= std::max(0.0, 1.0 - p_.rotor[1].inflow_s_rad * x[kGYawRate] * (f1 >= 0.0 ? 1.0 : -1.0));
  }
  // Per axis: the thrusts (and the sign that picks the gain) its terms see.
  double fa[2][2] = {{f0, f1}, {f0, f1}}, ea[2][2] = {{e[0], e[1]}, {e[0], e[1]}};
  for (int a = 0; a < 2; ++a) {
    if (!p_.thrust_on_voltage[a]) continue;
    for (int m = 0; m < 2; ++m) {
      if (!p_.rotor[m].lag && !p_.rotor[m].inflow) continue;  // already the voltage's
      fa[a][m] = thrust_.thrust_n(v[m]);
      ea[a][m] = v[m];
    }
  }
  const double g0 = ea[0][0] >= 0.0 ? b.pitch_motor.thrust_positive : b.pitch_motor.thrust_negative;
  const double g1 = ea[1][1] >= 0.0 ? b.yaw_motor.thrust_positive : b.yaw_motor.thrust_negative;
  const double d = b.arm_m, pitch = x[kGPitch], wy = x[kGYawRate];
  const double c = std::cos(pitch), s = std::sin(pitch);
  const double react1 = p_.rotor[1].reaction ? p_.rotor[1].inertia_kg_m2 * dw[1] : 0.0;
  const double react0 = p_.rotor[0].reaction ? p_.rotor[0].inertia_kg_m2 * dw[0] : 0.0;
  Moments mo;
  mo.pitch_n_m = g0 * fa[0][0] * d + b.yaw_motor.cross_torque * fa[0][1] * d + react1 -
                 b.damping_pitch_n_m_s * x[kGPitchRate] - b.mass_moment_kg_m * b.gravity_m_s2 * s -
                 b.centrifugal_kg_m2 * wy * wy * s * c;
  mo.yaw_n_m = (g1 * fa[1][1] * d - b.pitch_motor.cross_torque * fa[1][0] * d - react0) * c -
               b.damping_yaw_n_m_s * wy - b.damping_yaw_quad_n_m_s2 * wy * std::abs(wy);
  mo.cos_pitch = c;
  return mo;
}

GreyState GreyBoxModel::derivative(const GreyState& x, double v0_v, double v1_v) const {
  double dw0 = 0.0, dw1 = 0.0;
  const Moments m = driving(x, v0_v, v1_v, &dw0, &dw1);
  const NonlinearParams& b = p_.body;
  double pitch_acc =
      (m.pitch_n_m - coulomb(x[kGPitchRate], m.pitch_n_m, b.coulomb_pitch_n_m)) / b.j_p_kg_m2;
  // Eq. 144 has the exponent 1: skip pow (the simulation's cost is in these lines).
  const double cp = m.cos_pitch;
  const double jy =
      b.j_y0_kg_m2 *
      (b.yaw_inertia_pitch_exponent == 1.0 ? cp : std::pow(cp, b.yaw_inertia_pitch_exponent));
  double yaw_acc = (m.yaw_n_m - coulomb(x[kGYawRate], m.yaw_n_m, b.coulomb_yaw_n_m)) / jy;
  if ((x[kGPitch] >= b.pitch_limit_rad && pitch_acc > 0.0 && x[kGPitchRate] >= 0.0) ||
      (x[kGPitch] <= -b.pitch_limit_rad && pitch_acc < 0.0 && x[kGPitchRate] <= 0.0)) {
    pitch_acc = 0.0;
  }
  if (held_.pitch) pitch_acc = 0.0;
  if (held_.yaw) yaw_acc = 0.0;
  GreyState dx;
  dx << (held_.pitch ? 0.0 : x[kGPitchRate]), (held_.yaw ? 0.0 : x[kGYawRate]), pitch_acc, yaw_acc,
      dw0, dw1;
  return dx;
}

void GreyBoxModel::constrain(GreyState& x, double v0_v, double v1_v) const {
  const NonlinearParams& b = p_.body;
  if (x[kGPitch] > b.pitch_limit_rad) {
    x[kGPitch] = b.pitch_limit_rad;
    x[kGPitchRate] = std::min(x[kGPitchRate], 0.0);
  } else if (x[kGPitch] < -b.pitch_limit_rad) {
    x[kGPitch] = -b.pitch_limit_rad;
    x[kGPitchRate] = std::max(x[kGPitchRate], 0.0);
  }
  // The moments only matter near rest: compute them only then.
  const bool slow_p = std::abs(x[kGPitchRate]) <= kStictionVelocity_rad_s;
  const bool slow_y = std::abs(x[kGYawRate]) <= kStictionVelocity_rad_s;
  if (!slow_p && !slow_y) return;
  double dw0 = 0.0, dw1 = 0.0;
  const Moments m = driving(x, v0_v, v1_v, &dw0, &dw1);
  if (slow_p && std::abs(m.pitch_n_m) <= b.coulomb_pitch_n_m) x[kGPitchRate] = 0.0;
  if (slow_y && std::abs(m.yaw_n_m) <= b.coulomb_yaw_n_m) x[kGYawRate] = 0.0;
}

GreyState GreyBoxModel::advance(const GreyState& x0, double v0_v, double v1_v, double dt_s,
                                int substeps) const {
  GreyState x = x0;
  const double h = dt_s / substeps;
  for (int i = 0; i < substeps; ++i) {
    const GreyState k1 = derivative(x, v0_v, v1_v);
    const GreyState k2 = derivative(x + 0.5 * h * k1, v0_v, v1_v);
    const GreyState k3 = derivative(x + 0.5 * h * k2, v0_v, v1_v);
    const GreyState k4 = derivative(x + h * k3, v0_v, v1_v);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    constrain(x, v0_v, v1_v);
  }
  return x;
}

double GreyBoxModel::rotor_speed(const GreyState& x, int motor, double v_v) const {
  const RotorParams& r = p_.rotor[motor];
  return r.lag ? x[kGRotor0 + motor] : r.speed_gain_rad_s_v * v_v;
}

const std::array<ParamInfo, kParamCount>& param_table() {
  // Priors: the thesis' values (sec. 6.2.1) with the uncertainty of how each was found;
  // rotor values from the size of the AERO's parts. Physical ranges: what an AERO unit of
  // the same build can have (another unit than the thesis', worn bearings, other props).
  static const std::array<ParamInfo, kParamCount> table = {{
      {Param::kThrustGainV0, "thrust_gain_v0", "1", 1.0, 0.3, 0.2, 3.0, 0.5, 1.6, "",
       "Eq. 140 (force gauge and counterweights; another unit: ±30%)"},
      {Param::kThrustGainV1, "thrust_gain_v1", "1", 1.0, 0.3, 0.2, 3.0, 0.5, 1.6, "",
       "Eq. 140 (±30%)"},
      {Param::kCrossGainV0, "cross_torque_gain_v0", "1", 1.0, 0.5, 0.0, 3.0, 0.2, 2.0, "",
       "Eq. 141 (cross-torque read off the thrust curve: ±50%)"},
      {Param::kCrossGainV1, "cross_torque_gain_v1", "1", 1.0, 0.5, 0.0, 3.0, 0.2, 2.0, "",
       "Eq. 141 (±50%)"},
      {Param::kMassMoment, "mass_moment_kg_m", "kg m", 0.0031, 0.0006, 0.0005, 0.02, 0.0015, 0.006,
       "", "Eq. 139 (weights test: ±20%)"},
      {Param::kCoulombPitch, "coulomb_pitch_n_m", "N m", 3.72e-4, 3.72e-4, 0.0, 0.01, 0.0, 0.003,
       "", "sec. 6.2.1, M_rp, tuned by hand (±100%)"},
      {Param::kCoulombYaw, "coulomb_yaw_n_m", "N m", 0.00538, 0.0027, 0.0, 0.05, 0.001, 0.02, "",
       "Eq. 142, coast-down (±50%)"},
      {Param::kDampingPitch, "damping_pitch_n_m_s", "N m s", 0.0023, 0.0023, 0.0, 0.05, 0.0, 0.015,
       "", "sec. 6.2.1, M_Dp, tuned by hand (±100%)"},
      {Param::kDampingYaw, "damping_yaw_n_m_s", "N m s", 9.43e-4, 9.43e-4, 0.0, 0.05, 0.0, 0.015,
       "", "Eq. 143 linear term (±100%)"},
      {Param::kDampingYawQuad, "damping_yaw_quad_n_m_s2", "N m s2", 3.99e-5, 4e-5, 0.0, 2e-3, 0.0,
       5e-4, "", "Eq. 143 quadratic term (±100%)"},
      {Param::kCentrifugal, "centrifugal_kg_m2", "kg m2", 0.018, 0.009, 0.0, 0.2, 0.004, 0.04, "",
       "sec. 6.2.1, M_s, tuned by hand (±50%; ≈ J_p for a beam: c/J_p ≈ 1)"},
      {Param::kTimeConstantV0, "time_constant_v0_s", "s", 0.1, 0.1, 0.005, 1.0, 0.02, 0.5,
       "motor_lag", "DC motor with propeller: 0.05-0.3 s"},
      {Param::kTimeConstantV1, "time_constant_v1_s", "s", 0.1, 0.1, 0.005, 1.0, 0.02, 0.5,
       "motor_lag", "DC motor with propeller: 0.05-0.3 s"},
      {Param::kSpeedGainV0, "speed_gain_v0_rad_s_v", "rad/s/V", 18.0, 9.0, 1.0, 100.0, 5.0, 60.0,
       "motor_lag", "≈ 180 rad/s at 10 V (README of data/real-aero; ±50%)"},
      {Param::kSpeedGainV1, "speed_gain_v1_rad_s_v", "rad/s/V", 18.0, 9.0, 1.0, 100.0, 5.0, 60.0,
       "motor_lag", "as v0"},
      {Param::kRotorInertiaV0, "rotor_inertia_v0_kg_m2", "kg m2", 2e-5, 2e-5, 0.0, 5e-4, 2e-6, 1e-4,
       "rotor_reaction", "a 20 cm two-blade propeller of ~6 g and the motor's rotor"},
      {Param::kRotorInertiaV1, "rotor_inertia_v1_kg_m2", "kg m2", 2e-5, 2e-5, 0.0, 5e-4, 2e-6, 1e-4,
       "rotor_reaction", "as v0"},
      {Param::kInflowV0, "inflow_v0_s_rad", "s/rad", 0.15, 0.15, 0.0, 1.0, 0.0, 0.5,
       "thrust_inflow", "rotor at D = 0.158 m, induced velocity ≈ 0.9 m/s: ≈ 0.15 per rad/s"},
      {Param::kInflowV1, "inflow_v1_s_rad", "s/rad", 0.15, 0.15, 0.0, 1.0, 0.0, 0.5,
       "thrust_inflow", "as v0"},
  }};
  return table;
}

const ParamInfo& param_info(Param id) { return param_table()[static_cast<int>(id)]; }

double get_param(const GreyBoxParams& p, Param id) {
  const NonlinearParams& b = p.body;
  switch (id) {
    case Param::kThrustGainV0:
      return b.pitch_motor.thrust_positive;
    case Param::kThrustGainV1:
      return b.yaw_motor.thrust_positive;
    case Param::kCrossGainV0:
      return b.pitch_motor.cross_torque;
    case Param::kCrossGainV1:
      return b.yaw_motor.cross_torque;
    case Param::kMassMoment:
      return b.mass_moment_kg_m;
    case Param::kCoulombPitch:
      return b.coulomb_pitch_n_m;
    case Param::kCoulombYaw:
      return b.coulomb_yaw_n_m;
    case Param::kDampingPitch:
      return b.damping_pitch_n_m_s;
    case Param::kDampingYaw:
      return b.damping_yaw_n_m_s;
    case Param::kDampingYawQuad:
      return b.damping_yaw_quad_n_m_s2;
    case Param::kCentrifugal:
      return b.centrifugal_kg_m2;
    case Param::kTimeConstantV0:
      return p.rotor[0].time_constant_s;
    case Param::kTimeConstantV1:
      return p.rotor[1].time_constant_s;
    case Param::kSpeedGainV0:
      return p.rotor[0].speed_gain_rad_s_v;
    case Param::kSpeedGainV1:
      return p.rotor[1].speed_gain_rad_s_v;
    case Param::kRotorInertiaV0:
      return p.rotor[0].inertia_kg_m2;
    case Param::kRotorInertiaV1:
      return p.rotor[1].inertia_kg_m2;
    case Param::kInflowV0:
      return p.rotor[0].inflow_s_rad;
    case Param::kInflowV1:
      return p.rotor[1].inflow_s_rad;
    case Param::kCount:
      break;
  }
  throw std::invalid_argument("get_param: bad id");
}

void set_param(GreyBoxParams& p, Param id, double v) {
  NonlinearParams& b = p.body;
  switch (id) {
    case Param::kThrustGainV0:
      b.pitch_motor.thrust_positive = b.pitch_motor.thrust_negative = v;
      return;
    case Param::kThrustGainV1:
      b.yaw_motor.thrust_positive = b.yaw_motor.thrust_negative = v;
      return;
    case Param::kCrossGainV0:
      b.pitch_motor.cross_torque = v;
      return;
    case Param::kCrossGainV1:
      b.yaw_motor.cross_torque = v;
      return;
    case Param::kMassMoment:
      b.mass_moment_kg_m = v;
      return;
    case Param::kCoulombPitch:
      b.coulomb_pitch_n_m = v;
      return;
    case Param::kCoulombYaw:
      b.coulomb_yaw_n_m = v;
      return;
    case Param::kDampingPitch:
      b.damping_pitch_n_m_s = v;
      return;
    case Param::kDampingYaw:
      b.damping_yaw_n_m_s = v;
      return;
    case Param::kDampingYawQuad:
      b.damping_yaw_quad_n_m_s2 = v;
      return;
    case Param::kCentrifugal:
      b.centrifugal_kg_m2 = v;
      return;
    case Param::kTimeConstantV0:
      p.rotor[0].time_constant_s = v;
      return;
    case Param::kTimeConstantV1:
      p.rotor[1].time_constant_s = v;
      return;
    case Param::kSpeedGainV0:
      p.rotor[0].speed_gain_rad_s_v = v;
      return;
    case Param::kSpeedGainV1:
      p.rotor[1].speed_gain_rad_s_v = v;
      return;
    case Param::kRotorInertiaV0:
      p.rotor[0].inertia_kg_m2 = v;
      return;
    case Param::kRotorInertiaV1:
      p.rotor[1].inertia_kg_m2 = v;
      return;
    case Param::kInflowV0:
      p.rotor[0].inflow_s_rad = v;
      return;
    case Param::kInflowV1:
      p.rotor[1].inflow_s_rad = v;
      return;
    case Param::kCount:
      break;
  }
  throw std::invalid_argument("set_param: bad id");
}

std::string effect_label(const GreyEffect& e) { return e.name + (e.motor == 0 ? " v0" : " v1"); }

bool has_effect(const GreyBoxParams& p, const GreyEffect& e) {
  const RotorParams& r = p.rotor[e.motor];
  if (e.name == "motor_lag") return r.lag;
  if (e.name == "rotor_reaction") return r.reaction;
  if (e.name == "input_delay") return r.delay_periods > 0;
  if (e.name == "thrust_inflow") return r.inflow;
  throw std::invalid_argument("unknown grey-box effect '" + e.name + "'");
}

void add_effect(GreyBoxParams& p, const GreyEffect& e) {
  RotorParams& r = p.rotor[e.motor];
  const Param tau = e.motor == 0 ? Param::kTimeConstantV0 : Param::kTimeConstantV1;
  const Param k = e.motor == 0 ? Param::kSpeedGainV0 : Param::kSpeedGainV1;
  const Param j = e.motor == 0 ? Param::kRotorInertiaV0 : Param::kRotorInertiaV1;
  if (e.name == "motor_lag" || e.name == "rotor_reaction") {
    if (!r.lag) {
      r.lag = true;
      set_param(p, tau, param_info(tau).prior);
      set_param(p, k, param_info(k).prior);
    }
  }
  if (e.name == "rotor_reaction" && !r.reaction) {
    r.reaction = true;
    set_param(p, j, param_info(j).prior);
  }
  if (e.name == "input_delay" && r.delay_periods == 0) r.delay_periods = 1;
  if (e.name == "thrust_inflow" && !r.inflow) {
    r.inflow = true;
    const Param k_in = e.motor == 0 ? Param::kInflowV0 : Param::kInflowV1;
    set_param(p, k_in, param_info(k_in).prior);
  }
}

std::vector<Param> free_params(const GreyBoxParams& p) {
  std::vector<Param> out;
  for (const ParamInfo& info : param_table()) {
    const int motor = info.name.find("_v1") != std::string::npos ? 1 : 0;
    if (info.effect == "motor_lag" && !p.rotor[motor].lag) continue;
    if (info.effect == "rotor_reaction" && !p.rotor[motor].reaction) continue;
    if (info.effect == "thrust_inflow" && !p.rotor[motor].inflow) continue;
    out.push_back(info.id);
  }
  return out;
}

GreyBoxParams thesis_prior(const NonlinearParams& body) {
  GreyBoxParams p;
  p.body = body;
  return p;
}

std::string greybox_pbtxt(const GreyBoxParams& p, double period_s, const std::string& name,
                          const std::string& description) {
  std::ostringstream o;
  o.precision(10);
  const NonlinearParams& b = p.body;
  const auto q = [&](const char* field, double v, const char* src) {
    o << "  " << field << " { value: " << v << " source: \"" << src << "\" }\n";
  };
  o << "# Identified by tools/aero sysid (docs/SYSID.md, grey-box): Eq. 18-19 with the fitted\n"
       "# values, and the library effects the data asked for. Schema: aero.config.PlantConfig.\n";
  o << "name: \"" << name << "\"\ndescription: \"" << description << "\"\nnonlinear {\n";
  q("j_p_kg_m2", b.j_p_kg_m2, "fixed (Quanser documentation)");
  q("j_y0_kg_m2", b.j_y0_kg_m2, "fixed (Eq. 144)");
  q("mass_moment_kg_m", b.mass_moment_kg_m, "identified");
  q("gravity_m_s2", b.gravity_m_s2, "standard gravity");
  q("arm_m", b.arm_m, "fixed (0.158 m)");
  o << "  thrust {\n    a2_n_per_v2 { value: " << b.thrust_a2_n_per_v2
    << " source: \"Eq. 140\" }\n    a1_n_per_v { value: " << b.thrust_a1_n_per_v
    << " source: \"Eq. 140\" }\n    a0_n { value: " << b.thrust_a0_n
    << " source: \"Eq. 140\" }\n  }\n";
  q("coulomb_pitch_n_m", b.coulomb_pitch_n_m, "identified");
  q("coulomb_yaw_n_m", b.coulomb_yaw_n_m, "identified");
  q("damping_pitch_n_m_s", b.damping_pitch_n_m_s, "identified");
  q("damping_yaw_n_m_s", b.damping_yaw_n_m_s, "identified");
  q("damping_yaw_quad_n_m_s2", b.damping_yaw_quad_n_m_s2, "identified");
  q("centrifugal_kg_m2", b.centrifugal_kg_m2, "identified");
  q("pitch_limit_rad", b.pitch_limit_rad, "sec. 4: ±60°");
  const auto gains = [&](const char* field, const PropellerGains& g) {
    o << "  " << field << " { thrust_gain_positive: " << g.thrust_positive
      << " thrust_gain_negative: " << g.thrust_negative << " cross_torque_gain: " << g.cross_torque
      << " }\n";
  };
  gains("pitch_motor_change", b.pitch_motor);
  gains("yaw_motor_change", b.yaw_motor);
  o << "  yaw_inertia_pitch_exponent: " << b.yaw_inertia_pitch_exponent << "\n}\n";
  for (int m = 0; m < 2; ++m) {
    const RotorParams& r = p.rotor[m];
    const char* axis = m == 0 ? "v0" : "v1";
    if (r.lag) {
      o << "effects { name: \"motor_lag\" axis: \"" << axis
        << "\" params { key: \"time_constant_s\" value: " << r.time_constant_s
        << " } params { key: \"speed_gain_rad_s_v\" value: " << r.speed_gain_rad_s_v << " } }\n";
    }
    if (r.reaction) {
      o << "effects { name: \"rotor_reaction\" axis: \"" << axis
        << "\" params { key: \"inertia_kg_m2\" value: " << r.inertia_kg_m2 << " } }\n";
    }
    if (r.inflow) {
      o << "effects { name: \"thrust_inflow\" axis: \"" << axis
        << "\" params { key: \"inflow_s_rad\" value: " << r.inflow_s_rad << " } }\n";
    }
    if (r.delay_periods > 0) {
      o << "effects { name: \"input_delay\" axis: \"" << axis
        << "\" params { key: \"delay_s\" value: " << r.delay_periods * period_s << " } }\n";
    }
  }
  for (int a = 0; a < 2; ++a) {
    if (p.thrust_on_voltage[a]) {
      o << "effects { name: \"thrust_on_voltage\" axis: \"" << (a == 0 ? "pitch" : "yaw")
        << "\" }\n";
    }
  }
  return o.str();
}

GreyBoxParams load_greybox(const std::string& path, double period_s) {
  const config::LoadedPlant plant = config::load_plant(path);
  if (!plant.nonlinear) {
    throw config::ConfigError(path + ": a grey-box model needs a 'nonlinear { ... }' block");
  }
  GreyBoxParams p = thesis_prior(*plant.nonlinear);
  for (int i = 0; i < plant.proto.effects_size(); ++i) {
    const auto& e = plant.proto.effects(i);
    const std::string where = path + ": effects[" + std::to_string(i) + "] (" + e.name() + ")";
    if (e.name() == "thrust_on_voltage") {
      if (e.axis() != "pitch" && e.axis() != "yaw") {
        throw config::ConfigError(where + ": axis must be pitch or yaw, not '" + e.axis() + "'");
      }
      p.thrust_on_voltage[e.axis() == "yaw" ? 1 : 0] = true;
      continue;
    }
    if (e.axis() != "v0" && e.axis() != "v1") {
      throw config::ConfigError(where + ": axis must be v0 or v1, not '" + e.axis() + "'");
    }
    const int m = e.axis() == "v1" ? 1 : 0;
    const auto param = [&](const char* key) {
      const auto it = e.params().find(key);
      if (it == e.params().end()) throw config::ConfigError(where + ": needs param " + key);
      return it->second;
    };
    RotorParams& r = p.rotor[m];
    if (e.name() == "motor_lag") {
      r.lag = true;
      r.time_constant_s = param("time_constant_s");
      r.speed_gain_rad_s_v = param("speed_gain_rad_s_v");
    } else if (e.name() == "rotor_reaction") {
      r.reaction = true;
      r.inertia_kg_m2 = param("inertia_kg_m2");
    } else if (e.name() == "thrust_inflow") {
      r.inflow = true;
      r.inflow_s_rad = param("inflow_s_rad");
    } else if (e.name() == "input_delay") {
      r.delay_periods = static_cast<int>(std::lround(param("delay_s") / period_s));
    } else {
      throw config::ConfigError(
          where +
          ": not a grey-box effect (motor_lag, rotor_reaction, thrust_inflow, input_delay, "
          "thrust_on_voltage)");
    }
  }
  try {
    GreyBoxModel check(p);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(path + ": " + e.what());
  }
  return p;
}

}  // namespace aero::sysid
