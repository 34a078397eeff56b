#include "aero/sysid/identified_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "aero/config/aero_config.pb.h"
#include "aero/config/text_proto.h"

namespace aero::sysid {

double EffectTerm::param(const std::string& key) const {
  const auto it = params.find(key);
  if (it == params.end()) {
    throw std::invalid_argument("effect " + name + " (" + axis + "): parameter '" + key +
                                "' is missing");
  }
  return it->second;
}

const std::vector<EffectInfo>& effect_library() {
  static const std::vector<EffectInfo> kLibrary = {
      {"coulomb_friction",
       {"pitch", "yaw"},
       "coulomb_rad_s2",
       "rad/s^2",
       "dry friction: a constant moment against the motion, tanh(w/0.02 rad/s) as its sign",
       "the joint bearings and the slip ring of the yaw axis (Eq. 142, M_rp, M_ry)"},
      {"quadratic_damping",
       {"pitch", "yaw"},
       "quad_damping_1_rad",
       "1/rad",
       "air drag growing with the square of the speed, -q w|w|",
       "drag of the rotor arms spinning about yaw (Eq. 143's quadratic term)"},
      {"dead_zone",
       {"v0", "v1"},
       "dead_zone_v",
       "V",
       "no thrust until the voltage exceeds a threshold: sign(u) max(|u|-d, 0)",
       "motor static friction and the root of the thrust curve, about 2.46 V (Eq. 140)"},
      {"quadratic_thrust",
       {"v0", "v1"},
       "quad_gain_1_v",
       "1/V",
       "thrust grows with the square of the rotor speed: u + q u|u|",
       "the a2 V^2 term of the thrust curve (Eq. 140) and of the cross-torque (Eq. 141)"},
      {"thrust_asymmetry",
       {"v0", "v1"},
       "negative_gain",
       "1",
       "a different gain for negative voltage (the propeller is not symmetric)",
       "the Test 2 two-bladed yaw propeller: far less thrust one way (sec. 6.4)"},
      {"input_delay",
       {"v0", "v1"},
       "delay_s",
       "s",
       "a pure transport delay between the command and the torque",
       "USB/driver latency and the PWM amplifier: a few periods"},
      {"motor_lag",
       {"v0", "v1"},
       "time_constant_s",
       "s",
       "first-order actuator dynamics: the rotor speed follows the voltage with a lag",
       "rotor and shaft inertia (sec. 5.1.1 leaves it out)"},
      {"gravity_sine",
       {"pitch"},
       "stiffness_rad_s2",
       "rad/s^2",
       "the pendulum moment is m g d sin(theta), not linear in theta: adds k (theta - sin theta)",
       "the pitch body's offset centre of mass, m_m g sin(theta_p) (Eq. 18, 139)"},
      {"centrifugal",
       {"pitch"},
       "centrifugal_gain",
       "1",
       "the centrifugal moment of a body spinning about yaw: -c w_y^2 sin cos",
       "drives the pitch body level while the yaw spins (M_s, sec. 6.2.1)"},
      {"yaw_inertia_pitch",
       {"yaw"},
       "exponent",
       "1",
       "the yaw inertia depends on the pitch: J_y(theta_p) = J_y0 cos^n(theta_p)",
       "the rotors move closer to the yaw axis when pitched (Eq. 144, n = 1)"},
      {"sensor_offset",
       {"pitch"},
       "offset_rad",
       "rad",
       "the encoder zero is not the equilibrium: gravity pulls towards theta = o",
       "the pitch encoder counts from where the body was at start-up"},
  };
  return kLibrary;
}

const EffectInfo& effect_info(const std::string& name) {
  for (const auto& e : effect_library()) {
    if (e.name == name) return e;
  }
  throw std::invalid_argument("unknown effect '" + name + "'");
}

namespace {

int motor_index(const EffectTerm& e) {
  if (e.axis == "v0") return 0;
  if (e.axis == "v1") return 1;
  throw std::invalid_argument("effect " + e.name + ": axis must be v0 or v1, not '" + e.axis + "'");
}

int axis_index(const EffectTerm& e) {
  if (e.axis == "pitch") return 0;
  if (e.axis == "yaw") return 1;
  throw std::invalid_argument("effect " + e.name + ": axis must be pitch or yaw, not '" + e.axis +
                              "'");
}

void check_axis(const EffectTerm& e) {
  const EffectInfo& info = effect_info(e.name);
  if (std::find(info.axes.begin(), info.axes.end(), e.axis) == info.axes.end()) {
    throw std::invalid_argument("effect " + e.name + " does not apply to axis '" + e.axis + "'");
  }
  const double v = e.param(info.param);
  if (!std::isfinite(v)) throw std::invalid_argument("effect " + e.name + ": non-finite value");
}

}  // namespace

StaticInputMap static_input_map(const std::vector<EffectTerm>& effects, int motor) {
  StaticInputMap m;
  for (const auto& e : effects) {
    if ((e.axis == "v0" ? 0 : e.axis == "v1" ? 1 : -1) != motor) continue;
    if (e.name == "dead_zone") m.dead_zone_v = e.params.at("dead_zone_v");
    if (e.name == "thrust_asymmetry") m.negative_gain = e.params.at("negative_gain");
    if (e.name == "quadratic_thrust") m.quad_gain_1_v = e.params.at("quad_gain_1_v");
  }
  return m;
}

double static_input(const std::vector<EffectTerm>& effects, int motor, double u_v) {
  return static_input_map(effects, motor)(u_v);
}

IdentifiedModel::IdentifiedModel(IdentifiedParams params, std::string name)
    : p_(std::move(params)), name_(std::move(name)) {
  if (!p_.a.allFinite() || !p_.b.allFinite()) {
    throw std::invalid_argument("identified model: A and B must be finite");
  }
  if (!(p_.pitch_limit_rad > 0.0 && p_.pitch_limit_rad < kPi / 2)) {
    throw std::invalid_argument("identified model: pitch_limit_rad must be in (0, 90 deg)");
  }
  for (const auto& e : p_.effects) {
    check_axis(e);
    const std::string& key = effect_info(e.name).param;
    const double v = e.param(key);
    if (e.name == "coulomb_friction") coulomb_[axis_index(e)] = v;
    if (e.name == "quadratic_damping") quad_[axis_index(e)] = v;
    if (e.name == "gravity_sine") gravity_sine_ = v;
    if (e.name == "centrifugal") centrifugal_ = v;
    if (e.name == "sensor_offset") offset_rad_ = v;
    if (e.name == "yaw_inertia_pitch") yaw_inertia_n_ = v;
    if (e.name == "dead_zone" || e.name == "quadratic_thrust" || e.name == "thrust_asymmetry") {
      has_input_effects_[motor_index(e)] = true;
    }
    if (e.name == "dead_zone" || e.name == "quadratic_thrust" || e.name == "thrust_asymmetry") {
      input_map_[motor_index(e)] = static_input_map(p_.effects, motor_index(e));
    }
    if ((e.name == "input_delay" || e.name == "motor_lag") && v < 0.0) {
      throw std::invalid_argument("effect " + e.name + ": " + key + " must be >= 0");
    }
    if (e.name == "dead_zone" && v < 0.0) {
      throw std::invalid_argument("effect dead_zone: dead_zone_v must be >= 0");
    }
  }
}

StateVector IdentifiedModel::derivative(const StateVector& x, const InputVector& u) const {
  InputVector ue = u;
  for (int m = 0; m < 2; ++m) {
    if (has_input_effects_[m]) ue[m] = input_map_[m](u[m]);
  }
  StateVector dx = p_.a * x + p_.b * ue;
  const double th = x[kPitch], wp = x[kPitchRate], wy = x[kYawRate];
  const double scale = kCoulombVelocityScale_rad_s;
  // Only the terms present are evaluated: free runs in identification call this millions
  // of times.
  if (coulomb_[0] != 0.0) dx[kPitchRate] -= coulomb_[0] * std::tanh(wp / scale);
  if (quad_[0] != 0.0) dx[kPitchRate] -= quad_[0] * wp * std::abs(wp);
  if (coulomb_[1] != 0.0) dx[kYawRate] -= coulomb_[1] * std::tanh(wy / scale);
  if (quad_[1] != 0.0) dx[kYawRate] -= quad_[1] * wy * std::abs(wy);
  dx[kPitchRate] -= p_.a(kPitchRate, kPitch) * offset_rad_;
  if (gravity_sine_ != 0.0 || centrifugal_ != 0.0 || yaw_inertia_n_ != 0.0) {
    const double s = std::sin(th), c = std::cos(th);
    dx[kPitchRate] += gravity_sine_ * (th - s) - centrifugal_ * wy * wy * s * c;
    if (yaw_inertia_n_ != 0.0) dx[kYawRate] /= std::pow(std::max(c, 0.1), yaw_inertia_n_);
  }
  return dx;
}

void IdentifiedModel::constrain(StateVector& x, const InputVector& u) const {
  (void)u;
  if (x[kPitch] > p_.pitch_limit_rad) {
    x[kPitch] = p_.pitch_limit_rad;
    x[kPitchRate] = std::min(x[kPitchRate], 0.0);
  } else if (x[kPitch] < -p_.pitch_limit_rad) {
    x[kPitch] = -p_.pitch_limit_rad;
    x[kPitchRate] = std::max(x[kPitchRate], 0.0);
  }
}

ActuatorStage::ActuatorStage(const std::vector<EffectTerm>& effects, double period_s) {
  if (!(period_s > 0.0)) throw std::invalid_argument("actuator stage: period_s must be > 0");
  int max_delay = 0;
  for (const auto& e : effects) {
    if (e.name == "input_delay") {
      const int m = motor_index(e);
      delay_[m] = static_cast<int>(std::lround(e.param("delay_s") / period_s));
      if (delay_[m] < 0) throw std::invalid_argument("input_delay: delay_s must be >= 0");
      max_delay = std::max(max_delay, delay_[m]);
      active_ = true;
    }
    if (e.name == "motor_lag") {
      const double tau = e.param("time_constant_s");
      if (!(tau >= 0.0)) throw std::invalid_argument("motor_lag: time_constant_s must be >= 0");
      lag_alpha_[motor_index(e)] = tau > 0.0 ? 1.0 - std::exp(-period_s / tau) : 1.0;
      active_ = true;
    }
  }
  buffer_.assign(static_cast<std::size_t>(max_delay) + 1, InputVector::Zero());
}

void ActuatorStage::reset() {
  std::fill(buffer_.begin(), buffer_.end(), InputVector::Zero());
  head_ = 0;
  lagged_.setZero();
}

InputVector ActuatorStage::step(const InputVector& u) {
  if (!active_) return u;
  const std::size_t n = buffer_.size();
  buffer_[head_] = u;
  InputVector out;
  for (int m = 0; m < 2; ++m) {
    const std::size_t idx = (head_ + n - static_cast<std::size_t>(delay_[m])) % n;
    const double delayed = buffer_[idx][m];
    // The lag output over the coming period: the exact ZOH update, taken at its end so that
    // a lag of zero is the identity.
    lagged_[m] += lag_alpha_[m] * (delayed - lagged_[m]);
    out[m] = lagged_[m];
  }
  head_ = (head_ + 1) % n;
  return out;
}

LoadedIdentified load_identified_plant(const std::string& path) {
  config::PlantConfig proto;
  config::TextProtoFile file(path, &proto);
  if (!proto.has_linear()) {
    file.fail("linear", "is missing: an identified model is Eq. 156's A, B plus effects");
  }
  LoadedIdentified out;
  const auto read = [&](const config::Matrix& m, int rows, int cols, const std::string& field,
                        double* dst) {
    if (static_cast<int>(m.rows()) != rows || static_cast<int>(m.cols()) != cols ||
        m.data_size() != rows * cols) {
      file.fail(field, "must be " + std::to_string(rows) + "x" + std::to_string(cols));
    }
    for (int i = 0; i < rows * cols; ++i) dst[i] = m.data(i);
  };
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> a;
  Eigen::Matrix<double, 4, 2, Eigen::RowMajor> b;
  read(proto.linear().a(), 4, 4, "linear.a", a.data());
  read(proto.linear().b(), 4, 2, "linear.b", b.data());
  out.params.a = a;
  out.params.b = b;
  for (int i = 0; i < proto.effects_size(); ++i) {
    const auto& e = proto.effects(i);
    EffectTerm t{e.name(), e.axis(), {e.params().begin(), e.params().end()}};
    try {
      check_axis(t);
    } catch (const std::invalid_argument& ex) {
      file.fail("effects[" + std::to_string(i) + "]", ex.what());
    }
    out.params.effects.push_back(t);
  }
  try {
    out.model = std::make_shared<IdentifiedModel>(out.params, proto.name());
  } catch (const std::invalid_argument& ex) {
    file.fail("effects", ex.what());
  }
  return out;
}

}  // namespace aero::sysid
