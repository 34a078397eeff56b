#include "aero/sysid/fit_params.h"

#include <algorithm>
#include <cmath>

#include "aero/model/plant_model.h"

namespace aero::sysid {
namespace {

using Getter = std::function<double(const PlantParams&)>;
using Setter = std::function<void(PlantParams&, double)>;

FitParam param(std::string name, std::string unit, double prior, double sd, double lo, double hi,
               double phys_lo, double phys_hi, std::string part, std::string source, Getter get,
               Setter set) {
  FitParam f{std::move(name), std::move(unit), prior, sd,  lo, hi, phys_lo, phys_hi,
             std::move(part), std::move(source), std::move(get), std::move(set)};
  f.prior = std::clamp(f.prior, f.lo, f.hi);
  return f;
}

// The largest share of J_y0 the pitched beam's inertia may take (the yaw shaft and the base
// keep the rest).
constexpr double kCouplingShare = 0.98;

const char* motor_name(int m) { return m == 0 ? "v0" : "v1"; }

// An on/off part of the catalogue, turned on at the given values.
Candidate part_candidate(const std::string& name, int axis,
                         std::map<std::string, double> start = {}) {
  Candidate c;
  c.label = part_label({name, axis});
  c.is_on = [name, axis](const PlantParams& p) { return has_part(p, name, axis); };
  c.turn_on = [name, axis, start](PlantParams& p) {
    if (name == "rotor_reaction" && !p.motor[axis].lag) {
      set_part(p, "motor_lag", axis, {{"time_constant_s", 0.01}});
    }
    set_part(p, name, axis, start);
  };
  c.delay = name == "input_delay";
  c.motor = axis;
  return c;
}

void rigid_body_params(const PlantParams& d, std::vector<FitParam>& out, const PlantParams& p) {
  // Priors: the declared values with the uncertainty of how the thesis found them (sec.
  // 6.2.1); J_p, J_y0 and D stay fixed (every moment scales with 1/J: the motion cannot
  // tell them apart). Ranges: what an AERO of the same build can have.
  for (int m = 0; m < 2; ++m) {
    const bool asym = p.motor[m].thrust_gain_negative != p.motor[m].thrust_gain_positive;
    out.push_back(param(
        std::string("thrust_gain_") + motor_name(m), "1", d.motor[m].thrust_gain_positive, 0.3,
        0.2, 3.0, 0.5, 1.6, "", "Eq. 140 (force gauge and counterweights; another unit: ±30%)",
        [m](const PlantParams& q) { return q.motor[m].thrust_gain_positive; },
        [m, asym](PlantParams& q, double v) {
          q.motor[m].thrust_gain_positive = v;
          if (!asym) q.motor[m].thrust_gain_negative = v;
        }));
    out.push_back(param(
        std::string("cross_torque_gain_") + motor_name(m), "1", d.motor[m].cross_torque_gain, 0.5,
        0.0, 3.0, 0.2, 2.0, "", "Eq. 141 (cross-torque read off the thrust curve: ±50%)",
        [m](const PlantParams& q) { return q.motor[m].cross_torque_gain; },
        [m](PlantParams& q, double v) { q.motor[m].cross_torque_gain = v; }));
  }
  // The thrust curve's shape (Eq. 140 was measured on another unit with a force gauge): its
  // quadratic term and its offset (which sets the dead zone), shared by both motors as the
  // thesis found them; the linear term stays, its scale being each motor's gain.
  out.push_back(param("thrust.a2_n_per_v2", "N/V2", d.rigid.thrust.a2_n_per_v2,
                      0.3 * d.rigid.thrust.a2_n_per_v2, 0.0, 5.0 * d.rigid.thrust.a2_n_per_v2,
                      0.3 * d.rigid.thrust.a2_n_per_v2, 3.0 * d.rigid.thrust.a2_n_per_v2, "",
                      "Eq. 140 (a regression of force-gauge data: ±30%)",
                      [](const PlantParams& q) { return q.rigid.thrust.a2_n_per_v2; },
                      [](PlantParams& q, double v) { q.rigid.thrust.a2_n_per_v2 = v; }));
  out.push_back(param("thrust.a0_n", "N", d.rigid.thrust.a0_n, 0.3 * std::abs(d.rigid.thrust.a0_n),
                      3.0 * d.rigid.thrust.a0_n, 0.0, 2.0 * d.rigid.thrust.a0_n, 0.0, "",
                      "Eq. 140's offset: the dead zone's edge, 2.45 V (±30%)",
                      [](const PlantParams& q) { return q.rigid.thrust.a0_n; },
                      [](PlantParams& q, double v) { q.rigid.thrust.a0_n = v; }));
  out.push_back(param("mass_moment_kg_m", "kg m", d.rigid.mass_moment_kg_m,
                      0.2 * d.rigid.mass_moment_kg_m, 0.0005, 0.02, 0.0015, 0.006, "",
                      "Eq. 139 (weights test: ±20%)",
                      [](const PlantParams& q) { return q.rigid.mass_moment_kg_m; },
                      [](PlantParams& q, double v) { q.rigid.mass_moment_kg_m = v; }));
  out.push_back(param("coulomb_pitch_n_m", "N m", d.friction[0].coulomb,
                      std::max(d.friction[0].coulomb, 1e-4), 0.0, 0.01, 0.0, 0.003, "",
                      "sec. 6.2.1, M_rp, tuned by hand (±100%)",
                      [](const PlantParams& q) { return q.friction[0].coulomb; },
                      [](PlantParams& q, double v) { q.friction[0].coulomb = v; }));
  out.push_back(param("coulomb_yaw_n_m", "N m", d.friction[1].coulomb,
                      std::max(0.5 * d.friction[1].coulomb, 1e-4), 0.0, 0.05, 0.001, 0.02, "",
                      "Eq. 142, coast-down (±50%)",
                      [](const PlantParams& q) { return q.friction[1].coulomb; },
                      [](PlantParams& q, double v) { q.friction[1].coulomb = v; }));
  out.push_back(param("damping_pitch_n_m_s", "N m s", d.friction[0].viscous,
                      std::max(d.friction[0].viscous, 1e-4), 0.0, 0.05, 0.0, 0.015, "",
                      "sec. 6.2.1, M_Dp, tuned by hand (±100%)",
                      [](const PlantParams& q) { return q.friction[0].viscous; },
                      [](PlantParams& q, double v) { q.friction[0].viscous = v; }));
  out.push_back(param("damping_yaw_n_m_s", "N m s", d.friction[1].viscous,
                      std::max(d.friction[1].viscous, 1e-4), 0.0, 0.05, 0.0, 0.015, "",
                      "Eq. 143 linear term (±100%)",
                      [](const PlantParams& q) { return q.friction[1].viscous; },
                      [](PlantParams& q, double v) { q.friction[1].viscous = v; }));
  out.push_back(param("damping_yaw_quad_n_m_s2", "N m s2", d.friction[1].quadratic,
                      std::max(d.friction[1].quadratic, 4e-5), 0.0, 2e-3, 0.0, 5e-4, "",
                      "Eq. 143 quadratic term (±100%)",
                      [](const PlantParams& q) { return q.friction[1].quadratic; },
                      [](PlantParams& q, double v) { q.friction[1].quadratic = v; }));
  // With inertia_coupling c is also what the yaw inertia loses when pitched: below J_y0.
  const double c_hi = p.rigid.inertia_coupling ? kCouplingShare * p.rigid.j_y0_kg_m2 : 0.2;
  out.push_back(param(
      "centrifugal_kg_m2", "kg m2", d.rigid.centrifugal_kg_m2,
      std::max(0.5 * d.rigid.centrifugal_kg_m2, 1e-3), 0.0, c_hi, 0.004, 0.04, "",
      "sec. 6.2.1, M_s, tuned by hand (±50%; ≈ J_p for a beam: c/J_p ≈ 1)",
      [](const PlantParams& q) { return q.rigid.centrifugal_kg_m2; },
      [](PlantParams& q, double v) { q.rigid.centrifugal_kg_m2 = v; }));
}

// The parts' values, on a rigid body.
void rigid_part_params(const PlantParams& d, const PlantParams& p, std::vector<FitParam>& out) {
  for (int m = 0; m < 2; ++m) {
    const std::string lag = part_label({"motor_lag", m});
    if (p.motor[m].lag) {
      const MotorParams& dm = d.motor[m];
      out.push_back(param(
          lag + " time_constant_s", "s", dm.lag ? dm.time_constant_s : 0.1, 0.1, 0.005, 1.0, 0.02,
          0.5, lag, "DC motor with propeller: 0.05-0.3 s",
          [m](const PlantParams& q) { return q.motor[m].time_constant_s; },
          [m](PlantParams& q, double v) { q.motor[m].time_constant_s = v; }));
      out.push_back(param(
          lag + " speed_gain_rad_s_v", "rad/s/V", dm.lag ? dm.speed_gain_rad_s_v : 18.0, 9.0, 1.0,
          100.0, 5.0, 60.0, lag, "≈ 180 rad/s at 10 V (README of data/real-aero; ±50%)",
          [m](const PlantParams& q) { return q.motor[m].speed_gain_rad_s_v; },
          [m](PlantParams& q, double v) { q.motor[m].speed_gain_rad_s_v = v; }));
    }
    if (p.motor[m].reaction) {
      const std::string label = part_label({"rotor_reaction", m});
      out.push_back(param(
          label + " inertia_kg_m2", "kg m2",
          d.motor[m].reaction ? d.motor[m].rotor_inertia_kg_m2 : 2e-5, 2e-5, 0.0, 5e-4, 2e-6, 1e-4,
          label, "a 20 cm two-blade propeller of ~6 g and the motor's rotor",
          [m](const PlantParams& q) { return q.motor[m].rotor_inertia_kg_m2; },
          [m](PlantParams& q, double v) { q.motor[m].rotor_inertia_kg_m2 = v; }));
    }
    if (p.motor[m].inflow) {
      const std::string label = part_label({"thrust_inflow", m});
      out.push_back(param(
          label + " inflow_s_rad", "s/rad", d.motor[m].inflow ? d.motor[m].inflow_s_rad : 0.15,
          0.15, 0.0, 1.0, 0.0, 0.5, label,
          "rotor at D = 0.158 m, induced velocity ≈ 0.9 m/s: ≈ 0.15 per rad/s",
          [m](const PlantParams& q) { return q.motor[m].inflow_s_rad; },
          [m](PlantParams& q, double v) { q.motor[m].inflow_s_rad = v; }));
    }
    if (p.motor[m].yaw_friction_gain != 0.0) {
      const std::string label = part_label({"thrust_friction", m});
      const double prior = d.motor[m].yaw_friction_gain;
      out.push_back(param(
          label + " gain", "1", prior != 0.0 ? prior : 0.1, 0.1, 0.0, 1.0, 0.0, 0.5, label,
          "bearing friction per N m of tilt: a lever of 5-15 cm over bearings a few cm apart, "
          "μ ≈ 0.05-0.2",
          [m](const PlantParams& q) { return q.motor[m].yaw_friction_gain; },
          [m](PlantParams& q, double v) { q.motor[m].yaw_friction_gain = v; }));
    }
    if (p.motor[m].thrust_gain_negative != p.motor[m].thrust_gain_positive) {
      const std::string label = part_label({"thrust_asymmetry", m});
      out.push_back(param(
          std::string("thrust_gain_negative_") + motor_name(m), "1",
          d.motor[m].thrust_gain_negative, 0.3, 0.1, 3.0, 0.3, 1.6, label,
          "the thrust of a reversed propeller (sec. 6.4: far less for a two-bladed one)",
          [m](const PlantParams& q) { return q.motor[m].thrust_gain_negative; },
          [m](PlantParams& q, double v) { q.motor[m].thrust_gain_negative = v; }));
    }
  }
  for (int a = 0; a < 2; ++a) {
    const FrictionParams& f = p.friction[a];
    if (f.breakaway > 0.0) {
      const std::string label = part_label({"stribeck_friction", a});
      const double coulomb = std::max(d.friction[a].coulomb, 1e-4);
      out.push_back(param(
          label + " breakaway_n_m", "N m",
          d.friction[a].breakaway > 0.0 ? d.friction[a].breakaway : 2.0 * coulomb, coulomb, 0.0,
          0.1, 0.0, 0.05, label, "bearings and slip ring: breakaway about 1-3 × the Coulomb level",
          [a](const PlantParams& q) { return q.friction[a].breakaway; },
          [a](PlantParams& q, double v) { q.friction[a].breakaway = v; }));
      out.push_back(param(
          label + " velocity_rad_s", "rad/s",
          d.friction[a].breakaway > 0.0 ? d.friction[a].stribeck_velocity_rad_s : 0.3, 0.3, 0.005,
          5.0, 0.005, 3.0, label, "Stribeck velocities of rolling bearings: 0.01-1 rad/s",
          [a](const PlantParams& q) { return q.friction[a].stribeck_velocity_rad_s; },
          [a](PlantParams& q, double v) { q.friction[a].stribeck_velocity_rad_s = v; }));
    }
  }
  if (p.friction[0].quadratic != 0.0) {
    out.push_back(param("damping_pitch_quad_n_m_s2", "N m s2", d.friction[0].quadratic, 4e-5, 0.0,
                        2e-3, 0.0, 5e-4, part_label({"quadratic_damping", 0}),
                        "air drag of the pitch body, as Eq. 143's of the yaw",
                        [](const PlantParams& q) { return q.friction[0].quadratic; },
                        [](PlantParams& q, double v) { q.friction[0].quadratic = v; }));
  }
  if (p.sensor_offset_rad != 0.0) {
    out.push_back(param("sensor_offset pitch offset_rad", "rad", d.sensor_offset_rad, 0.05, -0.3,
                        0.3, -0.2, 0.2, "sensor_offset pitch", "the encoder's start-up position",
                        [](const PlantParams& q) { return q.sensor_offset_rad; },
                        [](PlantParams& q, double v) { q.sensor_offset_rad = v; }));
  }
}

// Eq. 156's seven entries, with weak priors around the declared values: a linear structure is
// a regression, its values come from the data.
void linear_body_params(const PlantParams& d, std::vector<FitParam>& out) {
  struct Entry {
    const char* name;
    bool b;
    int r, c;
  };
  static const Entry kEntries[] = {{"a_k", false, kPitchRate, kPitch},
                                   {"a_d", false, kPitchRate, kPitchRate},
                                   {"a_y", false, kYawRate, kYawRate},
                                   {"b_pp", true, kPitchRate, kV0},
                                   {"b_py", true, kPitchRate, kV1},
                                   {"b_yp", true, kYawRate, kV0},
                                   {"b_yy", true, kYawRate, kV1}};
  for (const Entry& e : kEntries) {
    const double v = e.b ? d.linear.b(e.r, e.c) : d.linear.a(e.r, e.c);
    const double scale = e.b ? 0.1 : 2.0;
    const bool b = e.b;
    const int r = e.r, c = e.c;
    out.push_back(param(
        e.name, e.b ? "rad/s^2/V" : (e.c == kPitch ? "1/s^2" : "1/s"), v, 10.0 * scale,
        v - 100.0 * scale, v + 100.0 * scale, -1e9, 1e9, "",
        "Eq. 156 structure; a weak prior around the declared value",
        [b, r, c](const PlantParams& q) { return b ? q.linear.b(r, c) : q.linear.a(r, c); },
        [b, r, c](PlantParams& q, double x) { (b ? q.linear.b(r, c) : q.linear.a(r, c)) = x; }));
  }
}

void linear_part_params(const PlantParams& d, const PlantParams& p, std::vector<FitParam>& out) {
  const auto add = [&](const std::string& part, int axis, const std::string& key, double start,
                       double sd, double lo, double hi, double plo, double phi, const char* src) {
    if (!has_part(p, part, axis)) return;
    const std::string label = part_label({part, axis});
    const double declared = has_part(d, part, axis) ? part_values(d, part, axis).at(key) : start;
    out.push_back(param(
        label + " " + key, part_spec(part).params(BodyKind::kLinear).front().unit, declared, sd, lo,
        hi, plo, phi, label, src,
        [part, axis, key](const PlantParams& q) { return part_values(q, part, axis).at(key); },
        [part, axis, key](PlantParams& q, double v) { set_part(q, part, axis, {{key, v}}); }));
  };
  for (int a = 0; a < 2; ++a) {
    add("coulomb_friction", a, "coulomb_rad_s2", 0.1, 1.0, 0.0, 50.0, 0.0, 20.0, "dry friction");
    add("quadratic_damping", a, "quad_damping_1_rad", 0.01, 1.0, 0.0, 50.0, 0.0, 20.0, "drag");
  }
  for (int m = 0; m < 2; ++m) {
    add("dead_zone", m, "dead_zone_v", 1.0, 3.0, 0.0, 6.0, 0.0, 6.0, "thrust curve root");
    add("quadratic_thrust", m, "quad_gain_1_v", 0.0, 0.05, -0.02, 0.1, -0.02, 0.1, "a2 V^2");
    add("thrust_asymmetry", m, "negative_gain", 1.0, 1.0, 0.1, 2.5, 0.1, 2.5, "propeller");
    add("motor_lag", m, "time_constant_s", 0.05, 0.2, 0.002, 0.4, 0.002, 0.4, "rotor inertia");
  }
  add("gravity_sine", 0, "stiffness_rad_s2", 0.0, 2.0, -5.0, 5.0, -5.0, 5.0, "m_m g sin");
  add("centrifugal", 0, "centrifugal_gain", 0.0, 2.0, 0.0, 5.0, 0.0, 5.0, "M_s");
  add("yaw_inertia_pitch", 1, "exponent", 0.0, 2.0, -2.0, 4.0, -2.0, 4.0, "Eq. 144");
  add("sensor_offset", 0, "offset_rad", 0.0, 0.1, -0.3, 0.3, -0.3, 0.3, "encoder zero");
}

}  // namespace

std::vector<FitParam> fit_params(const PlantParams& p, const PlantParams& declared) {
  std::vector<FitParam> out;
  if (p.body == BodyKind::kRigid) {
    rigid_body_params(declared, out, p);
    rigid_part_params(declared, p, out);
  } else {
    linear_body_params(declared, out);
    linear_part_params(declared, p, out);
  }
  return out;
}

std::vector<Candidate> candidates(BodyKind body) {
  std::vector<Candidate> out;
  if (body == BodyKind::kRigid) {
    for (int m = 0; m < 2; ++m) {
      // Each part starts next to where it does nothing (a lag of 10 ms, no reaction, no inflow,
      // a breakaway level at the Coulomb one), so the structure with it starts where the
      // current one is and its fit can only gain.
      out.push_back(part_candidate("motor_lag", m, {{"time_constant_s", 0.01}}));
      out.push_back(part_candidate("rotor_reaction", m, {{"inertia_kg_m2", 1e-6}}));
      out.push_back(part_candidate("thrust_inflow", m, {{"inflow_s_rad", 0.01}}));
      out.push_back(part_candidate("input_delay", m, {{"delay_s", 0.0}}));
      // From a gain off neutral, the Coulomb level lowered by what it adds at 10 V (the
      // records' hover): the yaw slides as before there, less when coasting, more at full
      // thrust. From a hair off neutral the fit stays in the current valley (the Coulomb level
      // and the gain trade along a ridge that stick and slip make rough).
      Candidate tf = part_candidate("thrust_friction", m, {{"gain", 0.1}});
      tf.turn_on = [m](PlantParams& p) {
        set_part(p, "thrust_friction", m, {{"gain", 0.1}});
        const PlantModel model(p);
        const double added =
            0.1 * p.motor[m].thrust_gain_positive * model.thrust_n(10.0) * p.rigid.arm_m;
        p.friction[1].coulomb = std::max(0.0, p.friction[1].coulomb - added);
      };
      tf.opt_in = true;
      out.push_back(tf);
    }
    for (int a = 0; a < 2; ++a) {
      Candidate c;
      c.label = part_label({"stribeck_friction", a});
      c.is_on = [a](const PlantParams& p) { return p.friction[a].breakaway > 0.0; };
      c.turn_on = [a](PlantParams& p) {
        p.friction[a].breakaway = 1.05 * std::max(p.friction[a].coulomb, 1e-4);
        p.friction[a].stribeck_velocity_rad_s = 0.3;
      };
      out.push_back(c);
    }
    for (int m = 0; m < 2; ++m) {
      Candidate c;
      c.label = part_label({"thrust_asymmetry", m});
      c.is_on = [m](const PlantParams& p) {
        return p.motor[m].thrust_gain_negative != p.motor[m].thrust_gain_positive;
      };
      // A hair apart: from here on the fit moves the negative gain on its own.
      c.turn_on = [m](PlantParams& p) {
        p.motor[m].thrust_gain_negative = p.motor[m].thrust_gain_positive * (1.0 - 1e-9);
      };
      out.push_back(c);
    }
    Candidate quad;
    quad.label = part_label({"quadratic_damping", 0});
    quad.is_on = [](const PlantParams& p) { return p.friction[0].quadratic != 0.0; };
    quad.turn_on = [](PlantParams& p) { p.friction[0].quadratic = 1e-6; };
    out.push_back(quad);
    out.push_back(part_candidate("sensor_offset", 0, {{"offset_rad", 1e-4}}));
    Candidate coupling = part_candidate("inertia_coupling", 1);
    coupling.turn_on = [](PlantParams& p) {
      RigidBodyParams& b = p.rigid;
      b.centrifugal_kg_m2 = std::min(b.centrifugal_kg_m2, kCouplingShare * b.j_y0_kg_m2);
      set_part(p, "inertia_coupling", 1, {});
    };
    coupling.opt_in = true;
    out.push_back(coupling);
    return out;
  }
  for (const char* name : {"coulomb_friction", "quadratic_damping"}) {
    for (int a = 0; a < 2; ++a) out.push_back(part_candidate(name, a, {}));
  }
  for (const char* name :
       {"dead_zone", "quadratic_thrust", "thrust_asymmetry", "input_delay", "motor_lag"}) {
    for (int m = 0; m < 2; ++m) out.push_back(part_candidate(name, m, {}));
  }
  out.push_back(part_candidate("gravity_sine", 0, {}));
  out.push_back(part_candidate("centrifugal", 0, {}));
  out.push_back(part_candidate("yaw_inertia_pitch", 1, {}));
  out.push_back(part_candidate("sensor_offset", 0, {}));
  // Linear parts start at a small value off neutral, so that the part counts as on.
  const std::map<std::string, std::map<std::string, double>> start = {
      {"coulomb_friction", {{"coulomb_rad_s2", 0.05}}},
      {"quadratic_damping", {{"quad_damping_1_rad", 0.01}}},
      {"dead_zone", {{"dead_zone_v", 0.5}}},
      {"quadratic_thrust", {{"quad_gain_1_v", 0.005}}},
      {"thrust_asymmetry", {{"negative_gain", 0.9}}},
      {"motor_lag", {{"time_constant_s", 0.05}}},
      {"gravity_sine", {{"stiffness_rad_s2", 0.1}}},
      {"centrifugal", {{"centrifugal_gain", 0.1}}},
      {"yaw_inertia_pitch", {{"exponent", 0.2}}},
      {"sensor_offset", {{"offset_rad", 0.001}}}};
  for (Candidate& c : out) {
    const std::string name = c.label.substr(0, c.label.find(' '));
    const auto it = start.find(name);
    if (it == start.end() || c.delay) continue;
    const int axis = c.motor;
    const auto values = it->second;
    c.turn_on = [name, axis, values](PlantParams& p) { set_part(p, name, axis, values); };
  }
  return out;
}

const Candidate* find_candidate(const std::vector<Candidate>& library, const std::string& label) {
  for (const Candidate& c : library) {
    if (c.label == label) return &c;
  }
  return nullptr;
}

}  // namespace aero::sysid
