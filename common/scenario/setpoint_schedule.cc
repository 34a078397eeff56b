#include "aero/scenario/setpoint_schedule.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero {

SetpointSchedule::SetpointSchedule(std::vector<SetpointStep> steps) : steps_(std::move(steps)) {
  std::stable_sort(steps_.begin(), steps_.end(),
                   [](const auto& a, const auto& b) { return a.t_from_ns < b.t_from_ns; });
  for (std::size_t i = 0; i < steps_.size(); ++i) {
    if (!std::isfinite(steps_[i].reference.pitch_rad) ||
        !std::isfinite(steps_[i].reference.yaw_rad)) {
      throw std::invalid_argument("setpoint step " + std::to_string(i) + " is not finite");
    }
    if (i > 0 && steps_[i].t_from_ns == steps_[i - 1].t_from_ns) {
      throw std::invalid_argument("two setpoint steps at the same time");
    }
  }
}

Reference SetpointSchedule::at(std::int64_t t_ns) const {
  const auto it = std::upper_bound(steps_.begin(), steps_.end(), t_ns,
                                   [](std::int64_t t, const auto& s) { return t < s.t_from_ns; });
  return it == steps_.begin() ? Reference{} : std::prev(it)->reference;
}

std::int64_t Scenario::period_ns() const { return std::llround(period_s * 1e9); }

std::uint64_t Scenario::steps() const {
  return static_cast<std::uint64_t>(std::llround(duration_s / period_s));
}

Scenario at_rate(Scenario s, double rate_hz) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("rate must be > 0 Hz");
  s.period_s = 1.0 / rate_hz;
  return s;
}

}  // namespace aero
