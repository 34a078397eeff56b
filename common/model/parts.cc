#include "aero/model/parts.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero {
namespace {

const std::vector<std::string> kMotors = {"v0", "v1"};
const std::vector<std::string> kBothJoints = {"pitch", "yaw"};

// The value behind (part, axis, key) in p. Parts with a switch (the lag, the reaction, the
// inflow) also have one of their own: `on`.
template <class Params>  // PlantParams or const PlantParams
auto value_ref(Params& p, const std::string& name, int axis, const std::string& key)
    -> decltype(&p.sensor_offset_rad) {
  auto& m = p.motor[axis];
  auto& f = p.friction[axis];
  if (name == "input_delay" && key == "delay_s") return &m.delay_s;
  if (name == "motor_lag" && key == "time_constant_s") return &m.time_constant_s;
  if (name == "motor_lag" && key == "speed_gain_rad_s_v") return &m.speed_gain_rad_s_v;
  if (name == "rotor_reaction" && key == "inertia_kg_m2") return &m.rotor_inertia_kg_m2;
  if (name == "thrust_inflow" && key == "inflow_s_rad") return &m.inflow_s_rad;
  if (name == "dead_zone" && key == "dead_zone_v") return &m.dead_zone_v;
  if (name == "thrust_asymmetry" && key == "negative_gain") return &m.thrust_gain_negative;
  if (name == "quadratic_thrust" && key == "quad_gain_1_v") return &m.quadratic_gain_1_v;
  if (name == "coulomb_friction" && key == "coulomb_rad_s2") return &f.coulomb;
  if (name == "quadratic_damping" && key == "quad_damping_1_rad") return &f.quadratic;
  if (name == "stribeck_friction" && (key == "breakaway_n_m" || key == "breakaway_rad_s2")) {
    return &f.breakaway;
  }
  if (name == "stribeck_friction" && key == "velocity_rad_s") return &f.stribeck_velocity_rad_s;
  if (name == "thrust_friction" && key == "gain") return &m.yaw_friction_gain;
  if (name == "gravity_sine" && key == "stiffness_rad_s2") return &p.linear.gravity_sine_rad_s2;
  if (name == "centrifugal" && key == "centrifugal_gain") return &p.linear.centrifugal_gain;
  if (name == "yaw_inertia_pitch" && key == "exponent") {
    return &p.linear.yaw_inertia_pitch_exponent;
  }
  if (name == "sensor_offset" && key == "offset_rad") return &p.sensor_offset_rad;
  return nullptr;
}

template <class Params>
auto switch_ref(Params& p, const std::string& name, int axis) -> decltype(&p.motor[0].lag) {
  auto& m = p.motor[axis];
  if (name == "motor_lag") return &m.lag;
  if (name == "rotor_reaction") return &m.reaction;
  if (name == "thrust_inflow") return &m.inflow;
  if (name == "inertia_coupling") return &p.rigid.inertia_coupling;
  return nullptr;
}

const PartParam* find_param(const PartSpec& spec, BodyKind body, const std::string& key) {
  for (const PartParam& q : spec.params(body)) {
    if (q.key == key) return &q;
  }
  return nullptr;
}

std::string keys_of(const std::vector<PartParam>& params) {
  std::string out;
  for (const PartParam& q : params) out += (out.empty() ? "" : ", ") + q.key;
  return out;
}

}  // namespace

const std::vector<PartSpec>& part_catalogue() {
  // Ranges: what the model accepts at all (identification checks physical plausibility apart,
  // against its own, tighter ranges).
  static const std::vector<PartSpec> kParts = {
      {"input_delay", kMotors, true, true,
       "a pure transport delay between the command and the torque (whole control periods)",
       "USB, driver and PWM amplifier latency: a few periods",
       {{"delay_s", "s", 0.0, 0.25, 0.0}},
       {{"delay_s", "s", 0.0, 0.25, 0.0}}},
      {"motor_lag", kMotors, true, true,
       "first-order motor: the rotor speed follows the voltage with a time constant",
       "rotor, shaft and propeller inertia (sec. 5.1.1 leaves it out)",
       {{"time_constant_s", "s", 1e-3, 2.0, 0.1}, {"speed_gain_rad_s_v", "rad/s/V", 0.1, 1e3, 18.3}},
       {{"time_constant_s", "s", 1e-3, 2.0, 0.1}, {"speed_gain_rad_s_v", "rad/s/V", 0.1, 1e3, 18.3}}},
      {"rotor_reaction", kMotors, true, false,
       "a rotor's angular momentum on the body: the reaction J_r ω̇ as it spins up or down, and "
       "the gyroscopic moment J_r ω Ω as the body turns its axis",
       "the main rotor's reaction on the yaw and its gyroscopic moment on both axes; the tail "
       "rotor's reaction on the pitch",
       {{"inertia_kg_m2", "kg m2", 0.0, 1e-2, 0.0}},
       {}},
      {"thrust_inflow", kMotors, true, false,
       "thrust and drag fall as the rotor moves along its own axis: F (1 − κ a)",
       "the tail rotor moves along its axis when the yaw turns, the main rotor when the pitch does",
       {{"inflow_s_rad", "s/rad", 0.0, 5.0, 0.0}},
       {}},
      {"dead_zone", kMotors, false, true,
       "no thrust until the voltage exceeds a threshold: sign(u) max(|u| − d, 0)",
       "motor static friction and the root of the thrust curve, about 2.46 V (Eq. 140)",
       {},
       {{"dead_zone_v", "V", 0.0, 24.0, 0.0}}},
      {"thrust_asymmetry", kMotors, false, true,
       "another gain for a negative voltage (the propeller is not symmetric)",
       "the Test 2 two-bladed yaw propeller: far less thrust one way (sec. 6.4)",
       {},
       {{"negative_gain", "1", 0.0, 10.0, 1.0}}},
      {"quadratic_thrust", kMotors, false, true,
       "thrust grows with the square of the rotor speed: u + q u|u|",
       "the a2 V² term of the thrust curve (Eq. 140) and of the cross-torque (Eq. 141)",
       {},
       {{"quad_gain_1_v", "1/V", -1.0, 1.0, 0.0}}},
      {"coulomb_friction", kBothJoints, false, true,
       "dry friction: a constant moment against the motion, holding the joint at rest up to it",
       "the joint bearings and the slip ring of the yaw axis (Eq. 142, M_rp, M_ry)",
       {},
       {{"coulomb_rad_s2", "rad/s^2", 0.0, 100.0, 0.0}}},
      {"quadratic_damping", kBothJoints, false, true,
       "air drag growing with the square of the speed: −q ω|ω|",
       "drag of the rotor arms spinning about yaw (Eq. 143's quadratic term)",
       {},
       {{"quad_damping_1_rad", "1/rad", 0.0, 100.0, 0.0}}},
      {"stribeck_friction", kBothJoints, true, true,
       "friction that falls as the joint speeds up: from the breakaway level M_s at rest to the "
       "Coulomb level, M_c + (M_s − M_c) exp(−(ω/v_s)²)",
       "the yaw bearings and slip ring: a 10 V spin-up that speeds up as it goes",
       {{"breakaway_n_m", "N m", 0.0, 0.5, 0.0}, {"velocity_rad_s", "rad/s", 0.0, 20.0, 0.0}},
       {{"breakaway_rad_s2", "rad/s^2", 0.0, 100.0, 0.0}, {"velocity_rad_s", "rad/s", 0.0, 20.0, 0.0}}},
      {"gravity_sine", {"pitch"}, false, true,
       "the pendulum moment is m g d sin θ, not linear in θ: adds k (θ − sin θ)",
       "the pitch body's offset centre of mass, m_m g sin θp (Eq. 18, 139)",
       {},
       {{"stiffness_rad_s2", "rad/s^2", -100.0, 100.0, 0.0}}},
      {"centrifugal", {"pitch"}, false, true,
       "the centrifugal moment of a body spinning about yaw: −c θ̇y² sin θp cos θp",
       "drives the pitch body level while the yaw spins (M_s, sec. 6.2.1)",
       {},
       {{"centrifugal_gain", "1", 0.0, 100.0, 0.0}}},
      {"yaw_inertia_pitch", {"yaw"}, false, true,
       "the yaw inertia depends on the pitch: J_y(θp) = J_y0 cos^n θp",
       "the rotors move closer to the yaw axis when pitched (Eq. 144, n = 1)",
       {},
       {{"exponent", "1", -5.0, 5.0, 0.0}}},
      {"thrust_friction", kMotors, true, false,
       "the yaw's dry friction grows with the load on its bearings: M_c + μ |F| D, F D this "
       "rotor's thrust moment",
       "a rotor's thrust tilts the yaw shaft in its bearings: the yaw slides harder with the "
       "rotors running than coasting",
       {{"gain", "1", 0.0, 2.0, 0.0}},
       {}},
      {"inertia_coupling", {"yaw"}, true, false,
       "the yaw inertia falls as the body pitches, J_y0 − c sin²θp with c the centrifugal "
       "moment's, and the axes exchange momentum: 2c sin θp cos θp θ̇p θ̇y on the yaw",
       "the rotors come closer to the yaw axis as the beam pitches: a step in pitch speeds the "
       "yaw up, a pitch swing during a coast-down brakes and drives it",
       {},
       {}},
      {"sensor_offset", {"pitch"}, true, true,
       "the encoder zero is not the equilibrium: gravity pulls towards θ = o",
       "the pitch encoder counts from where the body was at start-up",
       {{"offset_rad", "rad", -0.5, 0.5, 0.0}},
       {{"offset_rad", "rad", -0.5, 0.5, 0.0}}},
  };
  return kParts;
}

const PartSpec& part_spec(const std::string& name) {
  std::string known;
  for (const PartSpec& s : part_catalogue()) {
    if (s.name == name) return s;
    known += (known.empty() ? "" : ", ") + s.name;
  }
  throw std::invalid_argument("'" + name + "' is not a part of the model (the parts: " + known +
                              ")");
}

int part_axis(const PartSpec& spec, const std::string& axis) {
  const auto it = std::find(spec.axes.begin(), spec.axes.end(), axis);
  if (it == spec.axes.end()) {
    std::string axes;
    for (const std::string& a : spec.axes) axes += (axes.empty() ? "" : " or ") + a;
    throw std::invalid_argument(spec.name + " applies to " + axes + ", not '" + axis + "'");
  }
  // Pitch-only parts sit at index 0, yaw-only at 1 (their PlantParams slot).
  if (spec.axes.size() == 1) return axis == "yaw" ? 1 : 0;
  return static_cast<int>(it - spec.axes.begin());
}

bool has_part(const PlantParams& p, const std::string& name, int axis) {
  const PartSpec& spec = part_spec(name);
  if (!spec.applies_to(p.body)) return false;
  if (const bool* on = switch_ref(p, name, axis)) return *on;
  for (const PartParam& param : spec.params(p.body)) {
    const double* v = value_ref(p, name, axis, param.key);
    if (v && *v != param.neutral) return true;
  }
  return false;
}

std::map<std::string, double> part_values(const PlantParams& p, const std::string& name,
                                          int axis) {
  const PartSpec& spec = part_spec(name);
  std::map<std::string, double> out;
  for (const PartParam& param : spec.params(p.body)) {
    if (const double* v = value_ref(p, name, axis, param.key)) out[param.key] = *v;
  }
  return out;
}

void set_part(PlantParams& p, const std::string& name, int axis,
              const std::map<std::string, double>& values) {
  const PartSpec& spec = part_spec(name);
  const char* body = p.body == BodyKind::kRigid ? "a nonlinear (rigid-body)" : "a linear";
  if (!spec.applies_to(p.body)) {
    throw std::invalid_argument(name + " is not a part of " + std::string(body) + " model");
  }
  for (const auto& [key, value] : values) {
    const PartParam* param = find_param(spec, p.body, key);
    if (!param) {
      throw std::invalid_argument(name + " has no parameter '" + key + "' on " + body +
                                  " model (its parameters: " + keys_of(spec.params(p.body)) + ")");
    }
    if (!std::isfinite(value) || value < param->lo || value > param->hi) {
      throw std::invalid_argument(name + " " + key + " = " + std::to_string(value) +
                                  " is outside [" + std::to_string(param->lo) + ", " +
                                  std::to_string(param->hi) + "] " + param->unit);
    }
    *value_ref(p, name, axis, key) = value;
  }
  if (bool* on = switch_ref(p, name, axis)) *on = true;
}

void clear_part(PlantParams& p, const std::string& name, int axis) {
  const PartSpec& spec = part_spec(name);
  if (!spec.applies_to(p.body)) return;
  if (bool* on = switch_ref(p, name, axis)) {
    *on = false;
    return;  // its values stay, unused, as the start of a later search
  }
  for (const PartParam& param : spec.params(p.body)) {
    if (double* v = value_ref(p, name, axis, param.key)) *v = param.neutral;
  }
}

std::vector<PartRef> parts_on(const PlantParams& p) {
  std::vector<PartRef> out;
  for (const PartSpec& spec : part_catalogue()) {
    const int n = static_cast<int>(spec.axes.size());
    for (int i = 0; i < n; ++i) {
      const int axis = part_axis(spec, spec.axes[i]);
      if (has_part(p, spec.name, axis)) out.push_back({spec.name, axis});
    }
  }
  return out;
}

std::string part_label(const PartRef& part) {
  const PartSpec& spec = part_spec(part.name);
  if (spec.axes.size() == 1) return part.name + " " + spec.axes[0];
  return part.name + " " + spec.axes[part.axis];
}

}  // namespace aero
