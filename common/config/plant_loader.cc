#include "aero/config/plant_loader.h"

#include <google/protobuf/text_format.h>

#include <cmath>
#include <sstream>

#include "aero/config/rules.h"
#include "aero/config/text_proto.h"
#include "aero/model/parts.h"

namespace aero::config {
namespace {

void read_gains(const PropellerChange& c, MotorParams& m) {
  m.thrust_gain_positive = c.thrust_gain_positive();
  m.thrust_gain_negative = c.thrust_gain_negative();
  m.cross_torque_gain = c.cross_torque_gain();
}

// Ranges and presence: the schema's rules (check_rules), checked before.
void read_rigid(const NonlinearModelConfig& n, PlantParams& p) {
  p = thesis_rigid_params();
  RigidBodyParams& b = p.rigid;
  b.j_p_kg_m2 = n.j_p_kg_m2().value();
  b.j_y0_kg_m2 = n.j_y0_kg_m2().value();
  b.mass_moment_kg_m = n.mass_moment_kg_m().value();
  b.gravity_m_s2 = n.gravity_m_s2().value();
  b.arm_m = n.arm_m().value();
  p.friction[0].coulomb = n.coulomb_pitch_n_m().value();
  p.friction[1].coulomb = n.coulomb_yaw_n_m().value();
  p.friction[0].viscous = n.damping_pitch_n_m_s().value();
  p.friction[1].viscous = n.damping_yaw_n_m_s().value();
  p.friction[1].quadratic = n.damping_yaw_quad_n_m_s2().value();
  b.centrifugal_kg_m2 = n.centrifugal_kg_m2().value();
  p.pitch_limit_rad = n.pitch_limit_rad().value();
  p.friction[0].quadratic = n.damping_pitch_quad_n_m_s2().value();  // absent: 0
  const auto& t = n.thrust();
  b.thrust.a2_n_per_v2 = t.a2_n_per_v2().value();
  b.thrust.a1_n_per_v = t.a1_n_per_v().value();
  b.thrust.a0_n = t.a0_n().value();
  read_gains(n.pitch_motor_change(), p.motor[0]);
  read_gains(n.yaw_motor_change(), p.motor[1]);
  b.yaw_inertia_pitch_exponent = n.yaw_inertia_pitch_exponent();
}

template <int R, int C>
Eigen::Matrix<double, R, C> read_matrix(const TextProtoFile& file, const std::string& field,
                                        bool has, const Matrix& m) {
  if (!has) file.fail(field, "is missing");
  if (m.rows() != R || m.cols() != C || m.data_size() != R * C) {
    file.fail(field, "must be " + std::to_string(R) + "x" + std::to_string(C) + " with " +
                         std::to_string(R * C) + " data values (row-major)");
  }
  Eigen::Matrix<double, R, C> out;
  for (int r = 0; r < R; ++r) {
    for (int c = 0; c < C; ++c) {
      out(r, c) = m.data(r * C + c);
    }
  }
  return out;
}

void read_linear(const TextProtoFile& file, const LinearModelConfig& l, PlantParams& p) {
  const SystemMatrix a = read_matrix<4, 4>(file, "linear.a", l.has_a(), l.a());
  const InputMatrix b = read_matrix<4, 2>(file, "linear.b", l.has_b(), l.b());
  p = linear_params(a, b);
  if (l.has_pitch_limit_rad()) p.pitch_limit_rad = l.pitch_limit_rad().value();
}

// effects[i]: a part of the model with its values, in file order (a later entry of the same
// part and axis is refused: one value per parameter).
void read_part(const TextProtoFile& file, const Effect& e, int i, PlantParams& p) {
  const std::string field = "effects[" + std::to_string(i) + "]";
  try {
    const PartSpec& spec = part_spec(e.name());
    const int axis = part_axis(spec, e.axis());
    if (has_part(p, spec.name, axis)) file.fail(field, "repeats " + e.name() + " " + e.axis());
    std::map<std::string, double> values(e.params().begin(), e.params().end());
    set_part(p, spec.name, axis, values);
  } catch (const std::invalid_argument& err) {
    file.fail(field, "(" + e.name() + " " + e.axis() + "): " + err.what());
  }
}

// The model's constructor names the offending parameter: point at its line where it has one.
[[noreturn]] void rethrow_at(const TextProtoFile& file, bool rigid,
                             const std::invalid_argument& e) {
  std::string what = e.what();
  const auto colon = what.find(": ");
  std::string text = colon == std::string::npos ? what : what.substr(colon + 2);
  const std::string field = text.substr(0, text.find(' '));
  file.fail((rigid ? "nonlinear." : "linear.") + field, text);
}

}  // namespace

LoadedPlant load_plant(const std::string& path) {
  LoadedPlant out;
  out.path = path;
  TextProtoFile file(path, &out.proto);
  check_rules(file, out.proto);
  const auto& proto = out.proto;
  out.name = proto.name();
  if (proto.has_nonlinear()) {
    read_rigid(proto.nonlinear(), out.params);
  } else if (proto.has_linear()) {
    read_linear(file, proto.linear(), out.params);
    out.a = out.params.linear.a;
    out.b = out.params.linear.b;
  } else {
    file.fail("model", "is missing: give a 'nonlinear { ... }' or 'linear { ... }' block");
  }
  for (int i = 0; i < proto.effects_size(); ++i) read_part(file, proto.effects(i), i, out.params);
  for (int i = 0; i < proto.uncertainty_size(); ++i) {
    const Uncertainty& u = proto.uncertainty(i);
    out.uncertainty[u.name()] = u.sd();
  }
  try {
    out.model = std::make_shared<PlantModel>(out.params, out.name);
  } catch (const std::invalid_argument& e) {
    rethrow_at(file, out.rigid(), e);
  }
  return out;
}

namespace {

void put(Quantity* q, double value, const std::string& field, const SourceOf& source) {
  q->set_value(value);
  const std::string s = source ? source(field) : "";
  if (!s.empty()) q->set_source(s);
}

void put_gains(const MotorParams& m, PropellerChange* c) {
  c->set_thrust_gain_positive(m.thrust_gain_positive);
  c->set_thrust_gain_negative(m.thrust_gain_negative);
  c->set_cross_torque_gain(m.cross_torque_gain);
}

void put_rigid(const PlantParams& p, NonlinearModelConfig* n, const SourceOf& src) {
  const RigidBodyParams& b = p.rigid;
  put(n->mutable_j_p_kg_m2(), b.j_p_kg_m2, "j_p_kg_m2", src);
  put(n->mutable_j_y0_kg_m2(), b.j_y0_kg_m2, "j_y0_kg_m2", src);
  put(n->mutable_mass_moment_kg_m(), b.mass_moment_kg_m, "mass_moment_kg_m", src);
  put(n->mutable_gravity_m_s2(), b.gravity_m_s2, "gravity_m_s2", src);
  put(n->mutable_arm_m(), b.arm_m, "arm_m", src);
  put(n->mutable_thrust()->mutable_a2_n_per_v2(), b.thrust.a2_n_per_v2, "thrust.a2_n_per_v2", src);
  put(n->mutable_thrust()->mutable_a1_n_per_v(), b.thrust.a1_n_per_v, "thrust.a1_n_per_v", src);
  put(n->mutable_thrust()->mutable_a0_n(), b.thrust.a0_n, "thrust.a0_n", src);
  put(n->mutable_coulomb_pitch_n_m(), p.friction[0].coulomb, "coulomb_pitch_n_m", src);
  put(n->mutable_coulomb_yaw_n_m(), p.friction[1].coulomb, "coulomb_yaw_n_m", src);
  put(n->mutable_damping_pitch_n_m_s(), p.friction[0].viscous, "damping_pitch_n_m_s", src);
  put(n->mutable_damping_yaw_n_m_s(), p.friction[1].viscous, "damping_yaw_n_m_s", src);
  put(n->mutable_damping_yaw_quad_n_m_s2(), p.friction[1].quadratic, "damping_yaw_quad_n_m_s2",
      src);
  if (p.friction[0].quadratic != 0.0) {
    put(n->mutable_damping_pitch_quad_n_m_s2(), p.friction[0].quadratic,
        "damping_pitch_quad_n_m_s2", src);
  }
  put(n->mutable_centrifugal_kg_m2(), b.centrifugal_kg_m2, "centrifugal_kg_m2", src);
  put(n->mutable_pitch_limit_rad(), p.pitch_limit_rad, "pitch_limit_rad", src);
  put_gains(p.motor[0], n->mutable_pitch_motor_change());
  put_gains(p.motor[1], n->mutable_yaw_motor_change());
  n->set_yaw_inertia_pitch_exponent(b.yaw_inertia_pitch_exponent);
}

void put_matrix(Matrix* m, const Eigen::MatrixXd& v, const std::string& source) {
  m->set_rows(static_cast<unsigned>(v.rows()));
  m->set_cols(static_cast<unsigned>(v.cols()));
  for (int r = 0; r < v.rows(); ++r) {
    for (int c = 0; c < v.cols(); ++c) m->add_data(v(r, c));
  }
  if (!source.empty()) m->set_source(source);
}

}  // namespace

std::string plant_text(const PlantParams& p, const std::string& name,
                       const std::string& description, const SourceOf& source,
                       const std::map<std::string, double>& uncertainty) {
  PlantConfig c;
  c.set_name(name);
  c.set_description(description);
  if (p.body == BodyKind::kRigid) {
    put_rigid(p, c.mutable_nonlinear(), source);
  } else {
    LinearModelConfig* l = c.mutable_linear();
    put_matrix(l->mutable_a(), p.linear.a, source ? source("linear.a") : "");
    put_matrix(l->mutable_b(), p.linear.b, source ? source("linear.b") : "");
    if (p.pitch_limit_rad > 0.0) {
      put(l->mutable_pitch_limit_rad(), p.pitch_limit_rad, "pitch_limit_rad", source);
    }
  }
  for (const PartRef& part : parts_on(p)) {
    const PartSpec& spec = part_spec(part.name);
    Effect* e = c.add_effects();
    e->set_name(part.name);
    e->set_axis(spec.axes.size() == 1 ? spec.axes[0] : spec.axes[part.axis]);
    for (const auto& [key, value] : part_values(p, part.name, part.axis)) {
      (*e->mutable_params())[key] = value;
    }
  }
  for (const auto& [key, sd] : uncertainty) {
    if (!std::isfinite(sd)) continue;
    Uncertainty* u = c.add_uncertainty();
    u->set_name(key);
    u->set_sd(sd);
  }
  google::protobuf::TextFormat::Printer printer;
  printer.SetUseShortRepeatedPrimitives(true);
  std::string text;
  printer.PrintToString(c, &text);
  return "# Schema: aero.config.PlantConfig (common/config/aero_config.proto); the parts of\n"
         "# `effects`: common/model/parts.h, docs/MODEL.md.\n" +
         text;
}

}  // namespace aero::config
