#include "aero/control/cascade.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero {
namespace {

double clamp(double v, double limit) { return std::clamp(v, -limit, limit); }

// Integrates e·Ki·T unless the output is already saturated in the direction it would grow.
double integrate(double integral, double increment, double unsaturated_output, double out_limit,
                 double integral_limit) {
  const bool pushing_out = (unsaturated_output >= out_limit && increment > 0.0) ||
                           (unsaturated_output <= -out_limit && increment < 0.0);
  return pushing_out ? integral : clamp(integral + increment, integral_limit);
}

}  // namespace

CascadeController::CascadeController(CascadeConfig config) : config_(std::move(config)) {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0)) throw std::invalid_argument(std::string("cascade: ") + name + " must be > 0");
  };
  positive(config_.pitch_kp_outer_1_s, "pitch_kp_outer_1_s");
  positive(config_.pitch_rate_limit_rad_s, "pitch_rate_limit_rad_s");
  positive(config_.pitch_kp_v_s_rad, "pitch_kp_v_s_rad");
  positive(config_.yaw_kp_outer_1_s, "yaw_kp_outer_1_s");
  positive(config_.yaw_rate_limit_rad_s, "yaw_rate_limit_rad_s");
  positive(config_.yaw_kp_v_s_rad, "yaw_kp_v_s_rad");
  positive(config_.voltage_limit_v, "voltage_limit_v");
  positive(config_.mixing_factor, "mixing_factor");
  if (config_.pitch_ki_v_rad < 0 || config_.yaw_ki_v_rad < 0 || config_.integrator_limit_v < 0) {
    throw std::invalid_argument("cascade: integral gains and integrator_limit_v must be >= 0");
  }
}

void CascadeController::reset() { state_ = State{}; }

// Un-mixes the applied voltages into axis efforts and sets the integrators to the values
// that would have produced them: the back-calculation that makes a swap bumpless.
void CascadeController::track_applied(const InputVector& applied) {
  if (!state_.started || applied == state_.last_output) return;
  const double m = config_.mixing_factor;
  // V0 = p − m y, V1 = p + y  ⇒  y = (V1 − V0)/(1 + m),  p = V1 − y.
  const double u_yaw = (applied[kV1] - applied[kV0]) / (1.0 + m);
  const double u_pitch = applied[kV1] - u_yaw - state_.last_feedforward_v;
  state_.pitch_integral_v = clamp(u_pitch - state_.last_pitch_p_term_v, config_.integrator_limit_v);
  state_.yaw_integral_v = clamp(u_yaw - state_.last_yaw_p_term_v, config_.integrator_limit_v);
}

ControlOutput CascadeController::step(const ControlInput& in) {
  if (!is_finite(in)) return finish_output(InputVector::Constant(NAN), config_.voltage_limit_v);
  track_applied(in.applied);

  Reference& ref = state_.filtered_reference;
  const double tau = config_.reference_filter_time_constant_s;
  if (!state_.started || tau <= 0.0) {
    ref = in.reference;
  } else {
    const double alpha = in.period_s / (tau + in.period_s);
    ref.pitch_rad += alpha * (in.reference.pitch_rad - ref.pitch_rad);
    ref.yaw_rad += alpha * (in.reference.yaw_rad - ref.yaw_rad);
  }
  state_.started = true;

  const CascadeConfig& c = config_;
  const double pitch_rate_ref =
      clamp(c.pitch_kp_outer_1_s * (ref.pitch_rad - in.x[kPitch]), c.pitch_rate_limit_rad_s);
  const double yaw_rate_ref =
      clamp(c.yaw_kp_outer_1_s * (ref.yaw_rad - in.x[kYaw]), c.yaw_rate_limit_rad_s);
  const double pitch_rate_err = pitch_rate_ref - in.x[kPitchRate];
  const double yaw_rate_err = yaw_rate_ref - in.x[kYawRate];

  const double ff = c.gravity_feedforward_v ? c.gravity_feedforward_v(ref.pitch_rad) : 0.0;
  const double p_pitch = c.pitch_kp_v_s_rad * pitch_rate_err;
  const double p_yaw = c.yaw_kp_v_s_rad * yaw_rate_err;
  const double u_pitch = p_pitch + state_.pitch_integral_v;
  const double u_yaw = p_yaw + state_.yaw_integral_v;

  InputVector raw;
  raw << u_pitch + ff - c.mixing_factor * u_yaw, u_pitch + ff + u_yaw;
  const ControlOutput out = finish_output(raw, c.voltage_limit_v);

  state_.pitch_integral_v =
      integrate(state_.pitch_integral_v, c.pitch_ki_v_rad * pitch_rate_err * in.period_s,
                u_pitch + ff, c.voltage_limit_v, c.integrator_limit_v);
  state_.yaw_integral_v =
      integrate(state_.yaw_integral_v, c.yaw_ki_v_rad * yaw_rate_err * in.period_s, u_yaw,
                c.voltage_limit_v, c.integrator_limit_v);
  state_.last_pitch_p_term_v = p_pitch;
  state_.last_yaw_p_term_v = p_yaw;
  state_.last_feedforward_v = ff;
  state_.last_output = out.u;
  return out;
}

}  // namespace aero
