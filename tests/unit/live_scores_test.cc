// The live scoreboard (common/sim/live_scores.h): periods taken in order once settled, the
// run's index as the recorder's RunScorer computes it, the command difference over the
// periods a controller was not in charge, late samples dropped.
#include "aero/sim/live_scores.h"

#include <gtest/gtest.h>

#include <cmath>

#include "aero/scoring/run_scorer.h"

namespace aero {
namespace {

constexpr double kPeriodS = 0.002;
constexpr std::int64_t kPeriodNs = 2'000'000;
const std::vector<std::string> kControllers = {"cascade", "lqr"};

SetpointSchedule step_schedule() {
  return SetpointSchedule({{0, {0.1, -0.2}}, {50 * kPeriodNs, {0.3, 0.0}}});
}

StateVector truth_at(std::uint64_t k) { return StateVector(0.001 * k, -0.0005 * k, 0.0, 0.0); }

// Period k of a loop where cascade is in charge and lqr answers 0.5 V off on the pitch motor.
void feed(LiveScores& live, RunScorer& scorer, std::uint64_t k) {
  const std::int64_t t_ns = static_cast<std::int64_t>(k) * kPeriodNs;
  const InputVector applied(1.0 + 0.01 * k, -2.0);
  live.add_sensors(k, t_ns, truth_at(k));
  live.add_state(k, truth_at(k), InputVector::Zero());
  live.add_command("cascade", k, applied);
  live.add_command("lqr", k, applied + InputVector(0.5, 0.0));
  live.add_applied(k, "cascade", applied);
  scorer.add_truth(k, t_ns, truth_at(k)(0), truth_at(k)(1));
  scorer.add_applied(k, "cascade", applied);
  scorer.add_command("cascade", k, applied);
  scorer.add_command("lqr", k, applied + InputVector(0.5, 0.0));
}

TEST(LiveScores, TakesPeriodsInOrderOnceSettled) {
  LiveScores live(kControllers, kPeriodS);
  RunScorer scorer(100, kControllers);
  std::vector<std::uint64_t> taken;
  for (std::uint64_t k = 0; k < 20; ++k) feed(live, scorer, k);
  live.take_settled([&](const LivePeriod& p) { taken.push_back(p.k); });
  // The newest is 19: periods up to 19 - 16 = 3 are settled.
  EXPECT_EQ(taken, (std::vector<std::uint64_t>{0, 1, 2, 3}));
}

TEST(LiveScores, IndexAndDifferenceEqualTheRecordersOverTheSamePeriods) {
  LiveScores live(kControllers, kPeriodS);
  live.set_schedule(step_schedule());
  const std::uint64_t steps = 100;
  RunScorer scorer(steps, kControllers);
  for (std::uint64_t k = 0; k < steps + LiveScores::kSettlePeriods; ++k) {
    if (k < steps) {
      feed(live, scorer, k);
    } else {
      live.add_sensors(k, static_cast<std::int64_t>(k) * kPeriodNs, std::nullopt);  // settles
    }
  }
  live.take_settled([](const LivePeriod&) {});
  ASSERT_EQ(live.periods_taken(), steps);
  const RunScore score = scorer.score(step_schedule(), kPeriodS);
  ASSERT_TRUE(live.performance_index() && score.performance_index);
  EXPECT_DOUBLE_EQ(*live.performance_index(), *score.performance_index);
  const auto& lqr = live.controller("lqr");
  ASSERT_TRUE(lqr.difference.rms_v());
  EXPECT_NEAR(*lqr.difference.rms_v(), 0.5 / std::sqrt(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(*lqr.difference.rms_v(), *score.controllers.at("lqr").cmd_rms_diff_v);
  EXPECT_EQ(live.controller("cascade").periods_in_charge, steps);
  // In charge every period: never compared, so no number rather than 0.
  EXPECT_FALSE(live.controller("cascade").difference.rms_v());
}

TEST(LiveScores, DropsSamplesOfPeriodsAlreadyTaken) {
  LiveScores live(kControllers, kPeriodS);
  RunScorer scorer(100, kControllers);
  for (std::uint64_t k = 0; k < 30; ++k) feed(live, scorer, k);
  live.take_settled([](const LivePeriod&) {});
  const auto commands = live.controller("lqr").commands;
  live.add_command("lqr", 2, InputVector(24.0, 24.0));  // long taken
  live.add_command("nosuch", 29, InputVector(1.0, 1.0));
  live.take_settled([](const LivePeriod&) {});
  EXPECT_EQ(live.controller("lqr").commands, commands);
}

TEST(LiveScores, NoIndexWithoutTheSchedule) {
  LiveScores live(kControllers, kPeriodS);
  RunScorer scorer(100, kControllers);
  for (std::uint64_t k = 0; k < 40; ++k) feed(live, scorer, k);
  live.take_settled([](const LivePeriod&) {});
  EXPECT_FALSE(live.performance_index());
}

TEST(CommandDifference, NonFiniteCommandsAreNotCompared) {
  CommandDifference d;
  d.add(InputVector(1.0, 1.0), InputVector(0.0, 0.0));
  d.add(InputVector(NAN, 0.0), InputVector(0.0, 0.0));
  EXPECT_EQ(d.compared(), 1u);
  EXPECT_DOUBLE_EQ(*d.rms_v(), 1.0);
  EXPECT_DOUBLE_EQ(d.max_v(), 1.0);
}

}  // namespace
}  // namespace aero
