#pragma once
// Scores a run from its samples, whatever order they arrived in: the performance index of
// the run (Eq. 159, from the true angles of a simulated plant), and per controller how long
// it was in charge and how far its commands were from what was applied (shadow scoring).
// Everything is computed in period order at the end, so the numbers are those of the
// in-process loop to the last bit.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "aero/scenario/setpoint_schedule.h"

namespace aero {

struct ControllerScore {
  std::uint64_t commands = 0;
  std::uint64_t periods_in_charge = 0;
  std::uint64_t compared = 0;        // periods with both its command and the applied input
  double cmd_rms_diff_v = 0.0;       // over periods it was not in charge
  double cmd_max_diff_v = 0.0;
};

struct RunScore {
  std::optional<double> performance_index;  // absent without truth (a real rig)
  std::uint64_t steps_expected = 0;
  std::uint64_t missing_sensors = 0, missing_applied = 0, missing_state = 0;
  std::map<std::string, std::uint64_t> missing_commands;
  std::uint64_t safe_periods = 0;   // periods where no controller was in charge
  double max_abs_pitch_rad = 0.0;
  std::map<std::string, ControllerScore> controllers;
  std::uint64_t lost() const;
};

class RunScorer {
 public:
  RunScorer(std::uint64_t steps, std::vector<std::string> controllers)
      : steps_(steps), controllers_(std::move(controllers)) {}

  void add_truth(std::uint64_t k, std::int64_t t_ns, double pitch_rad, double yaw_rad);
  void add_sensors(std::uint64_t k) { sensors_[k] = true; }
  void add_state(std::uint64_t k) { states_[k] = true; }
  void add_applied(std::uint64_t k, const std::string& from, const InputVector& u_v);
  void add_command(const std::string& id, std::uint64_t k, const InputVector& u_v);

  RunScore score(const SetpointSchedule& schedule, double period_s) const;

 private:
  struct Truth {
    std::int64_t t_ns;
    double pitch_rad, yaw_rad;
  };
  struct Applied {
    std::string from;
    InputVector u_v;
  };
  std::uint64_t steps_;
  std::vector<std::string> controllers_;
  std::map<std::uint64_t, Truth> truth_;
  std::map<std::uint64_t, bool> sensors_, states_;
  std::map<std::uint64_t, Applied> applied_;
  std::map<std::string, std::map<std::uint64_t, InputVector>> commands_;
};

}  // namespace aero
