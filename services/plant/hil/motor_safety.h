#pragma once
// The HIL backend's own limits on what reaches the AERO's motors, whatever the plant node,
// the arbiter or a controller did before (pure: no I/O, no allocation).
//
//   1. a non-finite command is rejected as a whole: 0 V on both motors;
//   2. each voltage is clamped to ±V_max;
//   3. pitch soft limit: with the predicted pitch θ̂ = θp + θ̇p·τ (τ: lookahead),
//        θ̂ > +θ_soft  →  V_i ≤ 0 for both motors,   θ̂ < −θ_soft  →  V_i ≥ 0,
//      because both motors push the nose up for V > 0 (V0 by thrust, V1 by its cross-torque,
//      thesis sec. 4, Eq. 18: F(V0)·D + M_py(V1)). Gravity brings the body back, so cutting
//      the outward push is enough; the inward one is left for the controller.
#include <cmath>

#include "aero/model/types.h"

namespace aero::hil {

struct MotorLimits {
  double voltage_limit_v = 24.0;
  double pitch_soft_limit_rad = deg_to_rad(50.0);
  double lookahead_s = 0.05;
};

struct LimitedCommand {
  InputVector u_v = InputVector::Zero();
  bool rejected = false;      // non-finite: 0 V
  bool saturated = false;     // clamped to ±V_max
  bool soft_limited = false;  // an outward push was cut at the pitch soft limit
};

// pitch_rate_rad_s may be non-finite (no gyro): the prediction then uses the angle alone.
inline LimitedCommand limit_command(const MotorLimits& limits, const InputVector& command_v,
                                    double pitch_rad, double pitch_rate_rad_s) {
  LimitedCommand out;
  if (!command_v.allFinite()) {
    out.rejected = true;
    return out;
  }
  out.u_v = command_v.cwiseMax(-limits.voltage_limit_v).cwiseMin(limits.voltage_limit_v);
  out.saturated = out.u_v != command_v;
  const double rate = std::isfinite(pitch_rate_rad_s) ? pitch_rate_rad_s : 0.0;
  const double predicted_rad = pitch_rad + rate * limits.lookahead_s;
  // A non-finite pitch (a broken encoder) is outside every limit: no push either way.
  const bool unknown = !std::isfinite(predicted_rad);
  for (int i = 0; i < 2; ++i) {
    double& v = out.u_v[i];
    if ((unknown || predicted_rad > limits.pitch_soft_limit_rad) && v > 0.0) {
      v = 0.0;
      out.soft_limited = true;
    }
    if ((unknown || predicted_rad < -limits.pitch_soft_limit_rad) && v < 0.0) {
      v = 0.0;
      out.soft_limited = true;
    }
  }
  return out;
}

}  // namespace aero::hil
