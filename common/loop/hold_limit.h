#pragma once
// How long the plant may hold the last applied command when no fresh one comes (arbiter.h,
// "Real time"), checked against the rig's ranges (model/rig.h).
//
// The longest hold that means anything: the time the fastest motion the rig can make
// (rig::kMaxRate_rad_s) takes from one pitch stop to the other, 2 × 60° at 50 rad/s = 41.9 ms.
// A command held that long is no longer a bridge over a stall: whatever the body does then, the
// command was computed for another place. A hold shorter than one period holds nothing: 0 is
// the way to say "no hold" (the old rule: fail over, or the safe output, at once).
#include <cmath>
#include <cstdio>
#include <string>

#include "aero/model/rig.h"

namespace aero::loop {

inline constexpr double kMaxHoldLimit_s = 2.0 * rig::kPitchStop_rad / rig::kMaxRate_rad_s;

// Empty when hold_limit_s is one the rig can take at this period; else why not, in words.
inline std::string hold_limit_error(double hold_limit_s, double period_s) {
  const auto ms = [](double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", s * 1e3);
    return std::string(buf);
  };
  if (!std::isfinite(hold_limit_s) || hold_limit_s < 0.0) {
    return "the hold limit must be a time of 0 ms or more";
  }
  if (hold_limit_s > 0.0 && hold_limit_s + 1e-12 < period_s) {
    return "a hold limit of " + ms(hold_limit_s) + " ms is shorter than one period (" +
           ms(period_s) + " ms): it holds nothing (0 turns holding off)";
  }
  if (hold_limit_s > kMaxHoldLimit_s + 1e-12) {
    return "a hold limit of " + ms(hold_limit_s) +
           " ms is longer than the rig takes from one pitch stop to the other at the fastest "
           "rate it can reach (2 x 60 deg at 50 rad/s = " +
           ms(kMaxHoldLimit_s) + " ms, common/model/rig.h): a command held that long is no hold";
  }
  return {};
}

}  // namespace aero::loop
