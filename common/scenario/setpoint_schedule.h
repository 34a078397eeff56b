#pragma once
// The command signal: a piecewise-constant schedule of (t_from, pitch_ref, yaw_ref) steps.
// Steps are instantaneous; a controller may filter them.
#include <cstdint>
#include <string>
#include <vector>

#include "aero/model/types.h"

namespace aero {

struct SetpointStep {
  std::int64_t t_from_ns = 0;
  Reference reference;
};

class SetpointSchedule {
 public:
  SetpointSchedule() = default;
  // Steps in any order; sorted by time. Throws std::invalid_argument on non-finite values or
  // two steps at the same time.
  explicit SetpointSchedule(std::vector<SetpointStep> steps);

  // The step in force at t_ns (the last one with t_from_ns ≤ t_ns); zero before the first.
  Reference at(std::int64_t t_ns) const;
  const std::vector<SetpointStep>& steps() const { return steps_; }
  bool empty() const { return steps_.empty(); }

 private:
  std::vector<SetpointStep> steps_;
};

// An operator action scripted at a plant time: who is in charge, then the failover order.
struct ScriptedSelect {
  std::int64_t t_ns = 0;
  std::vector<std::string> order;
};

// A run: its schedule, duration and period (deploy/config/scenarios/*.pbtxt).
struct Scenario {
  std::string name;
  double duration_s = 80.0;
  double period_s = 0.002;
  SetpointSchedule schedule;
  std::vector<ScriptedSelect> selects;  // in time order
  std::int64_t period_ns() const;
  std::uint64_t steps() const;  // number of control periods
};

// The same scenario at another loop rate (real-time runs at 1 kHz); the schedule is in time,
// so it does not change.
Scenario at_rate(Scenario s, double rate_hz);

}  // namespace aero
