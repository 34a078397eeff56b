#include "aero/control/mrac.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace aero {
namespace {

double clamp(double v, double limit) { return std::clamp(v, -limit, limit); }

void check_axis(const MracAxisConfig& c, const std::string& axis, MracLaw law) {
  const auto fail = [&](const std::string& field, const std::string& what) {
    throw std::invalid_argument("mrac: " + axis + "." + field + " " + what);
  };
  const auto positive = [&](double v, const char* field) {
    if (!(v > 0.0) || !std::isfinite(v)) fail(field, "must be > 0");
  };
  const auto non_negative = [&](double v, const char* field) {
    if (!(v >= 0.0) || !std::isfinite(v)) fail(field, "must be >= 0");
  };
  positive(c.kp_outer_1_s, "kp_outer_1_s");
  positive(c.rate_limit_rad_s, "rate_limit_rad_s");
  non_negative(c.ki_outer_1_s2, "ki_outer_1_s2");
  positive(c.reference_pole_1_s, "reference_pole_1_s");
  non_negative(c.model_damping_1_s, "model_damping_1_s");
  positive(c.model_gain, "model_gain");
  non_negative(c.theta1_initial, "theta1_initial");
  non_negative(c.theta2_initial, "theta2_initial");
  non_negative(c.gamma, "gamma");
  if (law == MracLaw::kNormalizedMit) positive(c.alpha, "alpha");
}

}  // namespace

MracController::MracController(MracConfig config) : config_(std::move(config)) {
  check_axis(config_.pitch, "pitch", config_.law);
  check_axis(config_.yaw, "yaw", config_.law);
  if (!(config_.mixing_factor > 0.0))
    throw std::invalid_argument("mrac: mixing_factor must be > 0");
  if (!(config_.voltage_limit_v > 0.0)) {
    throw std::invalid_argument("mrac: voltage_limit_v must be > 0");
  }
  if (!(config_.reference_effort_limit_v > 0.0)) {
    throw std::invalid_argument("mrac: reference_effort_limit_v must be > 0");
  }
  if (!(config_.theta_max > 0.0)) throw std::invalid_argument("mrac: theta_max must be > 0");
  reset();
}

void MracController::reset() {
  state_ = State{};
  state_.pitch.theta1 = config_.pitch.theta1_initial;
  state_.pitch.theta2 = config_.pitch.theta2_initial;
  state_.yaw.theta1 = config_.yaw.theta1_initial;
  state_.yaw.theta2 = config_.yaw.theta2_initial;
}

double MracController::outer(const MracAxisConfig& c, AxisState& s, double error_rad,
                             double period_s, bool saturated) const {
  const double unclamped = c.kp_outer_1_s * error_rad + s.integral_rad_s;
  const double uc = clamp(unclamped, c.rate_limit_rad_s);
  // Conditional integration: no growth while the rate command or a motor is at its limit.
  if (c.ki_outer_1_s2 > 0.0 && !saturated && std::abs(unclamped) < c.rate_limit_rad_s) {
    s.integral_rad_s =
        clamp(s.integral_rad_s + c.ki_outer_1_s2 * error_rad * period_s, c.rate_limit_rad_s);
  }
  return uc;
}

void MracController::adapt(const MracAxisConfig& c, AxisState& s, double uc, double rate,
                           double limit_v, double period_s, bool adapt_now) const {
  const double am = c.reference_pole_1_s, a = c.model_damping_1_s, b = c.model_gain;
  const double e = rate - s.model_rate;
  if (adapt_now && c.gamma > 0.0) {
    double g1 = 0.0, g2 = 0.0;  // θ̇ = −γ e g
    switch (config_.law) {
      case MracLaw::kMit:
        g1 = s.filtered_uc;
        g2 = s.filtered_neg_rate;
        break;
      case MracLaw::kNormalizedMit: {
        const double norm =
            c.alpha + s.filtered_uc * s.filtered_uc + s.filtered_neg_rate * s.filtered_neg_rate;
        g1 = s.filtered_uc / norm;
        g2 = s.filtered_neg_rate / norm;
        break;
      }
      case MracLaw::kLyapunov:
        g1 = uc;
        g2 = -rate;
        break;
    }
    s.theta1 = std::clamp(s.theta1 - period_s * c.gamma * e * g1, 0.0, config_.theta_max);
    s.theta2 = std::clamp(s.theta2 - period_s * c.gamma * e * g2, 0.0, config_.theta_max);
  }
  // Reference model with its effort limited like the real actuators (exact ZOH of the
  // first-order part over one period).
  const double um = clamp((am * uc - (am - a) * s.model_rate) / b, limit_v);
  const double decay = std::exp(-a * period_s);
  const double gain = a > 0.0 ? (1.0 - decay) / a : period_s;
  s.model_rate = decay * s.model_rate + gain * b * um;
  const double f = 1.0 - std::exp(-am * period_s);
  s.filtered_uc += f * (uc - s.filtered_uc);
  s.filtered_neg_rate += f * (-rate - s.filtered_neg_rate);
}

ControlOutput MracController::step(const ControlInput& in) {
  if (!is_finite(in)) return finish_output(InputVector::Constant(NAN), config_.voltage_limit_v);
  State& st = state_;
  const double m = config_.mixing_factor;
  const double pitch_rate = in.x[kPitchRate], yaw_rate = in.x[kYawRate];
  const bool shadow = st.started && in.applied != st.last_output;
  if (shadow) {
    // V0 = p − m y, V1 = p + y  ⇒  y = (V1 − V0)/(1 + m),  p = V1 − y − V_ff.
    const double u_yaw = (in.applied[kV1] - in.applied[kV0]) / (1.0 + m);
    const double u_pitch = in.applied[kV1] - u_yaw - st.last_feedforward_v;
    const auto track = [&](const MracAxisConfig& c, AxisState& s, double u_axis, double rate) {
      s.model_rate = rate;
      if (c.ki_outer_1_s2 > 0.0 && s.theta1 > 1e-9) {
        const double uc_needed = (u_axis + s.theta2 * rate) / s.theta1;
        const double p_term = s.last_uc - s.integral_rad_s;
        s.integral_rad_s = clamp(uc_needed - p_term, c.rate_limit_rad_s);
      }
    };
    track(config_.pitch, st.pitch, u_pitch, pitch_rate);
    track(config_.yaw, st.yaw, u_yaw, yaw_rate);
  }
  st.started = true;

  const double ff =
      config_.gravity_feedforward_v ? config_.gravity_feedforward_v(in.reference.pitch_rad) : 0.0;
  const double pitch_uc = outer(config_.pitch, st.pitch, in.reference.pitch_rad - in.x[kPitch],
                                in.period_s, st.last_saturated);
  const double yaw_uc =
      outer(config_.yaw, st.yaw, in.reference.yaw_rad - in.x[kYaw], in.period_s, st.last_saturated);
  const double u_pitch = st.pitch.theta1 * pitch_uc - st.pitch.theta2 * pitch_rate;
  const double u_yaw = st.yaw.theta1 * yaw_uc - st.yaw.theta2 * yaw_rate;
  InputVector raw;
  raw << u_pitch + ff - m * u_yaw, u_pitch + ff + u_yaw;
  const ControlOutput out = finish_output(raw, config_.voltage_limit_v);
  const bool saturated = out.status == ControlStatus::kSaturated;
  const bool adapt_now = !shadow && !(config_.freeze_when_saturated && saturated);
  adapt(config_.pitch, st.pitch, pitch_uc, pitch_rate, config_.reference_effort_limit_v,
        in.period_s, adapt_now);
  adapt(config_.yaw, st.yaw, yaw_uc, yaw_rate, config_.reference_effort_limit_v, in.period_s,
        adapt_now);
  st.pitch.last_uc = pitch_uc;
  st.yaw.last_uc = yaw_uc;
  st.last_feedforward_v = ff;
  st.last_output = out.u;
  st.last_saturated = saturated;
  return out;
}

}  // namespace aero
