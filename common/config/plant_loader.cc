#include "aero/config/plant_loader.h"

#include <cmath>

#include "aero/config/text_proto.h"

namespace aero::config {
namespace {

double quantity(const TextProtoFile& file, const std::string& field_path, bool has,
                const Quantity& q) {
  if (!has || !q.has_value()) file.fail(field_path, "is missing (a value is required)");
  if (!std::isfinite(q.value())) file.fail(field_path + ".value", "is not finite");
  return q.value();
}

PropellerGains to_gains(const PropellerChange& c) {
  return {c.thrust_gain_positive(), c.thrust_gain_negative(), c.cross_torque_gain()};
}

aero::NonlinearParams read_nonlinear(const TextProtoFile& file, const NonlinearModelConfig& n) {
  aero::NonlinearParams p;
  const std::string base = "nonlinear.";
#define AERO_Q(field) quantity(file, base + #field, n.has_##field(), n.field())
  p.j_p_kg_m2 = AERO_Q(j_p_kg_m2);
  p.j_y0_kg_m2 = AERO_Q(j_y0_kg_m2);
  p.mass_moment_kg_m = AERO_Q(mass_moment_kg_m);
  p.gravity_m_s2 = AERO_Q(gravity_m_s2);
  p.arm_m = AERO_Q(arm_m);
  p.coulomb_pitch_n_m = AERO_Q(coulomb_pitch_n_m);
  p.coulomb_yaw_n_m = AERO_Q(coulomb_yaw_n_m);
  p.damping_pitch_n_m_s = AERO_Q(damping_pitch_n_m_s);
  p.damping_yaw_n_m_s = AERO_Q(damping_yaw_n_m_s);
  p.damping_yaw_quad_n_m_s2 = AERO_Q(damping_yaw_quad_n_m_s2);
  p.centrifugal_kg_m2 = AERO_Q(centrifugal_kg_m2);
  p.pitch_limit_rad = AERO_Q(pitch_limit_rad);
#undef AERO_Q
  if (!n.has_thrust()) file.fail(base + "thrust", "is missing");
  const auto& t = n.thrust();
  p.thrust_a2_n_per_v2 =
      quantity(file, base + "thrust.a2_n_per_v2", t.has_a2_n_per_v2(), t.a2_n_per_v2());
  p.thrust_a1_n_per_v =
      quantity(file, base + "thrust.a1_n_per_v", t.has_a1_n_per_v(), t.a1_n_per_v());
  p.thrust_a0_n = quantity(file, base + "thrust.a0_n", t.has_a0_n(), t.a0_n());
  p.pitch_motor = to_gains(n.pitch_motor_change());
  p.yaw_motor = to_gains(n.yaw_motor_change());
  p.yaw_inertia_pitch_exponent = n.yaw_inertia_pitch_exponent();
  return p;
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
      if (!std::isfinite(out(r, c))) file.fail(field + ".data", "has a non-finite value");
    }
  }
  return out;
}

// The model constructor names the offending parameter: point at its line.
[[noreturn]] void rethrow_at(const TextProtoFile& file, const std::invalid_argument& e) {
  std::string what = e.what();
  const auto colon = what.find(": ");
  std::string field = colon == std::string::npos ? "" : what.substr(colon + 2);
  field = field.substr(0, field.find(' '));
  file.fail("nonlinear." + field, what.substr(colon == std::string::npos ? 0 : colon + 2));
}

}  // namespace

LoadedPlant load_plant(const std::string& path) {
  LoadedPlant out;
  out.path = path;
  TextProtoFile file(path, &out.proto);
  const auto& proto = out.proto;
  out.name = proto.name();
  if (proto.has_nonlinear()) {
    out.nonlinear = read_nonlinear(file, proto.nonlinear());
    try {
      out.model = std::make_shared<NonlinearModel>(*out.nonlinear);
    } catch (const std::invalid_argument& e) {
      rethrow_at(file, e);
    }
  } else if (proto.has_linear()) {
    out.a = read_matrix<4, 4>(file, "linear.a", proto.linear().has_a(), proto.linear().a());
    out.b = read_matrix<4, 2>(file, "linear.b", proto.linear().has_b(), proto.linear().b());
    out.model = std::make_shared<LinearModel>(*out.a, *out.b, out.name);
  } else {
    file.fail("model", "is missing: give a 'nonlinear { ... }' or 'linear { ... }' block");
  }
  if (out.name.empty()) file.fail("name", "is missing");
  return out;
}

}  // namespace aero::config
