#pragma once
// A linear design model of the one model: ẋ = A x + B u with Eq. 156's structure, by linear
// regression of the model's accelerations over a box of states and voltages (the thesis'
// method for Eq. 145-153: "the nonlinear functions were discarded, and linear regressions was
// used"). What LQR and MPC are designed against when the plant is a rigid-body model (an
// identified model.pbtxt) or a linear one with parts; a linear model without any is returned
// as it is.
//
//   θ̈p ≈ a_k θp + a_d θ̇p + b_pp V0 + b_py V1,   θ̈y ≈ a_y θ̇y + b_yp V0 + b_yy V1
//
// The box is symmetric about the origin, so the odd model (friction, thrust, gravity all odd)
// needs no offset; the dead zones and the friction go into the gains as their average effect
// over the box.
#include "aero/model/plant_model.h"

namespace aero {

struct LinearisationBox {
  double pitch_rad = 0.6;        // ± (Test 1 holds up to 0.52 rad)
  double pitch_rate_rad_s = 1.5;  // ±
  double yaw_rate_rad_s = 0.5;    // ± (the yaw turns slowly most of the time: the centrifugal
                                 // moment, θ̇y², would stiffen the pitch of the design)
  double voltage_v = 16.0;       // ± on each motor
  int points_per_axis = 7;       // a grid of this many values on each of the five
};

struct LinearDesign {
  SystemMatrix a = SystemMatrix::Zero();
  InputMatrix b = InputMatrix::Zero();
  double r2[2] = {0.0, 0.0};  // the regression's share of each axis' acceleration explained
};

LinearDesign linear_design(const PlantModel& model, const LinearisationBox& box = {});

}  // namespace aero
