// Why nobody answered in time (common/loop/common_cause.h): each cause from the hop times a
// plant has (its own wake-up and check, the first answer's stamps), the part that took the
// longest winning; when the state of a later period reached a controller; the ring forgetting
// what is older than it keeps.
#include "aero/loop/common_cause.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace aero::loop {
namespace {

constexpr std::int64_t kT = 2'000'000;  // 500 Hz
constexpr std::int64_t kBase = 1'000'000'000;

std::int64_t tick(std::uint64_t k) { return kBase + static_cast<std::int64_t>(k) * kT; }

// The parts of one answer [ns]: sensors waiting for the estimator, its update, the state waiting
// for the controller, the controller's turn, the command waiting for the plant.
struct Parts {
  std::int64_t sensors = 100'000, estimator = 2'000, state = 100'000, turn = 5'000,
               command = 60'000;
};

HopTimes answer_of(std::uint64_t k, const Parts& p, std::int64_t written_late = 0) {
  HopTimes t;
  t.sensors_written = tick(k) + written_late;
  t.sensors_taken = t.sensors_written + p.sensors;
  t.state_written = t.sensors_taken + p.estimator;
  t.state_taken = t.state_written + p.state;
  t.command_written = t.state_taken + p.turn;
  t.command_taken = t.command_written + p.command;
  return t;
}

// Periods 0..n-1 opened on time and checked on time (0.8 T after their tick).
CommonCause on_time(std::uint64_t n) {
  CommonCause c(kT);
  for (std::uint64_t k = 0; k < n; ++k) {
    c.opened(k, tick(k), tick(k));
    c.checked(k, tick(k) + kT * 8 / 10, tick(k) + kT * 8 / 10 + 1'000);
  }
  return c;
}

TEST(CommonCause, RefusesAPeriodThatIsNotPositive) {
  EXPECT_THROW(CommonCause(0), std::invalid_argument);
  EXPECT_THROW(CommonCause(-1), std::invalid_argument);
}

TEST(CommonCause, PlantThatCheckedLateIsTheCauseAndBlamesNobody) {
  CommonCause c = on_time(20);
  c.checked(12, tick(12) + kT * 8 / 10, tick(12) + kT * 8 / 10 + 3 * kT);  // 6 ms late
  EXPECT_TRUE(c.plant_late(12));
  EXPECT_FALSE(c.plant_late(11));
  const StallCause s = c.cause(11, 14);
  EXPECT_EQ(s.reason, EventReason::kPlantLate);
  EXPECT_EQ(s.late_ns, 3 * kT);
  EXPECT_EQ(s.k, 12u);
}

TEST(CommonCause, PlantThatWokeLateForAPeriodIsTheCause) {
  CommonCause c = on_time(20);
  c.opened(15, tick(15), tick(15) + 2 * kT);  // its sensors went out 4 ms after their tick
  EXPECT_FALSE(c.plant_late(15)) << "a late wake-up moves the window; only a late check blames";
  EXPECT_EQ(c.cause(15, 16).reason, EventReason::kPlantLate);
  EXPECT_EQ(c.cause(10, 14).reason, EventReason::kNone) << "outside the periods asked about";
}

TEST(CommonCause, SensorsThatWaitedAPeriodOrMoreMeanTheEstimatorStalled) {
  CommonCause c = on_time(20);
  Parts p;
  p.sensors = 10 * kT / 2;  // 10 ms: five periods' samples waited for it
  c.answered(10, answer_of(10, p));
  c.answered(11, answer_of(11, Parts{}));
  const StallCause s = c.cause(10, 14);
  EXPECT_EQ(s.reason, EventReason::kEstimatorStalled);
  EXPECT_EQ(s.late_ns, p.sensors);
  EXPECT_EQ(s.k, 10u);
}

TEST(CommonCause, SensorsThatWaitedBehindPeriodsNobodyAnsweredMeanTheEstimatorStalled) {
  CommonCause c = on_time(20);
  Parts p;
  p.sensors = kT * 7 / 10;  // the newest of its backlog: taken soon after it was written
  c.answered(14, answer_of(14, p));
  EXPECT_EQ(c.cause(10, 16).reason, EventReason::kEstimatorStalled) << "10..13: nobody answered";
  EXPECT_EQ(c.cause(14, 16).reason, EventReason::kSensorsLate);
}

// The estimator stopped 10..13, the controllers answered only the newest of its backlog, taken
// at once: no part of that answer was late. The plant waking late at 18, after the loop ran
// again, is not why nobody answered 10..13.
TEST(CommonCause, ThePlantLateAfterTheFirstAnswerIsNotTheCause) {
  CommonCause c = on_time(20);
  c.answered(14, answer_of(14, Parts{}));
  c.opened(18, tick(18), tick(18) + 2 * kT);
  EXPECT_EQ(c.cause(10, 19).reason, EventReason::kNone);
  c.opened(12, tick(12), tick(12) + 2 * kT);
  EXPECT_EQ(c.cause(10, 19).reason, EventReason::kPlantLate) << "late before the answer";
  EXPECT_EQ(c.cause(10, 19).k, 12u);
}

TEST(CommonCause, AnEstimatorUpdateLongerThanHalfAPeriodIsAStall) {
  CommonCause c = on_time(20);
  Parts p;
  p.estimator = 3 * kT;
  c.answered(10, answer_of(10, p));
  EXPECT_EQ(c.cause(10, 12).reason, EventReason::kEstimatorStalled);
}

TEST(CommonCause, SensorsLateByLessThanAPeriodAreSensorsLate) {
  CommonCause c = on_time(20);
  Parts p;
  p.sensors = kT * 7 / 10;
  c.answered(10, answer_of(10, p));
  const StallCause s = c.cause(10, 11);
  EXPECT_EQ(s.reason, EventReason::kSensorsLate);
  EXPECT_EQ(s.late_ns, kT * 7 / 10);
}

TEST(CommonCause, StateThatReachedTheControllersLateIsStateLate) {
  CommonCause c = on_time(20);
  Parts p;
  p.state = 4 * kT;
  c.answered(10, answer_of(10, p));
  EXPECT_EQ(c.cause(10, 14).reason, EventReason::kStateLate);
}

TEST(CommonCause, ALongTurnOfTheFirstAnswerMeansEveryControllerWasLate) {
  CommonCause c = on_time(20);
  Parts p;
  p.turn = 2 * kT;
  c.answered(10, answer_of(10, p));
  EXPECT_EQ(c.cause(10, 13).reason, EventReason::kControllersLate);
}

TEST(CommonCause, ACommandThePlantTookLateIsThePlantLate) {
  CommonCause c = on_time(20);
  Parts p;
  p.command = 2 * kT;
  c.answered(10, answer_of(10, p));
  EXPECT_EQ(c.cause(10, 13).reason, EventReason::kPlantLate);
}

TEST(CommonCause, ThePartThatTookTheLongestWins) {
  CommonCause c = on_time(20);
  Parts p;
  p.sensors = kT * 6 / 10;  // sensors late ...
  p.state = 3 * kT;         // ... but the state waited far longer
  c.answered(10, answer_of(10, p));
  EXPECT_EQ(c.cause(10, 13).reason, EventReason::kStateLate);
}

TEST(CommonCause, OnlyTheFirstAnswerOfTheFirstAnsweredPeriodIsRead) {
  CommonCause c = on_time(20);
  Parts slow;
  slow.sensors = 5 * kT;
  c.answered(10, answer_of(10, Parts{}));  // the first to reach the plant: on time
  c.answered(10, answer_of(10, slow));     // a later answer of the same period
  c.answered(11, answer_of(11, slow));     // a later period
  EXPECT_EQ(c.cause(10, 13).reason, EventReason::kNone);
  EXPECT_EQ(c.cause(11, 13).reason, EventReason::kEstimatorStalled);
}

TEST(CommonCause, NoAnswerAndThePlantOnTimeIsNotKnown) {
  CommonCause c = on_time(20);
  const StallCause s = c.cause(10, 19);
  EXPECT_EQ(s.reason, EventReason::kNone);
  EXPECT_EQ(s.late_ns, 0);
}

TEST(CommonCause, AnswerWithoutEveryTimeSaysNothing) {
  CommonCause c = on_time(20);
  Parts p;
  p.sensors = 5 * kT;
  HopTimes t = answer_of(10, p);
  t.state_taken = 0;  // an older controller that does not stamp
  c.answered(10, t);
  EXPECT_EQ(c.cause(10, 12).reason, EventReason::kNone);
}

TEST(CommonCause, FirstStateSeenIsTheEarliestAnyControllerTookIt) {
  CommonCause c = on_time(20);
  HopTimes later = answer_of(12, Parts{});
  HopTimes sooner = later;
  sooner.state_taken -= 50'000;
  sooner.command_written -= 50'000;
  c.answered(12, later);
  c.answered(12, sooner);
  c.answered(13, answer_of(13, Parts{}));
  const auto seen = c.first_state_seen(10, 19);
  ASSERT_TRUE(seen);
  EXPECT_EQ(seen->k, 12u);
  EXPECT_EQ(seen->taken_ns, sooner.state_taken);
  EXPECT_EQ(c.first_state_seen(13, 19)->k, 13u);
  EXPECT_FALSE(c.first_state_seen(14, 19));
  EXPECT_FALSE(c.first_state_seen(10, 11)) << "up to the period asked about only";
}

TEST(CommonCause, ForgetsWhatIsOlderThanTheRingKeeps) {
  CommonCause c(kT);
  c.opened(5, tick(5), tick(5));
  c.answered(5, answer_of(5, Parts{}));
  ASSERT_TRUE(c.first_state_seen(0, 5));
  const std::uint64_t later = 5 + CommonCause::kPeriodsKept;
  c.opened(later, tick(later), tick(later));  // the same slot, a new period
  EXPECT_FALSE(c.first_state_seen(0, 5));
  EXPECT_FALSE(c.first_state_seen(0, later));
}

}  // namespace
}  // namespace aero::loop
