#include "aero/scoring/run_summary.h"

#include <cmath>
#include <cstdio>

namespace aero {
namespace {

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string range(const std::pair<std::uint64_t, std::uint64_t>& g) {
  return g.first == g.second ? std::to_string(g.first)
                             : std::to_string(g.first) + "-" + std::to_string(g.second);
}

std::string where(const StreamLoss& l) {
  std::string out;
  for (const auto& g : l.gaps) out += (out.empty() ? "" : ", ") + range(g);
  if (l.gaps.size() == RunScorer::kGapsReported) out += ", ...";
  return out;
}

// A real-time controller that did not answer a period is the plant's business (it applies the
// newest command, or fails over on the deadline): said, but the record is whole. Anything the
// plant or estimator did not write, anything lost on the way, and in lockstep any period at
// all, make the run not ok.
void add_streams(const RunScore& score, bool realtime, report::Summary& s) {
  std::uint64_t in_transit = 0;
  for (const auto& l : score.streams) {
    auto* out = s.add_streams();
    out->set_topic(l.topic);
    out->set_writer(l.writer);
    out->set_expected(l.expected);
    out->set_received(l.received);
    out->set_missing(l.missing());
    out->set_lost_in_transit(l.lost_in_transit);
    out->set_not_sent(l.not_sent());
    for (const auto& g : l.gaps) out->add_gaps(range(g));
    in_transit += l.lost_in_transit;
    if (l.lost_in_transit > 0) {
      s.add_problems("lost " + std::to_string(l.lost_in_transit) + " " + l.topic +
                     " samples from " + l.writer + " on the way (written, never received)");
    }
    if (l.not_sent() == 0) continue;
    const std::string of = std::to_string(l.not_sent()) + " of " + std::to_string(l.expected);
    if (realtime && l.topic == "aero/command") {
      s.add_notes(l.writer + " did not answer " + of + " periods (periods " + where(l) + ")");
    } else {
      s.add_problems("missing " + of + " " + l.topic + " samples from " + l.writer + " (periods " +
                     where(l) + ")");
    }
  }
  s.set_lost_in_transit(in_transit);
}

// What the plant did when answers were late, and commands of a second writer.
void add_realtime(const RunFacts& f, report::Summary& s) {
  s.set_holds(f.holds);
  if (f.holds > 0) s.set_longest_hold_ms(f.longest_hold_periods * f.period_s * 1e3);
  for (const auto& [cause, n] : f.hold_causes) (*s.mutable_hold_causes())[cause] = n;
  s.set_auto_returns(f.auto_returns);
  if (f.holds > 0) {
    std::string causes;
    for (const auto& [cause, n] : f.hold_causes) {
      causes += (causes.empty() ? "" : ", ") + cause + " " + std::to_string(n);
    }
    s.add_notes("the plant held the last applied command " + std::to_string(f.holds) +
                " times, every controller late at once (longest " +
                fmt("%.1f", f.longest_hold_periods * f.period_s * 1e3) + " ms; " + causes + ")");
  }
  for (const auto& [who, n] : f.second_writers) {
    (*s.mutable_second_writers())[who] = n;
    s.add_problems("ignored " + std::to_string(n) + " commands for " + who +
                   ": a second writer under that controller's id");
  }
}

}  // namespace

report::Summary summarize(const RunScore& score, const RunFacts& f) {
  report::Summary s;
  s.set_scenario(f.scenario);
  s.set_plant(f.plant);
  s.set_mode(f.mode);
  s.set_duration_s(f.duration_s);
  s.set_period_s(f.period_s);
  s.set_estimator(f.estimator);
  s.set_steps(f.steps_applied);
  s.set_log(f.log_path);
  s.set_wall_s(f.wall_s);
  s.set_failovers(f.failovers);
  s.set_digest(f.digest);
  s.set_lost_samples(score.lost());
  s.set_outside_run(score.outside_run);
  s.set_repeats(score.repeats);
  for (const auto& [id, n] : score.unknown_writers) (*s.mutable_unknown_writers())[id] = n;
  s.set_secured(f.secured);
  for (const auto& [what, n] : f.refused_commands) (*s.mutable_refused_commands())[what] = n;
  for (const auto& [what, n] : f.ignored_samples) (*s.mutable_ignored_samples())[what] = n;
  add_realtime(f, s);
  if (score.performance_index) s.set_pi(*score.performance_index);
  if (score.max_abs_pitch_rad) s.set_max_abs_pitch_deg(rad_to_deg(*score.max_abs_pitch_rad));
  for (const auto& e : f.events) s.add_events(e);
  auto* counts = s.mutable_samples();
  for (const auto& l : score.streams) {
    const auto n = static_cast<std::uint32_t>(l.received);
    if (l.topic == "aero/sensors")
      counts->set_sensors(n);
    else if (l.topic == "aero/state")
      counts->set_state(n);
    else if (l.topic == "aero/applied")
      counts->set_applied(n);
    else
      counts->set_command(counts->command() + n);
  }
  for (const auto& [id, c] : score.controllers) {
    report::ControllerSummary& cs = (*s.mutable_controllers())[id];
    const bool active = id == f.last_active;
    cs.set_role(active ? "active" : "shadow");
    if (active && score.performance_index) cs.set_pi(*score.performance_index);
    if (!active && c.cmd_rms_diff_v) {
      cs.set_cmd_rms_diff(*c.cmd_rms_diff_v);
      cs.set_cmd_max_diff(c.cmd_max_diff_v);
    }
    cs.set_commands(static_cast<std::uint32_t>(c.commands));
    cs.set_periods_in_charge(static_cast<std::uint32_t>(c.periods_in_charge));
  }

  add_streams(score, f.mode == "realtime", s);
  if (!f.plant_finished) {
    s.add_problems("the plant did not finish the run (" + std::to_string(f.steps_applied) + " of " +
                   std::to_string(score.steps_expected) + " periods applied)");
  } else if (f.steps_applied != score.steps_expected) {
    s.add_problems("the plant applied " + std::to_string(f.steps_applied) + " of " +
                   std::to_string(score.steps_expected) + " periods");
  }
  if (!f.schedule_complete) s.add_problems("the setpoint schedule did not come whole");
  s.set_safe_periods(score.safe_periods);
  if (score.safe_periods > 0) {
    s.add_problems(std::to_string(score.safe_periods) +
                   " periods on the safe output (no controller in charge)");
  }
  if (f.has_truth && !score.performance_index) {
    s.add_problems("the performance index could not be computed (true angles missing)");
  }
  s.set_ok(s.problems_size() == 0);
  return s;
}

std::string summary_table(const report::Summary& s, const std::vector<std::string>& order) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "\n%-12s %-8s %-12s %12s %10s %10s\n", "controller", "role",
                "in charge", "PI [rad^2 s]", "rms diff V", "commands");
  out += line;
  for (const auto& id : order) {
    const auto found = s.controllers().find(id);
    if (found == s.controllers().end()) continue;
    const auto& c = found->second;
    const std::string pi = c.has_pi()             ? fmt("%.4f", c.pi())
                           : c.has_predicted_pi() ? fmt("(%.4f)", c.predicted_pi())
                                                  : "n/a";
    const std::string diff = c.has_cmd_rms_diff()   ? fmt("%.3f", c.cmd_rms_diff())
                             : c.role() == "active" ? "-"
                                                    : "n/a";
    std::snprintf(line, sizeof line, "%-12s %-8s %-12u %12s %10s %10u\n", id.c_str(),
                  c.role().c_str(), c.periods_in_charge(), pi.c_str(), diff.c_str(), c.commands());
    out += line;
  }
  if (order.size() > 1)
    out += "(PI): predicted for a shadow, on the model from the measured state\n";
  const std::string pitch =
      s.has_max_abs_pitch_deg() ? fmt("%.1f deg", s.max_abs_pitch_deg()) : "n/a";
  const std::string speed =
      s.wall_s() > 0 ? fmt("%.1fx real time", s.duration_s() / s.wall_s()) : "n/a";
  std::snprintf(line, sizeof line,
                "\nscenario %s, plant %s, %s, %s, %.1f s at %.0f Hz: %llu periods, missing %llu "
                "(lost on the way %llu), failovers %u, max |pitch| %s, wall %.2f s (%s)\n",
                s.scenario().c_str(), s.plant().c_str(), s.mode().c_str(),
                s.secured() ? "secured" : "unsecured", s.duration_s(),
                s.period_s() > 0 ? 1.0 / s.period_s() : 0.0,
                static_cast<unsigned long long>(s.steps()),
                static_cast<unsigned long long>(s.lost_samples()),
                static_cast<unsigned long long>(s.lost_in_transit()), s.failovers(), pitch.c_str(),
                s.wall_s(), speed.c_str());
  out += line;
  if (s.mode() == "realtime") {
    const std::string longest =
        s.has_longest_hold_ms() ? fmt("%.1f ms", s.longest_hold_ms()) : std::string("n/a");
    std::snprintf(line, sizeof line,
                  "real time: %u holds (longest %s), %llu periods on the safe output, %u "
                  "auto-returns\n",
                  s.holds(), longest.c_str(), static_cast<unsigned long long>(s.safe_periods()),
                  s.auto_returns());
    out += line;
  }
  for (const auto& n : s.notes()) out += "  note: " + n + "\n";
  for (const auto& p : s.problems()) out += "  not ok: " + p + "\n";
  out += "digest " + s.digest() + "  " + (s.ok() ? "OK" : "INCOMPLETE") + "\n";
  return out;
}

}  // namespace aero
