#pragma once
// The one model of the AERO: every simulator, design, estimator, bound and identification
// uses it (docs/MODEL.md). Its parameters (plant_params.h) say which parts are on.
//
// State s = (θp, θy, θ̇p, θ̇y, ω0, ω1): the body and the two rotor speeds [rad, rad/s]; the
// rotor speeds move only with motor_lag. Input v = the voltage at each motor after the input
// delay (the delay is the simulator's, plant_simulator.h). Per motor m:
//   ω̇_m = (k_m v_m − ω_m)/τ_m,   e_m = ω_m/k_m        (motor_lag; else e_m = v_m, ω̇_m = 0)
// Rigid body (Eq. 18-19, sec. 6.2.1), θ = θp − o (sensor offset o):
//   F_m   = g_m(sign e_m) F(e_m) · max(0, 1 − κ_m a_m sign F)    Eq. 140, thrust_inflow
//           (a_0 = θ̇p, a_1 = θ̇y: the rotor moving along its axis)
//   M_p   = F_0 D + g_c1 F(e_1) D + J_r1 ω̇_1 − m_m g sin θ − c θ̇y² sin θ cos θ       Eq. 18
//           − J_r0 ω_0 θ̇y sin θ
//   M_y   = [F_1 D − g_c0 F(e_0) D − J_r0 ω̇_0] cos θ + J_r0 ω_0 θ̇p sin θ            Eq. 19
//   (J_r ω̇: rotor_reaction as the rotor spins up and down; J_r0 ω_0 θ̇ sin θ: its gyroscopic
//   moment as the body turns the main rotor's axis; the tail rotor's axis is the pitch axis)
//   J_y   = J_y0 cos^n θ                                                            Eq. 144
//   inertia_coupling: J_y = J_y0 − c sin²θ (the inertia M_s implies) and M_y gains
//   2c sin θ cos θ θ̇p θ̇y (the momentum the axes exchange: −J_y'(θ) θ̇p θ̇y)
// Linear body (Eq. 145-158), unit inertia:
//   ũ_m   = Q_m(A_m(Z_m(e_m)))   dead zone, asymmetry (negative gain), quadratic thrust
//   (M_p, M_y) = rows 3-4 of A x + B ũ,  + k_g (θp − sin θp) − c_s θ̇y² sin θp cos θp − a_k o
//   J_p = 1, J_y = cos^n θp
// Both:
//   θ̈p = (M_p − f_p)/J_p,  θ̈y = (M_y − f_y)/J_y,  f the joint's friction (FrictionParams)
//   with stiction: a joint at rest stays so while its moment is within the breakaway level;
//   |θp| ≤ limit: an inelastic stop.
// A fixed-step integrator cannot see the stop and the stiction: constrain() applies them
// after every step.
#include <Eigen/Core>
#include <memory>
#include <string>

#include "aero/model/plant_params.h"
#include "aero/model/types.h"

namespace aero {

using ModelState = Eigen::Matrix<double, 6, 1>;
enum RotorIndex : int { kRotor0 = 4, kRotor1 = 5 };

// Joints locked for an experiment (a clamped axis): they stay where they are.
struct HeldAxes {
  bool pitch = false, yaw = false;
};

// Velocity below which a joint counts as still for stiction [rad/s].
inline constexpr double kStictionVelocity_rad_s = 1e-3;

class PlantModel {
 public:
  // Throws std::invalid_argument naming the parameter when one is non-physical or a part is
  // set on a body it does not apply to.
  explicit PlantModel(PlantParams params, std::string name = "plant", HeldAxes held = {});

  // The thesis' rigid model with these parameters; a linear one ẋ = A x + B u.
  static std::shared_ptr<const PlantModel> linear(const SystemMatrix& a, const InputMatrix& b,
                                                  std::string name = "linear");

  // ṡ for the delayed voltages v. Pure.
  ModelState derivative(const ModelState& s, const InputVector& v_v) const;
  // After every integrator step: the stop, and stiction for a joint that (nearly) stopped.
  void constrain(ModelState& s, const InputVector& v_v) const;
  // One RK4 step of dt_s per substep with v held, constrain() after each.
  void integrate(ModelState& s, const InputVector& v_v, double dt_s, int substeps) const;

  // The body's derivative with the rotors at rest (the 4-state view designs and the linear
  // regression of a model use).
  StateVector body_derivative(const StateVector& x, const InputVector& v_v) const;

  const PlantParams& params() const { return p_; }
  const std::string& name() const { return name_; }
  BodyKind body() const { return p_.body; }
  bool has_lag() const { return p_.motor[0].lag || p_.motor[1].lag; }
  // Whole control periods each motor's input is delayed by at this period.
  int delay_periods(int motor, double period_s) const;
  bool has_delay() const { return p_.motor[0].delay_s > 0.0 || p_.motor[1].delay_s > 0.0; }
  // The rotor speed the model outputs: the state with the lag, k V without [rad/s].
  double rotor_speed_rad_s(const ModelState& s, int motor, double v_v) const;

  // Rigid body: thrust of the original propeller [N], Eq. 140 with its dead zone, mirrored.
  double thrust_n(double voltage_v) const;
  double dead_zone_v() const { return dead_zone_v_; }
  double yaw_inertia_kg_m2(double pitch_rad) const;

  // Moments on each axis but the dry friction (it is decided from them) [N m, or rad/s² on
  // the linear body], and the rotors' accelerations.
  struct Moments {
    double pitch = 0.0, yaw = 0.0;
    double pitch_velocity = 0.0, yaw_velocity = 0.0;  // θ̇p, θ̇y (the linear body's A rows 1-2)
    double cos_pitch = 1.0, sin_pitch = 0.0;          // of θ (rigid body)
    double friction_load[2] = {0.0, 0.0};             // what thrust_friction scales [N m]
    double rotor_acc[2] = {0.0, 0.0};
  };
  Moments moments(const ModelState& s, const InputVector& v_v) const;

 private:
  Moments rigid_moments(const ModelState& s, const double e[2], const double dw[2]) const;
  Moments linear_moments(const ModelState& s, const double e[2]) const;
  double dry_friction(int axis, double velocity, double driving, double load) const;
  double friction_level(int axis, double speed, double load) const;
  double hold_level(int axis, double load) const;
  void validate() const;

  PlantParams p_;
  std::string name_;
  HeldAxes held_;
  double dead_zone_v_ = 0.0;
  bool stribeck_[2] = {false, false};
};

// Voltage on both motors that holds the pitch at `pitch_rad` against gravity (static balance
// of Eq. 18 with the motors' gains: (g_0 + g_c1) F(V) D = m_m g sin θp). The inverse of the
// steady-state pitch-voltage relation the thesis measured for its feed-forward (sec. 6.5.1).
// Throws std::invalid_argument for a linear body.
double hover_voltage_v(const PlantModel& model, double pitch_rad);

}  // namespace aero
