#pragma once
// The grey-box model identification fits (issue 14, docs/SYSID.md "Grey-box"): the thesis'
// nonlinear model, Eq. 18-19 with the functions of sec. 6.2.1, plus what a dual rotor has
// that sec. 5.1.1 leaves out: the rotor speed as a state (motor lag) and the rotors'
// reaction torque while they spin up and down, and a pure input delay.
//
//   v_m      = V_m(t − δ_m)                                  input_delay (δ_m whole periods)
//   ω̇_m      = (k_m v_m − ω_m) / τ_m                          motor_lag: rotor speed ω_m [rad/s]
//   e_m      = ω_m / k_m   (with the lag),  v_m (without)      the voltage the thrust sees
//   F_m      = F(e_m) · max(0, 1 − κ_m a_m sign F(e_m))        thrust_inflow: a rotor that moves
//              along its thrust axis (a0 = θ̇p, a1 = θ̇y) loses thrust and drag (sec. 5.1.1)
//   J_p θ̈p   = g_t0 F(e0) D + g_c1 F(e1) D + J_r1 ω̇1           Eq. 18, thrust and cross-torque
//              − M_rp − d_p θ̇p − m_m g sin θp − c θ̇y² sin θp cos θp
//   J_y(θp) θ̈y = [g_t1 F(e1) D − g_c0 F(e0) D − J_r0 ω̇0] cos θp   Eq. 19
//              − M_ry − d_y θ̇y − d_y2 θ̇y|θ̇y|
//   F(e)     = a2 e² + a1 e + a0 above its root (≈ 2.45 V), 0 below, mirrored    Eq. 140
//   J_y(θp)  = J_y0 cos θp                                                      Eq. 144
//
// g_t, g_c: thrust and cross-torque gains of each motor relative to Eq. 140-141 (the
// PropellerGains of NonlinearParams). The rotor of the pitch motor spins about an axis
// parallel to the yaw axis when the pitch is level, so its reaction J_r0 ω̇0 acts on the
// yaw (with cos θp, like its cross-torque); the tail rotor's axis is parallel to the pitch
// axis, so J_r1 ω̇1 acts on the pitch. A motor drives its rotor and the body takes the
// opposite: the reaction has the sign of the steady cross-torque (drag) of that rotor.
// M_rp, M_ry: Coulomb friction with stiction, as in NonlinearModel. |θp| ≤ 60°: the stop.
// thrust_on_voltage[axis]: that axis's thrust and cross-torque terms are Eq. 140-141 of the
// (delayed) voltage, without the lag and the inflow, as in the thesis: an axis whose own
// values are kept as given keeps the input path they were found with (sec. 6.2.1 tuned them
// with the thrust following the voltage); the rotor speed state still drives the other axis'
// terms and the reaction.
// State x = (θp, θy, θ̇p, θ̇y, ω0, ω1); an axis that is held (locked joint) stays at 0.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "aero/model/nonlinear_model.h"

namespace aero::sysid {

using GreyState = Eigen::Matrix<double, 6, 1>;
enum GreyIndex {
  kGPitch = 0,
  kGYaw = 1,
  kGPitchRate = 2,
  kGYawRate = 3,
  kGRotor0 = 4,
  kGRotor1 = 5
};

struct RotorParams {
  bool lag = false;                  // motor_lag: ω_m is a state
  double time_constant_s = 0.1;      // τ_m
  double speed_gain_rad_s_v = 18.3;  // k_m: steady rotor speed per volt
  bool reaction = false;             // rotor_reaction (needs the lag)
  double inertia_kg_m2 = 0.0;        // J_r,m: rotor, shaft and propeller
  int delay_periods = 0;             // input_delay δ_m
  bool inflow = false;               // thrust_inflow
  double inflow_s_rad = 0.0;         // κ_m: thrust lost per rad/s of axial motion
};

struct GreyBoxParams {
  NonlinearParams body;
  RotorParams rotor[2];
  bool thrust_on_voltage[2] = {false, false};  // pitch, yaw (see the header comment)
};

// Which joints are locked in a record (a test rig with one axis clamped).
struct HeldAxes {
  bool pitch = false, yaw = false;
};

class GreyBoxModel {
 public:
  // Throws std::invalid_argument naming a non-physical parameter.
  explicit GreyBoxModel(const GreyBoxParams& p, HeldAxes held = {});
  // ẋ for the delayed input v (before the lag).
  GreyState derivative(const GreyState& x, double v0_v, double v1_v) const;
  // One period of dt_s with v held, in substeps of RK4; stop and stiction after each.
  GreyState advance(const GreyState& x, double v0_v, double v1_v, double dt_s, int substeps) const;
  // Rotor speed the model outputs (the state with the lag, k_m v_m without).
  double rotor_speed(const GreyState& x, int motor, double v_v) const;
  const GreyBoxParams& params() const { return p_; }

 private:
  struct Moments {
    double pitch_n_m, yaw_n_m;
    double cos_pitch;  // cos θp, computed once per evaluation
  };
  Moments driving(const GreyState& x, double v0_v, double v1_v, double* dw0, double* dw1) const;
  void constrain(GreyState& x, double v0_v, double v1_v) const;
  GreyBoxParams p_;
  NonlinearModel thrust_;  // Eq. 140 with its dead zone
  HeldAxes held_;
};

// The physical parameters the fit may move, each with its prior (the thesis value and a
// stated uncertainty), the bounds of the search and the range a real AERO can have.
enum class Param {
  kThrustGainV0,
  kThrustGainV1,
  kCrossGainV0,
  kCrossGainV1,
  kMassMoment,
  kCoulombPitch,
  kCoulombYaw,
  kDampingPitch,
  kDampingYaw,
  kDampingYawQuad,
  kCentrifugal,
  kTimeConstantV0,
  kTimeConstantV1,
  kSpeedGainV0,
  kSpeedGainV1,
  kRotorInertiaV0,
  kRotorInertiaV1,
  kInflowV0,
  kInflowV1,
  kCount
};
inline constexpr int kParamCount = static_cast<int>(Param::kCount);

struct ParamInfo {
  Param id;
  std::string name, unit;
  double prior, prior_sd;   // Gaussian prior (value of the thesis or of physics, 1 σ)
  double lo, hi;            // search bounds
  double phys_lo, phys_hi;  // plausible on an AERO: outside is flagged
  std::string effect;       // "" for the declared Eq. 18-19, else the library effect
  std::string source;       // where the prior comes from
};
const std::array<ParamInfo, kParamCount>& param_table();
const ParamInfo& param_info(Param id);
double get_param(const GreyBoxParams& p, Param id);
void set_param(GreyBoxParams& p, Param id, double value);

// The effect library beyond Eq. 18-19 (names as in report.json).
struct GreyEffect {
  std::string name;  // motor_lag, rotor_reaction, input_delay
  int motor = 0;     // 0: v0, 1: v1
};
std::string effect_label(const GreyEffect& e);  // "rotor_reaction v1"
bool has_effect(const GreyBoxParams& p, const GreyEffect& e);
void add_effect(GreyBoxParams& p, const GreyEffect& e);  // at its prior
// The free parameters of the structure p (those of its effects included).
std::vector<Param> free_params(const GreyBoxParams& p);

// Thesis values of nonlinear.pbtxt as the prior model (no effects).
GreyBoxParams thesis_prior(const NonlinearParams& body);

// PlantConfig text (nonlinear block + effects motor_lag / rotor_reaction / thrust_inflow /
// input_delay, and thrust_on_voltage with axis pitch or yaw).
std::string greybox_pbtxt(const GreyBoxParams& p, double period_s, const std::string& name,
                          const std::string& description);
// A PlantConfig with a nonlinear block (and such effects) → parameters. Throws ConfigError
// or std::invalid_argument naming the entry.
GreyBoxParams load_greybox(const std::string& path, double period_s);

}  // namespace aero::sysid
