// Scoring a run from its samples (common/scoring/run_scorer.h): losses over the whole run
// 0..steps-1, repeats and samples outside the run, unknown writers, silent controllers and
// the recorder's progress, the performance index and the shadow scores.
#include "aero/scoring/run_scorer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace aero {
namespace {

using StepList = std::vector<SetpointStep>;

constexpr double kTol = 1e-12;
constexpr double kPeriodS = 0.002;
const std::vector<std::string> kControllers = {"cascade", "lqr"};

const StreamLoss& stream(const RunScore& s, const std::string& topic, const std::string& writer) {
  for (const auto& l : s.streams) {
    if (l.topic == topic && l.writer == writer) return l;
  }
  ADD_FAILURE() << "no stream " << topic << " from " << writer;
  static const StreamLoss none;
  return none;
}

using Gaps = std::vector<std::pair<std::uint64_t, std::uint64_t>>;

// Every stream of every period in [0, steps), but what `skip` says.
template <typename Skip>
void feed(RunScorer& r, std::uint64_t steps, Skip skip) {
  for (std::uint64_t k = 0; k < steps; ++k) {
    if (!skip("sensors", k)) r.add_sensors(k);
    if (!skip("state", k)) r.add_state(k);
    if (!skip("applied", k)) r.add_applied(k, "cascade", InputVector(1.0, 2.0));
    for (const auto& id : kControllers) {
      if (!skip(id, k)) r.add_command(id, k, InputVector(1.0, 2.0));
    }
  }
}

void feed_all(RunScorer& r, std::uint64_t steps) {
  feed(r, steps, [](const std::string&, std::uint64_t) { return false; });
}

TEST(RunScorer, CompleteRunLosesNothing) {
  RunScorer r(100, kControllers);
  feed_all(r, 100);
  EXPECT_TRUE(r.complete(true));
  EXPECT_TRUE(r.complete(false));
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);
  EXPECT_EQ(s.steps_expected, 100u);
  ASSERT_EQ(s.streams.size(), 5u);  // sensors, state, applied, one command stream each
  for (const auto& l : s.streams) {
    EXPECT_EQ(l.expected, 100u) << l.topic << " " << l.writer;
    EXPECT_EQ(l.received, 100u) << l.topic << " " << l.writer;
    EXPECT_TRUE(l.gaps.empty()) << l.topic << " " << l.writer;
  }
  EXPECT_EQ(s.lost(), 0u);
  EXPECT_EQ(s.outside_run, 0u);
  EXPECT_EQ(s.repeats, 0u);
  EXPECT_EQ(s.safe_periods, 0u);
}

// A writer's sequence numbers tell a sample lost on the way from a period never written.
TEST(RunScorer, SequenceGapsAreLostInTransitTheRestWasNeverSent) {
  RunScorer r(10, kControllers);
  feed(r, 10, [](const std::string& what, std::uint64_t k) {
    return what == "lqr" && (k == 3 || k == 4 || k == 7);
  });
  // lqr wrote periods 0..9 but 3 and 4 (sequence 1..8); the sample of period 7 (sequence 6)
  // was lost on the way.
  std::uint64_t seq = 0;
  for (std::uint64_t k = 0; k < 10; ++k) {
    if (k == 3 || k == 4) continue;
    ++seq;
    if (k != 7) r.sent("aero/command", "lqr", "guid-lqr", seq);
  }
  const StreamLoss& lqr = stream(r.score(SetpointSchedule{}, kPeriodS), "aero/command", "lqr");
  EXPECT_EQ(lqr.missing(), 3u);
  EXPECT_EQ(lqr.lost_in_transit, 1u);
  EXPECT_EQ(lqr.not_sent(), 2u);
}

TEST(RunScorer, RepeatsAndARestartedWriterDoNotLookLikeLosses) {
  RunScorer r(4, kControllers);
  feed_all(r, 4);
  for (std::uint64_t seq : {1, 2, 2, 3}) r.sent("aero/state", "estimator", "old", seq);
  for (std::uint64_t seq : {1, 2}) r.sent("aero/state", "estimator", "new", seq);  // restarted
  r.sent("aero/state", "estimator", "new", std::uint64_t{1} << 62);  // hostile: ignored
  r.sent("aero/command", "rogue", "x", 9);                           // no such stream
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);
  EXPECT_EQ(stream(s, "aero/state", "estimator").lost_in_transit, 0u);
  EXPECT_EQ(s.lost(), 0u);
}

TEST(RunScorer, LossesIncludeTheFirstAndTheLastPeriod) {
  constexpr std::uint64_t kSteps = 50;
  RunScorer r(kSteps, kControllers);
  feed(r, kSteps, [](const std::string& what, std::uint64_t k) {
    return what == "state" && (k == 0 || k == kSteps - 1);
  });
  EXPECT_FALSE(r.complete(true));
  EXPECT_FALSE(r.complete(false));
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);
  const StreamLoss& state = stream(s, "aero/state", "estimator");
  EXPECT_EQ(state.expected, kSteps);
  EXPECT_EQ(state.received, kSteps - 2);
  EXPECT_EQ(state.missing(), 2u);
  EXPECT_EQ(state.gaps, (Gaps{{0, 0}, {kSteps - 1, kSteps - 1}}));
  EXPECT_EQ(s.lost(), 2u);
  EXPECT_EQ(stream(s, "aero/sensors", "plant").missing(), 0u);
}

TEST(RunScorer, ARepeatIsNotCountedTwice) {
  RunScorer r(10, kControllers);
  EXPECT_TRUE(r.add_state(3));
  EXPECT_FALSE(r.add_state(3));
  EXPECT_TRUE(r.add_command("lqr", 3, InputVector(1.0, 1.0)));
  EXPECT_FALSE(r.add_command("lqr", 3, InputVector(9.0, 9.0)));
  EXPECT_TRUE(r.add_applied(3, "cascade", InputVector(1.0, 1.0)));
  EXPECT_FALSE(r.add_applied(3, "lqr", InputVector(9.0, 9.0)));
  EXPECT_TRUE(r.add_sensors(3));
  EXPECT_FALSE(r.add_sensors(3));
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);
  EXPECT_EQ(s.repeats, 4u);
  EXPECT_EQ(stream(s, "aero/state", "estimator").received, 1u);
  EXPECT_EQ(stream(s, "aero/command", "lqr").received, 1u);
  // The first applied sample stands: cascade was in charge at 3, not lqr.
  EXPECT_EQ(s.controllers.at("cascade").periods_in_charge, 1u);
  EXPECT_EQ(s.controllers.at("lqr").periods_in_charge, 0u);
}

TEST(RunScorer, SamplesPastTheRunAreDroppedAndCounted) {
  RunScorer r(10, kControllers);
  const std::uint64_t far = std::uint64_t{1} << 62;
  EXPECT_FALSE(r.add_state(10));
  EXPECT_FALSE(r.add_state(far));
  EXPECT_FALSE(r.add_sensors(far));
  EXPECT_FALSE(r.add_applied(far, "cascade", InputVector(1.0, 1.0)));
  EXPECT_FALSE(r.add_command("cascade", far, InputVector(1.0, 1.0)));
  EXPECT_FALSE(r.add_command("cascade", std::uint64_t(-1), InputVector(1.0, 1.0)));
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);
  EXPECT_EQ(s.outside_run, 6u);
  EXPECT_EQ(s.repeats, 0u);
  for (const auto& l : s.streams) {
    EXPECT_EQ(l.received, 0u) << l.topic << " " << l.writer;
    EXPECT_EQ(l.missing(), 10u) << l.topic << " " << l.writer;
  }
  EXPECT_EQ(s.safe_periods, 0u);
  EXPECT_FALSE(r.recorded_through().has_value());
}

TEST(RunScorer, CommandsFromAnUnknownIdAreCountedNotScored) {
  RunScorer r(10, kControllers);
  feed_all(r, 10);
  EXPECT_TRUE(r.add_command("mpc", 0, InputVector(1.0, 1.0)));  // on the wire: logged
  EXPECT_TRUE(r.add_command("mpc", 1, InputVector(1.0, 1.0)));
  EXPECT_TRUE(r.add_command("", 1, InputVector(1.0, 1.0)));
  EXPECT_TRUE(r.complete(true));
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);
  EXPECT_EQ(s.unknown_writers, (std::map<std::string, std::uint64_t>{{"", 1}, {"mpc", 2}}));
  EXPECT_EQ(s.controllers.count("mpc"), 0u);
  EXPECT_EQ(s.streams.size(), 5u);
  EXPECT_EQ(s.lost(), 0u);
  EXPECT_EQ(s.repeats, 0u);
}

TEST(RunScorer, KilledControllerShowsItsMissingPeriodsOnly) {
  constexpr std::uint64_t kSteps = 1000;
  RunScorer r(kSteps, kControllers);
  // cascade is killed: its last command is for period 499.
  feed(r, kSteps,
       [](const std::string& what, std::uint64_t k) { return what == "cascade" && k >= 500; });
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);
  const StreamLoss& cascade = stream(s, "aero/command", "cascade");
  EXPECT_EQ(cascade.received, 500u);
  EXPECT_EQ(cascade.missing(), 500u);
  EXPECT_EQ(cascade.gaps, (Gaps{{500, 999}}));
  EXPECT_EQ(stream(s, "aero/command", "lqr").missing(), 0u);
  EXPECT_EQ(stream(s, "aero/state", "estimator").missing(), 0u);
  EXPECT_EQ(stream(s, "aero/applied", "plant").missing(), 0u);
  EXPECT_EQ(s.lost(), 500u);
  EXPECT_EQ(s.controllers.at("cascade").commands, 500u);
  EXPECT_EQ(s.controllers.at("lqr").commands, 1000u);
}

TEST(RunScorer, OnlyTheFirstGapsAreListedButEveryLossIsCounted) {
  constexpr std::uint64_t kSteps = 100;
  RunScorer r(kSteps, kControllers);
  // Ten single-period gaps in the sensors: 5, 15, ..., 95.
  feed(r, kSteps,
       [](const std::string& what, std::uint64_t k) { return what == "sensors" && k % 10 == 5; });
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);
  const StreamLoss& sensors = stream(s, "aero/sensors", "plant");
  EXPECT_EQ(sensors.missing(), 10u);
  ASSERT_EQ(sensors.gaps.size(), RunScorer::kGapsReported);
  EXPECT_EQ(sensors.gaps.front(), (std::pair<std::uint64_t, std::uint64_t>{5, 5}));
  EXPECT_EQ(sensors.gaps.back(), (std::pair<std::uint64_t, std::uint64_t>{75, 75}));
}

TEST(RunScorer, RecordedThroughIsTheOldestNewestOfTheStreams) {
  RunScorer r(100, kControllers);
  EXPECT_FALSE(r.recorded_through().has_value());
  feed_all(r, 10);  // every stream through 9
  EXPECT_EQ(r.recorded_through(), std::optional<std::uint64_t>(9));
  for (std::uint64_t k = 10; k < 20; ++k) {
    r.add_sensors(k);
    r.add_state(k);
    r.add_applied(k, "cascade", InputVector(1.0, 2.0));
    r.add_command("cascade", k, InputVector(1.0, 2.0));
    if (k < 14) r.add_command("lqr", k, InputVector(1.0, 2.0));
  }
  EXPECT_EQ(r.recorded_through(), std::optional<std::uint64_t>(13));  // lqr's newest
}

TEST(RunScorer, RecordedThroughNeedsEveryStream) {
  RunScorer r(100, kControllers);
  for (std::uint64_t k = 0; k < 10; ++k) {
    r.add_sensors(k);
    r.add_state(k);
    r.add_applied(k, "cascade", InputVector(1.0, 2.0));
    r.add_command("cascade", k, InputVector(1.0, 2.0));
  }
  EXPECT_FALSE(r.recorded_through().has_value()) << "lqr has said nothing";
}

TEST(RunScorer, SilentControllerIsIgnoredUntilItAnswersALaterPeriod) {
  RunScorer r(100, kControllers);
  feed_all(r, 5);  // 0..4 everywhere
  for (std::uint64_t k = 5; k < 30; ++k) {
    r.add_sensors(k);
    r.add_state(k);
    r.add_applied(k, "cascade", InputVector(1.0, 2.0));
    r.add_command("cascade", k, InputVector(1.0, 2.0));
  }
  EXPECT_EQ(r.recorded_through(), std::optional<std::uint64_t>(4));
  r.mark_silent("lqr", 5);  // the plant stopped waiting for lqr at period 5
  EXPECT_EQ(r.recorded_through(), std::optional<std::uint64_t>(29));
  EXPECT_FALSE(r.complete(true));
  r.mark_silent("mpc", 5);  // not a controller of the run: no effect
  EXPECT_EQ(r.recorded_through(), std::optional<std::uint64_t>(29));

  // It answers a later period: it holds the recorder's progress back again.
  r.add_command("lqr", 20, InputVector(1.0, 2.0));
  EXPECT_EQ(r.recorded_through(), std::optional<std::uint64_t>(20));
}

TEST(RunScorer, CompleteCanLeaveOutASilentController) {
  constexpr std::uint64_t kSteps = 40;
  RunScorer r(kSteps, kControllers);
  feed(r, kSteps,
       [](const std::string& what, std::uint64_t k) { return what == "lqr" && k >= 20; });
  EXPECT_FALSE(r.complete(false)) << "not yet marked silent";
  r.mark_silent("lqr", 20);
  EXPECT_TRUE(r.complete(false));
  EXPECT_FALSE(r.complete(true));
  // A loss in any other stream is never excused.
  RunScorer lossy(kSteps, kControllers);
  feed(lossy, kSteps, [](const std::string& what, std::uint64_t k) {
    return (what == "lqr" && k >= 20) || (what == "state" && k == 7);
  });
  lossy.mark_silent("lqr", 20);
  EXPECT_FALSE(lossy.complete(false));
}

TEST(RunScorer, PerformanceIndexEqualsTheHandComputedSum) {
  // Three periods of 0.5 s; the setpoint steps from (1, 0) to (2, 0.5) rad at t = 1 s.
  const SetpointSchedule schedule(StepList{{0, {1.0, 0.0}}, {1'000'000'000, {2.0, 0.5}}});
  RunScorer r(3, {"cascade"});
  r.add_truth(0, 0, 0.5, 0.1);               // e = (0.5, -0.1):  0.26
  r.add_truth(1, 500'000'000, 1.5, -0.1);    // e = (-0.5, 0.1):  0.26
  r.add_truth(2, 1'000'000'000, 1.0, 0.25);  // e = (1.0, 0.25):  1.0625
  r.add_truth(3, 1'500'000'000, 9.0, 9.0);   // past the run: ignored
  const RunScore s = r.score(schedule, 0.5);
  ASSERT_TRUE(s.performance_index.has_value());
  EXPECT_NEAR(*s.performance_index, (0.26 + 0.26 + 1.0625) * 0.5, 1e-12);
  ASSERT_TRUE(s.max_abs_pitch_rad.has_value());
  EXPECT_NEAR(*s.max_abs_pitch_rad, 1.5, kTol);
}

TEST(RunScorer, PerformanceIndexIsAbsentWithoutTheTruthOfEveryPeriod) {
  const SetpointSchedule schedule(StepList{{0, {1.0, 0.0}}});
  RunScorer r(3, {"cascade"});
  r.add_truth(0, 0, 0.5, 0.0);
  r.add_truth(2, 4'000'000, 0.5, 0.0);
  const RunScore s = r.score(schedule, kPeriodS);
  EXPECT_FALSE(s.performance_index.has_value());
  EXPECT_FALSE(s.max_abs_pitch_rad.has_value());
  EXPECT_FALSE(RunScorer(0, {"cascade"}).score(schedule, kPeriodS).performance_index);
}

TEST(RunScorer, PeriodsInChargeAndShadowDifferences) {
  RunScorer r(3, {"cascade", "lqr", "mpc"});
  r.add_applied(0, "cascade", InputVector(1.0, 2.0));
  r.add_applied(1, "cascade", InputVector(1.0, 2.0));
  r.add_applied(2, "lqr", InputVector(3.0, 4.0));
  for (std::uint64_t k = 0; k < 3; ++k) r.add_command("cascade", k, InputVector(1.0, 2.0));
  r.add_command("lqr", 0, InputVector(2.0, 2.0));  // differs by (1, 0)
  r.add_command("lqr", 1, InputVector(1.0, 5.0));  // differs by (0, 3)
  r.add_command("lqr", 2, InputVector(3.0, 4.0));  // in charge: not compared
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);

  const ControllerScore& cascade = s.controllers.at("cascade");
  EXPECT_EQ(cascade.periods_in_charge, 2u);
  EXPECT_EQ(cascade.commands, 3u);
  EXPECT_EQ(cascade.compared, 1u);  // period 2, against lqr's (3, 4): differs by (2, 2)
  ASSERT_TRUE(cascade.cmd_rms_diff_v.has_value());
  EXPECT_NEAR(*cascade.cmd_rms_diff_v, 2.0, kTol);
  EXPECT_NEAR(cascade.cmd_max_diff_v, 2.0, kTol);

  const ControllerScore& lqr = s.controllers.at("lqr");
  EXPECT_EQ(lqr.periods_in_charge, 1u);
  EXPECT_EQ(lqr.compared, 2u);
  ASSERT_TRUE(lqr.cmd_rms_diff_v.has_value());
  // RMS over periods and both channels: sqrt(((1² + 0²) + (0² + 3²)) / (2 · 2)).
  EXPECT_NEAR(*lqr.cmd_rms_diff_v, std::sqrt(10.0 / 4.0), kTol);
  EXPECT_NEAR(lqr.cmd_max_diff_v, 3.0, kTol);

  const ControllerScore& mpc = s.controllers.at("mpc");
  EXPECT_EQ(mpc.periods_in_charge, 0u);
  EXPECT_EQ(mpc.compared, 0u);
  EXPECT_FALSE(mpc.cmd_rms_diff_v.has_value()) << "never compared: absent, not 0";
}

TEST(RunScorer, SafePeriodsAreCounted) {
  RunScorer r(4, {"cascade"});
  r.add_applied(0, "cascade", InputVector(1.0, 2.0));
  r.add_applied(1, "", InputVector::Zero());
  r.add_applied(2, "", InputVector::Zero());
  r.add_applied(3, "cascade", InputVector(1.0, 2.0));
  const RunScore s = r.score(SetpointSchedule{}, kPeriodS);
  EXPECT_EQ(s.safe_periods, 2u);
  EXPECT_EQ(s.controllers.at("cascade").periods_in_charge, 2u);
}

TEST(RunScorer, ArrivalOrderDoesNotChangeTheScore) {
  const SetpointSchedule schedule(StepList{{0, {0.3, -0.2}}, {6'000'000, {0.1, 0.4}}});
  const auto run = [&](bool reversed) {
    RunScorer r(8, kControllers);
    for (std::uint64_t i = 0; i < 8; ++i) {
      const std::uint64_t k = reversed ? 7 - i : i;
      const double v = static_cast<double>(k);
      r.add_truth(k, static_cast<std::int64_t>(k) * 2'000'000, 0.01 * v, -0.02 * v);
      r.add_applied(k, k < 4 ? "cascade" : "lqr", InputVector(v, -v));
      r.add_command("cascade", k, InputVector(v, -v + 0.1 * v));
      r.add_command("lqr", k, InputVector(v + 0.3, -v));
    }
    return r.score(schedule, kPeriodS);
  };
  const RunScore a = run(false), b = run(true);
  ASSERT_TRUE(a.performance_index && b.performance_index);
  EXPECT_EQ(*a.performance_index, *b.performance_index);  // bit for bit
  EXPECT_EQ(*a.controllers.at("lqr").cmd_rms_diff_v, *b.controllers.at("lqr").cmd_rms_diff_v);
  EXPECT_EQ(*a.controllers.at("cascade").cmd_rms_diff_v,
            *b.controllers.at("cascade").cmd_rms_diff_v);
}

}  // namespace
}  // namespace aero
