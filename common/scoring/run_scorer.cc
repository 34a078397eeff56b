#include "aero/scoring/run_scorer.h"

#include <algorithm>
#include <cmath>

#include "aero/scoring/performance_index.h"

namespace aero {

std::uint64_t RunScore::lost() const {
  std::uint64_t n = missing_sensors + missing_applied + missing_state;
  for (const auto& [id, m] : missing_commands) n += m;
  return n;
}

void RunScorer::add_truth(std::uint64_t k, std::int64_t t_ns, double pitch_rad, double yaw_rad) {
  truth_[k] = {t_ns, pitch_rad, yaw_rad};
}

void RunScorer::add_applied(std::uint64_t k, const std::string& from, const InputVector& u_v) {
  applied_[k] = {from, u_v};
}

void RunScorer::add_command(const std::string& id, std::uint64_t k, const InputVector& u_v) {
  commands_[id][k] = u_v;
}

RunScore RunScorer::score(const SetpointSchedule& schedule, double period_s) const {
  RunScore s;
  s.steps_expected = steps_;
  const auto missing = [&](const std::map<std::uint64_t, bool>& m) {
    std::uint64_t n = 0;
    for (std::uint64_t k = 0; k < steps_; ++k) n += m.count(k) ? 0 : 1;
    return n;
  };
  s.missing_sensors = missing(sensors_);
  s.missing_state = states_.empty()
                        ? steps_
                        : (states_.rbegin()->first - states_.begin()->first + 1) - states_.size();
  for (std::uint64_t k = 0; k < steps_; ++k) s.missing_applied += applied_.count(k) ? 0 : 1;

  if (truth_.size() == steps_ && steps_ > 0) {
    PerformanceIndex pi;
    for (const auto& [k, t] : truth_) {
      pi.add(schedule.at(t.t_ns), t.pitch_rad, t.yaw_rad, period_s);
      s.max_abs_pitch_rad = std::max(s.max_abs_pitch_rad, std::abs(t.pitch_rad));
    }
    s.performance_index = pi.value();
  }
  for (const auto& [k, a] : applied_) s.safe_periods += a.from.empty() ? 1 : 0;

  for (const auto& id : controllers_) {
    ControllerScore c;
    const auto cmds = commands_.find(id);
    std::uint64_t have = 0;
    double sum_sq = 0.0;
    for (const auto& [k, a] : applied_) {
      if (a.from == id) ++c.periods_in_charge;
      if (cmds == commands_.end()) continue;
      const auto it = cmds->second.find(k);
      if (it == cmds->second.end() || a.from == id) continue;
      const double diff = (it->second - a.u_v).cwiseAbs().maxCoeff();
      if (!std::isfinite(diff)) continue;
      sum_sq += (it->second - a.u_v).squaredNorm() / 2.0;
      c.cmd_max_diff_v = std::max(c.cmd_max_diff_v, diff);
      ++c.compared;
    }
    // Lost = gaps in what the controller sent (by period index); a controller that was not
    // running for a while sent nothing then, which is not a loss.
    std::uint64_t span = 0;
    if (cmds != commands_.end() && !cmds->second.empty()) {
      c.commands = cmds->second.size();
      have = c.commands;
      span = cmds->second.rbegin()->first - cmds->second.begin()->first + 1;
    }
    c.cmd_rms_diff_v = c.compared ? std::sqrt(sum_sq / c.compared) : 0.0;
    s.missing_commands[id] = span - have;
    s.controllers[id] = c;
  }
  return s;
}

}  // namespace aero
