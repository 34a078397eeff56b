#pragma once
// summary.json of a run and its short table: pure functions of the run's score and what the
// run was. A run is ok only when it is complete: every stream has every period 0..steps-1,
// the plant ran to the end, the whole setpoint schedule came, a controller was in charge
// every period, and (on a simulated plant) the index could be computed. Otherwise `problems`
// says, in words, what was lost and whose.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "aero/config/summary.pb.h"
#include "aero/scoring/run_scorer.h"

namespace aero {

struct RunFacts {
  std::string scenario, plant, mode, estimator, log_path;
  double duration_s = 0.0, period_s = 0.0;
  std::vector<std::string> controllers;  // in the run's order
  std::uint64_t steps_applied = 0;       // what the plant said it ran
  bool plant_finished = false;           // the plant said the run finished
  bool schedule_complete = false;
  bool has_truth = false;   // a simulated plant: the index must be there
  std::string last_active;  // in charge at the end ("": the safe output)
  std::uint32_t failovers = 0;
  std::vector<std::string> events;  // the plant's decisions, in words
  std::string digest;
  double wall_s = 0.0;
  bool secured = false;                                   // the recorder ran with DDS-Security
  std::map<std::string, std::uint64_t> refused_commands;  // "claimed <- bound": count
  std::map<std::string, std::uint64_t> ignored_samples;   // stream: count
  // Real time (the plant's events): holds with nobody to blame, their causes, auto-returns.
  std::uint32_t holds = 0, auto_returns = 0;
  std::uint64_t longest_hold_periods = 0;
  std::map<std::string, std::uint32_t> hold_causes;     // cause in words: count
  std::map<std::string, std::uint64_t> second_writers;  // "id <- writer": commands ignored
};

report::Summary summarize(const RunScore& score, const RunFacts& facts);

// The table printed at the end of a run; numbers that could not be computed are "n/a".
std::string summary_table(const report::Summary& s, const std::vector<std::string>& order);

}  // namespace aero
