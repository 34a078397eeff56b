#pragma once
// The model identification produces: the structure of Eq. 156 (Quanser's linear model, in
// acceleration form) plus a list of effects from the candidate library (docs/SYSID.md).
//
//   ũ_m   = Q_m(A_m(Z_m(L_m(D_m(u_m)))))           per motor m ∈ {V0, V1}, in this order:
//           D delay (input_delay), L first-order lag (motor_lag), Z dead zone, A asymmetry
//           for u < 0 (thrust_asymmetry), Q ũ + q ũ|ũ| (quadratic_thrust)
//   θ̈p    = a_k θp + a_d θ̇p + b_pp ũ0 + b_py ũ1                      (Eq. 156, a_k = −K_sp/J_p)
//           − c_p tanh(θ̇p/ε) − q_p θ̇p|θ̇p|                (coulomb_friction, quadratic_damping)
//           + k_g (θp − sin θp)                                        (gravity_sine)
//           − c_s θ̇y² sin θp cos θp                                    (centrifugal)
//           − a_k o                                                    (sensor_offset)
//   θ̈y    = [a_y θ̇y + b_yp ũ0 + b_yy ũ1 − c_y tanh(θ̇y/ε) − q_y θ̇y|θ̇y|] / cos^n θp
//                                                                      (yaw_inertia_pitch)
// All effect parameters are in acceleration units (the linear model carries no inertia).
// The state is the measured one: with sensor_offset, θp reads o when the body is level.
// Delay and lag have state of their own: they live in ActuatorStage, not in derivative().
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "aero/model/linear_model.h"

namespace aero::sysid {

// One effect with its parameters (the `effects` entries of PlantConfig).
struct EffectTerm {
  std::string name;  // library name, e.g. "coulomb_friction"
  std::string axis;  // "pitch", "yaw", "v0", "v1"
  std::map<std::string, double> params;
  double param(const std::string& key) const;  // throws std::invalid_argument if absent
};

// One entry of the candidate library.
struct EffectInfo {
  std::string name;
  std::vector<std::string> axes;  // where it applies
  std::string param;              // its main parameter (the one tests compare)
  std::string unit;
  std::string physics;  // what it is physically
  std::string on_aero;  // what it is on the AERO
};

// The library, in a fixed order.
const std::vector<EffectInfo>& effect_library();
const EffectInfo& effect_info(const std::string& name);  // throws std::invalid_argument

// Width of the smooth sign used for Coulomb friction [rad/s]: tanh(ω/ε) is ±1 above it.
inline constexpr double kCoulombVelocityScale_rad_s = 0.02;

// The effect-free part: x' = A x + B u with A, B of Eq. 156's structure.
struct IdentifiedParams {
  SystemMatrix a = SystemMatrix::Zero();
  InputMatrix b = InputMatrix::Zero();
  std::vector<EffectTerm> effects;
  double pitch_limit_rad = 60.0 * kPi / 180.0;
};

// Static input map ũ = Q(A(Z(u))) of one motor (delay and lag excluded).
struct StaticInputMap {
  double dead_zone_v = 0.0, negative_gain = 1.0, quad_gain_1_v = 0.0;
  bool identity() const {
    return dead_zone_v == 0.0 && negative_gain == 1.0 && quad_gain_1_v == 0.0;
  }
  double operator()(double u_v) const {
    double u =
        u_v > dead_zone_v ? u_v - dead_zone_v : (u_v < -dead_zone_v ? u_v + dead_zone_v : 0.0);
    if (u < 0.0) u *= negative_gain;
    return u + quad_gain_1_v * u * (u < 0.0 ? -u : u);
  }
};
StaticInputMap static_input_map(const std::vector<EffectTerm>& effects, int motor);
double static_input(const std::vector<EffectTerm>& effects, int motor, double u_v);

class IdentifiedModel final : public PlantModel {
 public:
  // Throws std::invalid_argument naming an unknown effect, axis or missing parameter.
  explicit IdentifiedModel(IdentifiedParams params, std::string name = "identified");

  StateVector derivative(const StateVector& x, const InputVector& u) const override;
  void constrain(StateVector& x, const InputVector& u) const override;  // pitch stop
  std::string name() const override { return name_; }
  const IdentifiedParams& params() const { return p_; }

 private:
  IdentifiedParams p_;
  std::string name_;
  // Parsed effect parameters (0 when the effect is absent).
  double coulomb_[2] = {0, 0}, quad_[2] = {0, 0};
  double gravity_sine_ = 0, centrifugal_ = 0, offset_rad_ = 0, yaw_inertia_n_ = 0;
  bool has_input_effects_[2] = {false, false};
  StaticInputMap input_map_[2];
};

// Input delay and motor lag of both motors: u (commanded) → what the static map sees.
// Delay in whole periods; the lag is discretised exactly for a zero-order-held input.
class ActuatorStage {
 public:
  ActuatorStage(const std::vector<EffectTerm>& effects, double period_s);
  InputVector step(const InputVector& u);  // no allocation: the buffer is sized here
  void reset();
  bool active() const { return active_; }

 private:
  int delay_[2] = {0, 0};
  double lag_alpha_[2] = {1, 1};
  std::vector<InputVector> buffer_;
  std::size_t head_ = 0;
  InputVector lagged_ = InputVector::Zero();
  bool active_ = false;
};

// A PlantConfig (aero_config.proto) with a linear block and `effects` → the model.
struct LoadedIdentified {
  IdentifiedParams params;
  std::shared_ptr<const IdentifiedModel> model;
};
LoadedIdentified load_identified_plant(const std::string& path);  // throws ConfigError

}  // namespace aero::sysid
