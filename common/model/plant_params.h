#pragma once
// The parameters of the one AERO model (plant_model.h): a body, the two motors' input paths and
// the two joints' friction. Every part beyond the body is optional and off at its default, so
// the thesis' models are these parameters with nothing added, and identification writes values
// of the same parameters (docs/MODEL.md, "One model").
//
// Two bodies share every part:
//   rigid   Eq. 18-19 with the functions of sec. 6.2.1: moments [N m] over inertias [kg m²]
//   linear  ẋ = A x + B ũ (Eq. 145-158): accelerations, a unit inertia; the parts' moments are
//           then accelerations [rad/s²] too
#include <Eigen/Core>

#include "aero/model/types.h"

namespace aero {

using SystemMatrix = Eigen::Matrix4d;
using InputMatrix = Eigen::Matrix<double, 4, 2>;

enum class BodyKind { kRigid, kLinear };

// Eq. 140: F(V) = a2 V² + a1 V + a0 [N] above its positive root (the dead zone), mirrored.
struct ThrustCurve {
  double a2_n_per_v2 = 0.0002661;
  double a1_n_per_v = 0.004214;
  double a0_n = -0.01192;
};

// Eq. 18-19: everything but the motors' gains and the friction, which are parts of their own.
struct RigidBodyParams {
  double j_p_kg_m2 = 0.0219;
  double j_y0_kg_m2 = 0.02255;
  double mass_moment_kg_m = 0.0031;  // m_m, Eq. 139
  double gravity_m_s2 = 9.81;
  double arm_m = 0.158;  // D
  ThrustCurve thrust;
  double centrifugal_kg_m2 = 0.018;         // M_s = c θ̇y² sin θp cos θp
  double yaw_inertia_pitch_exponent = 1.0;  // J_y(θp) = J_y0 cos^n θp, Eq. 144
  // inertia_coupling: the yaw inertia the centrifugal moment implies, J_y0 − c sin²θp (in
  // place of Eq. 144), and the yaw's share of the momentum the two axes exchange,
  // 2c sin θp cos θp θ̇p θ̇y (a beam pitching up turns faster about yaw, as a skater pulling
  // the arms in). Sec. 5.1.1 leaves it out.
  bool inertia_coupling = false;
};

// ẋ = A x + B ũ, and the terms the linear structure lacks (each 0 when absent).
struct LinearBodyParams {
  SystemMatrix a = SystemMatrix::Zero();
  InputMatrix b = InputMatrix::Zero();
  double gravity_sine_rad_s2 = 0.0;        // + k (θp − sin θp): k = −a_k is a sine pendulum
  double centrifugal_gain = 0.0;           // − c θ̇y² sin θp cos θp
  double yaw_inertia_pitch_exponent = 0.0;  // the yaw acceleration divided by cos^n θp
};

// One motor, from the command to the moments: delay → lag → (linear body: dead zone) → thrust
// with its gains → (rigid body: inflow) → moments, and the rotor's reaction.
struct MotorParams {
  // Thrust gain for a positive and a negative effective voltage, and the cross-torque's,
  // relative to Eq. 140-141 (rigid body: a propeller change, Test 2; linear body: the
  // negative gain is thrust_asymmetry).
  double thrust_gain_positive = 1.0;
  double thrust_gain_negative = 1.0;
  double cross_torque_gain = 1.0;
  double delay_s = 0.0;  // input_delay, whole control periods
  // motor_lag: the rotor speed ω is a state, ω̇ = (k V − ω)/τ; the thrust sees ω/k.
  bool lag = false;
  double time_constant_s = 0.1;
  double speed_gain_rad_s_v = 18.3;  // k: steady rotor speed per volt (also without the lag)
  // rotor_reaction (rigid, needs the lag): J_r ω̇ on the other axis, as the rotor's drag.
  bool reaction = false;
  double rotor_inertia_kg_m2 = 0.0;
  // thrust_inflow (rigid): F·max(0, 1 − κ a sign F), a the axial speed of the rotor.
  bool inflow = false;
  double inflow_s_rad = 0.0;
  // Linear body: ũ = Q(A(Z(e))): dead zone Z, asymmetry A (thrust_gain_negative), Q ũ + q ũ|ũ|.
  double dead_zone_v = 0.0;
  double quadratic_gain_1_v = 0.0;
  // thrust_friction (rigid): the yaw's dry friction (M_c and M_s) grows by μ |F| D, this
  // rotor's thrust moment, which tilts the yaw shaft in its bearings.
  double yaw_friction_gain = 0.0;  // μ
};

// One joint's friction, moments on a rigid body [N m], accelerations on a linear one [rad/s²]:
//   moving:  sign(ω) [M_c + (M_s − M_c) exp(−(ω/v_s)²)] + d ω + q ω|ω|
//   still:   holds whatever drives it up to max(M_s, M_c) (stiction)
// M_s > M_c with v_s > 0 is the Stribeck drop: friction falls as the joint speeds up.
struct FrictionParams {
  double coulomb = 0.0;    // M_c
  double viscous = 0.0;    // d
  double quadratic = 0.0;  // q
  double breakaway = 0.0;  // M_s (0: no Stribeck part)
  double stribeck_velocity_rad_s = 0.0;
};

struct PlantParams {
  BodyKind body = BodyKind::kRigid;
  RigidBodyParams rigid;
  LinearBodyParams linear;
  MotorParams motor[2];        // V0 (main, pitch), V1 (tail, yaw)
  FrictionParams friction[2];  // pitch, yaw
  // The encoder reads this when the body is level (it counts from the start-up position).
  double sensor_offset_rad = 0.0;
  // Inelastic mechanical stop at ±limit; 0: none (the linear design models have none).
  double pitch_limit_rad = 60.0 * kPi / 180.0;
};

// The thesis' nonlinear model as given (deploy/config/plant/nonlinear.pbtxt, sec. 6.2.1).
PlantParams thesis_rigid_params();

// A linear model ẋ = A x + B u with nothing added and no stop.
PlantParams linear_params(const SystemMatrix& a, const InputMatrix& b);

}  // namespace aero
