// summary.json of a run and its table (common/scoring/run_summary.h): ok only for a complete
// run, otherwise problems that say what was lost and whose; numbers that could not be
// computed are absent, and "n/a" in the table.
#include "aero/scoring/run_summary.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "aero/scoring/run_scorer.h"

namespace aero {
namespace {

using StepList = std::vector<SetpointStep>;

constexpr double kTol = 1e-9;
constexpr std::uint64_t kSteps = 10;
constexpr double kPeriodS = 0.002;
const std::vector<std::string> kControllers = {"cascade", "lqr"};

const SetpointSchedule& schedule() {
  static const SetpointSchedule s(StepList{{0, {0.2, 0.1}}});
  return s;
}

// A run of kSteps periods, cascade in charge, lqr in shadow; `skip` leaves samples out.
template <typename Skip>
RunScore score_run(bool truth, Skip skip) {
  RunScorer r(kSteps, kControllers);
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    const std::int64_t t_ns = static_cast<std::int64_t>(k) * 2'000'000;
    if (truth) r.add_truth(k, t_ns, 0.1, -0.05 * static_cast<double>(k));
    if (!skip("sensors", k)) r.add_sensors(k);
    if (!skip("state", k)) r.add_state(k);
    if (!skip("applied", k)) r.add_applied(k, skip("safe", k) ? "" : "cascade", InputVector(1, 2));
    if (!skip("cascade", k)) r.add_command("cascade", k, InputVector(1.0, 2.0));
    if (!skip("lqr", k)) r.add_command("lqr", k, InputVector(1.5, 2.0));
  }
  return r.score(schedule(), kPeriodS);
}

RunScore complete_run(bool truth = true) {
  return score_run(truth, [](const std::string&, std::uint64_t) { return false; });
}

RunFacts facts(bool truth = true) {
  RunFacts f;
  f.scenario = "step";
  f.plant = "sim";
  f.mode = "lockstep";
  f.estimator = "kalman";
  f.duration_s = kSteps * kPeriodS;
  f.period_s = kPeriodS;
  f.controllers = kControllers;
  f.steps_applied = kSteps;
  f.plant_finished = true;
  f.schedule_complete = true;
  f.has_truth = truth;
  f.last_active = "cascade";
  f.digest = "0123456789abcdef";
  f.wall_s = 0.01;
  return f;
}

std::string problems(const report::Summary& s) {
  std::string out;
  for (const auto& p : s.problems()) out += p + "\n";
  return out;
}

bool has_problem(const report::Summary& s, const std::string& words) {
  return std::any_of(s.problems().begin(), s.problems().end(),
                     [&](const std::string& p) { return p.find(words) != std::string::npos; });
}

TEST(RunSummary, CompleteRunIsOk) {
  const RunScore score = complete_run();
  const report::Summary s = summarize(score, facts());
  EXPECT_TRUE(s.ok()) << problems(s);
  EXPECT_EQ(s.problems_size(), 0);
  EXPECT_EQ(s.lost_samples(), 0u);
  EXPECT_EQ(s.steps(), kSteps);
  EXPECT_EQ(s.streams_size(), 5);
  EXPECT_EQ(s.samples().sensors(), kSteps);
  EXPECT_EQ(s.samples().state(), kSteps);
  EXPECT_EQ(s.samples().applied(), kSteps);
  EXPECT_EQ(s.samples().command(), 2 * kSteps);
  ASSERT_TRUE(s.has_pi());
  ASSERT_TRUE(score.performance_index.has_value());
  EXPECT_NEAR(s.pi(), *score.performance_index, kTol);
  ASSERT_TRUE(s.has_max_abs_pitch_deg());
  EXPECT_NEAR(s.max_abs_pitch_deg(), rad_to_deg(0.1), kTol);
  EXPECT_EQ(s.digest(), "0123456789abcdef");

  const auto& cascade = s.controllers().at("cascade");
  EXPECT_EQ(cascade.role(), "active");
  EXPECT_EQ(cascade.periods_in_charge(), kSteps);
  EXPECT_TRUE(cascade.has_pi());
  EXPECT_FALSE(cascade.has_cmd_rms_diff());
  const auto& lqr = s.controllers().at("lqr");
  EXPECT_EQ(lqr.role(), "shadow");
  EXPECT_FALSE(lqr.has_pi());
  ASSERT_TRUE(lqr.has_cmd_rms_diff());
  // (0.5, 0) every period: RMS over both channels is 0.5 / sqrt(2).
  EXPECT_NEAR(lqr.cmd_rms_diff(), 0.5 / std::sqrt(2.0), kTol);
  EXPECT_NEAR(lqr.cmd_max_diff(), 0.5, kTol);
}

TEST(RunSummary, LostSamplesAreAProblemNamingTheStreamAndTheWriter) {
  const RunScore score = score_run(true, [](const std::string& what, std::uint64_t k) {
    return what == "lqr" && k >= 3 && k <= 5;
  });
  const report::Summary s = summarize(score, facts());
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.lost_samples(), 3u);
  ASSERT_EQ(s.problems_size(), 1) << problems(s);
  EXPECT_EQ(s.problems(0), "missing 3 of 10 aero/command samples from lqr (periods 3-5)");
}

TEST(RunSummary, InRealTimeAPeriodAControllerDidNotAnswerIsANoteNotAProblem) {
  const RunScore score = score_run(true, [](const std::string& what, std::uint64_t k) {
    return what == "lqr" && k >= 3 && k <= 5;
  });
  RunFacts f = facts();
  f.mode = "realtime";
  const report::Summary s = summarize(score, f);
  EXPECT_TRUE(s.ok()) << problems(s);
  ASSERT_EQ(s.notes_size(), 1);
  EXPECT_EQ(s.notes(0), "lqr did not answer 3 of 10 periods (periods 3-5)");
  EXPECT_EQ(s.lost_in_transit(), 0u);
}

TEST(RunSummary, ASampleLostOnTheWayIsAProblemInAnyMode) {
  RunScorer r(kSteps, kControllers);
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    r.add_sensors(k);
    r.add_truth(k, static_cast<std::int64_t>(k) * 2'000'000, 0.1, 0.0);
    r.add_state(k);
    r.add_applied(k, "cascade", InputVector(1, 2));
    r.add_command("cascade", k, InputVector(1, 2));
    if (k != 4) r.add_command("lqr", k, InputVector(1, 2));
    if (k != 4) r.sent("aero/command", "lqr", "g", k + 1);  // sequence 5 never came
  }
  RunFacts f = facts();
  f.mode = "realtime";
  const report::Summary s = summarize(r.score(schedule(), kPeriodS), f);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.lost_in_transit(), 1u);
  EXPECT_TRUE(has_problem(s, "lost 1 aero/command samples from lqr on the way")) << problems(s);
  EXPECT_EQ(s.notes_size(), 0);
}

// The recorder heard a hijack of lqr's id first, the plant lqr's own writer: the plant's word
// retracts what was taken from the hijack, and lqr's own commands, held meanwhile, count.
TEST(RunSummary, RetractedCommandsOfTheWriterThePlantIgnoresAreForgotten) {
  RunScorer r(kSteps, kControllers);
  for (std::uint64_t k = 0; k < 5; ++k) {
    r.sent("aero/command", "lqr", "hijack", k + 1);
    ASSERT_TRUE(r.add_command("lqr", k, InputVector(24, 24), "hijack"));
  }
  EXPECT_EQ(r.retract_commands("lqr", "hijack"), 5u);
  EXPECT_EQ(r.retract_commands("lqr", "hijack"), 0u) << "forgotten once";
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    r.add_sensors(k);
    r.add_truth(k, static_cast<std::int64_t>(k) * 2'000'000, 0.1, 0.0);
    r.add_state(k);
    r.add_applied(k, "cascade", InputVector(1, 2));
    r.add_command("cascade", k, InputVector(1, 2), "cascade");
    r.sent("aero/command", "lqr", "lqr", k + 1);
    EXPECT_TRUE(r.add_command("lqr", k, InputVector(1.5, 2), "lqr")) << "not a repeat: " << k;
  }
  const RunScore score = r.score(schedule(), kPeriodS);
  EXPECT_EQ(score.lost(), 0u);
  for (const auto& l : score.streams)
    EXPECT_EQ(l.lost_in_transit, 0u) << l.topic << " " << l.writer;
  ASSERT_TRUE(score.controllers.at("lqr").cmd_rms_diff_v.has_value());
  EXPECT_NEAR(*score.controllers.at("lqr").cmd_rms_diff_v, std::sqrt(0.5 * 0.5 / 2), kTol)
      << "lqr's own 0.5 V on one input, not 24 V";
  EXPECT_TRUE(summarize(score, facts()).ok()) << problems(summarize(score, facts()));
}

TEST(RunSummary, LostSensorsAndStatesNameTheirWriters) {
  const RunScore score = score_run(true, [](const std::string& what, std::uint64_t k) {
    return (what == "sensors" && k == 0) || (what == "state" && k == kSteps - 1);
  });
  const report::Summary s = summarize(score, facts());
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(has_problem(s, "missing 1 of 10 aero/sensors samples from plant (periods 0)"))
      << problems(s);
  EXPECT_TRUE(has_problem(s, "missing 1 of 10 aero/state samples from estimator (periods 9)"))
      << problems(s);
  // The stream list says it too, with the gaps.
  bool found = false;
  for (const auto& l : s.streams()) {
    if (l.topic() != "aero/state") continue;
    found = true;
    EXPECT_EQ(l.writer(), "estimator");
    EXPECT_EQ(l.missing(), 1u);
    ASSERT_EQ(l.gaps_size(), 1);
    EXPECT_EQ(l.gaps(0), "9");
  }
  EXPECT_TRUE(found);
}

TEST(RunSummary, MoreGapsThanListedEndWithAnEllipsis) {
  RunScorer r(40, kControllers);
  for (std::uint64_t k = 0; k < 40; ++k) {
    if (k % 4 != 1) r.add_sensors(k);  // ten single-period gaps
    r.add_state(k);
    r.add_applied(k, "cascade", InputVector(1, 2));
    r.add_command("cascade", k, InputVector(1, 2));
    r.add_command("lqr", k, InputVector(1, 2));
  }
  RunFacts f = facts(false);
  f.steps_applied = 40;
  const report::Summary s = summarize(r.score(schedule(), kPeriodS), f);
  ASSERT_EQ(s.problems_size(), 1) << problems(s);
  EXPECT_EQ(
      s.problems(0),
      "missing 10 of 40 aero/sensors samples from plant (periods 1, 5, 9, 13, 17, 21, 25, 29, "
      "...)");
}

TEST(RunSummary, PlantThatDidNotFinishIsAProblem) {
  RunFacts f = facts();
  f.plant_finished = false;
  const report::Summary s = summarize(complete_run(), f);
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(has_problem(s, "the plant did not finish the run")) << problems(s);
}

TEST(RunSummary, FewerPeriodsAppliedThanTheRunIsAProblem) {
  RunFacts f = facts();
  f.steps_applied = kSteps - 1;
  const report::Summary s = summarize(complete_run(), f);
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(has_problem(s, "the plant applied 9 of 10 periods")) << problems(s);
}

TEST(RunSummary, IncompleteScheduleIsAProblem) {
  RunFacts f = facts();
  f.schedule_complete = false;
  const report::Summary s = summarize(complete_run(), f);
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(has_problem(s, "the setpoint schedule did not come whole")) << problems(s);
}

TEST(RunSummary, PeriodsOnTheSafeOutputAreAProblem) {
  const RunScore score = score_run(
      true, [](const std::string& what, std::uint64_t k) { return what == "safe" && k >= 8; });
  const report::Summary s = summarize(score, facts());
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.lost_samples(), 0u);
  EXPECT_TRUE(has_problem(s, "2 periods on the safe output")) << problems(s);
  EXPECT_EQ(s.safe_periods(), 2u);
}

TEST(RunSummary, HoldsAreCountedWithTheirCausesAndDoNotMakeARunNotOk) {
  RunFacts f = facts();
  f.mode = "realtime";
  f.holds = 3;
  f.longest_hold_periods = 4;
  f.hold_causes = {{"the estimator stalled", 2}, {"the plant itself ran late", 1}};
  const report::Summary s = summarize(complete_run(), f);
  EXPECT_TRUE(s.ok()) << problems(s);
  EXPECT_EQ(s.holds(), 3u);
  ASSERT_TRUE(s.has_longest_hold_ms());
  EXPECT_NEAR(s.longest_hold_ms(), 8.0, kTol);
  EXPECT_EQ(s.hold_causes().at("the estimator stalled"), 2u);
  ASSERT_EQ(s.notes_size(), 1);
  EXPECT_EQ(s.notes(0),
            "the plant held the last applied command 3 times, every controller late at once "
            "(longest 8.0 ms; the estimator stalled 2, the plant itself ran late 1)");
  EXPECT_NE(summary_table(s, kControllers)
                .find("real time: 3 holds (longest 8.0 ms), 0 periods "
                      "on the safe output, 0 auto-returns"),
            std::string::npos);
}

TEST(RunSummary, WithoutAHoldTheLongestIsAbsentNotZero) {
  RunFacts f = facts();
  f.mode = "realtime";
  const report::Summary s = summarize(complete_run(), f);
  EXPECT_EQ(s.holds(), 0u);
  EXPECT_FALSE(s.has_longest_hold_ms());
  EXPECT_NE(summary_table(s, kControllers).find("0 holds (longest n/a)"), std::string::npos);
}

TEST(RunSummary, CommandsOfASecondWriterAreAProblemNamingIt) {
  RunFacts f = facts();
  f.second_writers = {{"cascade <- 0102 (aero_rogue)", 5513}};
  const report::Summary s = summarize(complete_run(), f);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.second_writers().at("cascade <- 0102 (aero_rogue)"), 5513u);
  EXPECT_TRUE(has_problem(s, "ignored 5513 commands for cascade <- 0102 (aero_rogue)"))
      << problems(s);
}

TEST(RunSummary, MissingTruthOnASimulatedPlantIsAProblem) {
  const report::Summary s = summarize(complete_run(false), facts(true));
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(has_problem(s, "performance index could not be computed")) << problems(s);
  EXPECT_FALSE(s.has_pi());
}

TEST(RunSummary, WithoutTruthPiAndPitchAreAbsentNotZero) {
  const report::Summary s = summarize(complete_run(false), facts(false));
  EXPECT_TRUE(s.ok()) << problems(s);  // a real rig has no truth to ask for
  EXPECT_FALSE(s.has_pi());
  EXPECT_FALSE(s.has_max_abs_pitch_deg());
  EXPECT_FALSE(s.controllers().at("cascade").has_pi());
}

TEST(RunSummary, UnknownWritersOutsideRunAndRepeatsAreCarried) {
  RunScorer r(kSteps, kControllers);
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    r.add_sensors(k);
    r.add_state(k);
    r.add_applied(k, "cascade", InputVector(1, 2));
    r.add_command("cascade", k, InputVector(1, 2));
    r.add_command("lqr", k, InputVector(1, 2));
  }
  r.add_command("mpc", 1, InputVector(1, 2));
  r.add_state(kSteps + 5);
  r.add_state(2);
  const report::Summary s = summarize(r.score(schedule(), kPeriodS), facts(false));
  EXPECT_EQ(s.unknown_writers().at("mpc"), 1u);
  EXPECT_EQ(s.outside_run(), 1u);
  EXPECT_EQ(s.repeats(), 1u);
  EXPECT_EQ(s.lost_samples(), 0u);
}

TEST(RunSummaryTable, PrintsNotAvailableForNumbersThatCouldNotBeComputed) {
  RunFacts f = facts(false);
  f.wall_s = 0.0;  // no speed either
  // lqr never compared: it has no commands at all.
  RunScorer r(kSteps, kControllers);
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    r.add_sensors(k);
    r.add_state(k);
    r.add_applied(k, "cascade", InputVector(1, 2));
    r.add_command("cascade", k, InputVector(1, 2));
  }
  const report::Summary s = summarize(r.score(schedule(), kPeriodS), f);
  const std::string table = summary_table(s, kControllers);
  EXPECT_NE(table.find("max |pitch| n/a"), std::string::npos) << table;
  EXPECT_NE(table.find("(n/a)"), std::string::npos) << table;  // the speed
  std::string lqr_line, cascade_line;
  for (std::size_t at = 0; at != std::string::npos;) {
    const std::size_t end = table.find('\n', at);
    const std::string line = table.substr(at, end == std::string::npos ? end : end - at);
    if (line.rfind("lqr ", 0) == 0) lqr_line = line;
    if (line.rfind("cascade ", 0) == 0) cascade_line = line;
    at = end == std::string::npos ? end : end + 1;
  }
  ASSERT_FALSE(lqr_line.empty()) << table;
  ASSERT_FALSE(cascade_line.empty()) << table;
  // lqr: no index, no difference; cascade: no index, "-" for the difference of the active.
  EXPECT_EQ(std::count(lqr_line.begin(), lqr_line.end(), '/'), 2) << lqr_line;
  EXPECT_NE(lqr_line.find("n/a"), std::string::npos) << lqr_line;
  EXPECT_NE(cascade_line.find("n/a"), std::string::npos) << cascade_line;
  EXPECT_NE(cascade_line.find(" - "), std::string::npos) << cascade_line;
  EXPECT_EQ(table.find("nan"), std::string::npos) << table;
  EXPECT_EQ(table.find(" 0.0000 "), std::string::npos) << "absent index printed as 0: " << table;
  EXPECT_NE(table.find("INCOMPLETE"), std::string::npos) << table;
  EXPECT_NE(table.find("not ok: missing 10 of 10 aero/command samples from lqr"), std::string::npos)
      << table;
}

TEST(RunSummaryTable, CompleteRunPrintsItsNumbersAndOk) {
  const report::Summary s = summarize(complete_run(), facts());
  const std::string table = summary_table(s, kControllers);
  EXPECT_NE(table.find("max |pitch| 5.7 deg"), std::string::npos) << table;
  EXPECT_NE(table.find("digest 0123456789abcdef  OK"), std::string::npos) << table;
  EXPECT_EQ(table.find("not ok"), std::string::npos) << table;
}

}  // namespace
}  // namespace aero
