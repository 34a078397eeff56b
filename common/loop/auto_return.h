#pragma once
// The way back from the safe output without a person (arbiter.h, "Real time"): once the safe
// output holds, the first controller of the order that answers `periods` periods in a row gets
// the motors again. Each plant says whether it allows it: a simulation does, anywhere; the real
// rig only when its config turns it on, and then only while the body is inside an envelope of
// angle and rates (at 0 V it falls back towards its rest, swinging: a controller handed a
// swinging body at a stop must not be the first thing that happens after a stall).
//
// Pure: the rig's angle and rates come from the caller (the sensors of the period).
#include <cmath>
#include <cstdint>
#include <optional>

namespace aero::loop {

struct ReturnEnvelope {
  double max_abs_pitch_rad = 0.0;   // |pitch| from the start position
  double max_abs_rate_rad_s = 0.0;  // |pitch rate| and |yaw rate|
};

struct AutoReturn {
  bool enabled = false;
  std::uint64_t periods = 50;              // answers in a row, usable commands
  std::optional<ReturnEnvelope> envelope;  // none: anywhere (a simulation)

  static AutoReturn anywhere() {
    AutoReturn r;
    r.enabled = true;
    return r;
  }

  // Rates that are not known (no gyro, a non-finite value) are outside every envelope.
  bool allows(double pitch_rad, double pitch_rate_rad_s, double yaw_rate_rad_s) const {
    if (!enabled) return false;
    if (!envelope) return true;
    const auto within = [](double v, double limit) {
      return std::isfinite(v) && std::abs(v) <= limit;
    };
    return within(pitch_rad, envelope->max_abs_pitch_rad) &&
           within(pitch_rate_rad_s, envelope->max_abs_rate_rad_s) &&
           within(yaw_rate_rad_s, envelope->max_abs_rate_rad_s);
  }
};

}  // namespace aero::loop
