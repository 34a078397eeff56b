#include "aero/scoring/run_scorer.h"

#include <algorithm>
#include <cmath>

#include "aero/scoring/command_difference.h"
#include "aero/scoring/performance_index.h"

namespace aero {

std::uint64_t RunScore::lost() const {
  std::uint64_t n = 0;
  for (const auto& s : streams) n += s.missing();
  return n;
}

RunScorer::RunScorer(std::uint64_t steps, std::vector<std::string> controllers)
    : steps_(steps), controllers_(std::move(controllers)) {
  for (Stream* s : {&sensors_, &state_, &applied_stream_}) s->seen.assign(steps_, false);
  for (const auto& id : controllers_) command_streams_[id].seen.assign(steps_, false);
}

bool RunScorer::add(Stream& s, std::uint64_t k) {
  if (k >= steps_) {
    ++outside_run_;
    return false;
  }
  if (s.seen[k]) {
    ++repeats_;
    return false;
  }
  s.seen[k] = true;
  ++s.received;
  s.newest = std::max(s.newest.value_or(0), k);
  return true;
}

bool RunScorer::add_sensors(std::uint64_t k) { return add(sensors_, k); }

void RunScorer::add_truth(std::uint64_t k, std::int64_t t_ns, double pitch_rad, double yaw_rad) {
  if (k < steps_) truth_[k] = {t_ns, pitch_rad, yaw_rad};
}

bool RunScorer::add_state(std::uint64_t k) { return add(state_, k); }

bool RunScorer::add_applied(std::uint64_t k, const std::string& from, const InputVector& u_v) {
  if (!add(applied_stream_, k)) return false;
  applied_[k] = {from, u_v};
  return true;
}

bool RunScorer::add_command(const std::string& id, std::uint64_t k, const InputVector& u_v,
                            const std::string& writer_guid) {
  const auto it = command_streams_.find(id);
  if (it == command_streams_.end()) {
    ++unknown_writers_[id];
    return true;  // on the wire, so in the log; never scored
  }
  if (!add(it->second, k)) return false;
  commands_[id][k] = u_v;
  it->second.taken_from[writer_guid].push_back(k);
  return true;
}

std::uint64_t RunScorer::retract_commands(const std::string& id, const std::string& writer_guid) {
  const auto it = command_streams_.find(id);
  if (it == command_streams_.end()) return 0;
  Stream& s = it->second;
  s.writers.erase(writer_guid);
  const auto from = s.taken_from.find(writer_guid);
  if (from == s.taken_from.end()) return 0;
  const std::vector<std::uint64_t> ks = std::move(from->second);
  s.taken_from.erase(from);
  for (const std::uint64_t k : ks) {
    s.seen[k] = false;
    --s.received;
    commands_[id].erase(k);
  }
  s.newest.reset();
  for (std::uint64_t k = steps_; k-- > 0;) {
    if (s.seen[k]) {
      s.newest = k;
      break;
    }
  }
  return ks.size();
}

RunScorer::Stream* RunScorer::stream(const std::string& topic, const std::string& writer) {
  if (topic == "aero/sensors" && writer == "plant") return &sensors_;
  if (topic == "aero/state" && writer == "estimator") return &state_;
  if (topic == "aero/applied" && writer == "plant") return &applied_stream_;
  if (topic == "aero/command") {
    const auto it = command_streams_.find(writer);
    if (it != command_streams_.end()) return &it->second;
  }
  return nullptr;
}

void RunScorer::sent(const std::string& topic, const std::string& writer,
                     const std::string& writer_guid, std::uint64_t sequence) {
  Stream* s = stream(topic, writer);
  // A sequence number far past anything a run writes is hostile or broken: not counted.
  const std::uint64_t most = 16 * steps_ + 4096;
  if (s == nullptr || sequence == 0 || sequence > most) return;
  Sequence& q = s->writers[writer_guid];
  if (q.seen.size() < sequence) q.seen.resize(sequence, false);
  if (q.seen[sequence - 1]) return;
  q.seen[sequence - 1] = true;
  ++q.distinct;
  q.newest = std::max(q.newest, sequence);
}

void RunScorer::mark_silent(const std::string& id, std::uint64_t k) {
  if (command_streams_.count(id)) silent_since_[id] = k;
}

bool RunScorer::silent(const std::string& id) const {
  const auto it = silent_since_.find(id);
  if (it == silent_since_.end()) return false;
  const auto& newest = command_streams_.at(id).newest;
  return !newest || *newest <= it->second;
}

bool RunScorer::complete(bool including_silent) const {
  for (const Stream* s : {&sensors_, &state_, &applied_stream_}) {
    if (s->received < steps_) return false;
  }
  for (const auto& [id, s] : command_streams_) {
    if (s.received < steps_ && (including_silent || !silent(id))) return false;
  }
  return true;
}

std::optional<std::uint64_t> RunScorer::recorded_through() const {
  std::optional<std::uint64_t> through;
  const auto take = [&](const Stream& s) {
    if (!s.newest) return false;
    through = std::min(through.value_or(*s.newest), *s.newest);
    return true;
  };
  if (!take(sensors_) || !take(state_) || !take(applied_stream_)) return std::nullopt;
  for (const auto& [id, s] : command_streams_) {
    if (!silent(id) && !take(s)) return std::nullopt;
  }
  return through;
}

StreamLoss RunScorer::loss(const std::string& topic, const std::string& writer,
                           const Stream& s) const {
  StreamLoss l{topic, writer, steps_, s.received, 0, {}};
  for (const auto& [guid, q] : s.writers) l.lost_in_transit += q.newest - q.distinct;
  for (std::uint64_t k = 0; k < steps_; ++k) {
    if (s.seen[k]) continue;
    if (!l.gaps.empty() && l.gaps.back().second + 1 == k) {
      l.gaps.back().second = k;
    } else if (l.gaps.size() < kGapsReported) {
      l.gaps.push_back({k, k});
    }
  }
  return l;
}

RunScore RunScorer::score(const SetpointSchedule& schedule, double period_s) const {
  RunScore s;
  s.steps_expected = steps_;
  s.outside_run = outside_run_;
  s.repeats = repeats_;
  s.unknown_writers = unknown_writers_;
  s.streams.push_back(loss("aero/sensors", "plant", sensors_));
  s.streams.push_back(loss("aero/state", "estimator", state_));
  s.streams.push_back(loss("aero/applied", "plant", applied_stream_));
  for (const auto& id : controllers_) {
    s.streams.push_back(loss("aero/command", id, command_streams_.at(id)));
  }

  if (truth_.size() == steps_ && steps_ > 0) {
    PerformanceIndex pi;
    double max_pitch = 0.0;
    for (const auto& [k, t] : truth_) {
      pi.add(schedule.at(t.t_ns), t.pitch_rad, t.yaw_rad, period_s);
      max_pitch = std::max(max_pitch, std::abs(t.pitch_rad));
    }
    s.performance_index = pi.value();
    s.max_abs_pitch_rad = max_pitch;
  }
  for (const auto& [k, a] : applied_) s.safe_periods += a.from.empty() ? 1 : 0;

  for (const auto& id : controllers_) {
    ControllerScore c;
    const auto cmds = commands_.find(id);
    CommandDifference difference;
    for (const auto& [k, a] : applied_) {
      if (a.from == id) ++c.periods_in_charge;
      if (cmds == commands_.end() || a.from == id) continue;
      const auto it = cmds->second.find(k);
      if (it != cmds->second.end()) difference.add(it->second, a.u_v);
    }
    c.commands = command_streams_.at(id).received;
    c.compared = difference.compared();
    c.cmd_rms_diff_v = difference.rms_v();
    c.cmd_max_diff_v = difference.max_v();
    s.controllers[id] = c;
  }
  return s;
}

}  // namespace aero
