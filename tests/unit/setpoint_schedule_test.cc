// The command signal (common/scenario/setpoint_schedule.h): piecewise constant, each step
// held from its t_from_ns until the next; steps in any order; non-finite values and two
// steps at one time rejected.
#include "aero/scenario/setpoint_schedule.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

namespace aero {
namespace {

using StepList = std::vector<SetpointStep>;

// The schedule copies its values, never computes them: they compare exactly.
void expect_ref(const Reference& r, double pitch, double yaw) {
  EXPECT_EQ(r.pitch_rad, pitch);
  EXPECT_EQ(r.yaw_rad, yaw);
}

TEST(SetpointSchedule, EachStepHoldsFromItsTimeUntilTheNext) {
  const SetpointSchedule s(
      StepList{{1'000, {0.1, 0.2}}, {5'000, {0.3, -0.4}}, {9'000, {-0.5, 0.0}}});
  expect_ref(s.at(1'000), 0.1, 0.2);
  expect_ref(s.at(4'999), 0.1, 0.2);
  expect_ref(s.at(5'000), 0.3, -0.4);
  expect_ref(s.at(8'999), 0.3, -0.4);
  expect_ref(s.at(9'000), -0.5, 0.0);
  expect_ref(s.at(std::numeric_limits<std::int64_t>::max()), -0.5, 0.0);
}

TEST(SetpointSchedule, ZeroBeforeTheFirstStep) {
  const SetpointSchedule s(StepList{{1'000, {0.1, 0.2}}});
  expect_ref(s.at(999), 0.0, 0.0);
  expect_ref(s.at(-5), 0.0, 0.0);
  expect_ref(s.at(std::numeric_limits<std::int64_t>::min()), 0.0, 0.0);
}

TEST(SetpointSchedule, EmptyScheduleIsZeroEverywhere) {
  const SetpointSchedule s;
  EXPECT_TRUE(s.empty());
  expect_ref(s.at(0), 0.0, 0.0);
  expect_ref(s.at(123'456'789), 0.0, 0.0);
  EXPECT_TRUE(SetpointSchedule(std::vector<SetpointStep>{}).empty());
}

TEST(SetpointSchedule, StepsInAnyOrderAreSortedByTime) {
  const SetpointSchedule s(
      StepList{{9'000, {-0.5, 0.0}}, {1'000, {0.1, 0.2}}, {5'000, {0.3, -0.4}}});
  ASSERT_EQ(s.steps().size(), 3u);
  EXPECT_EQ(s.steps()[0].t_from_ns, 1'000);
  EXPECT_EQ(s.steps()[1].t_from_ns, 5'000);
  EXPECT_EQ(s.steps()[2].t_from_ns, 9'000);
  expect_ref(s.at(6'000), 0.3, -0.4);
}

TEST(SetpointSchedule, StepAtTimeZeroHoldsFromTheStart) {
  const SetpointSchedule s(StepList{{0, {0.25, 0.5}}});
  expect_ref(s.at(0), 0.25, 0.5);
  expect_ref(s.at(-1), 0.0, 0.0);
}

TEST(SetpointSchedule, RejectsTwoStepsAtTheSameTime) {
  EXPECT_THROW(
      SetpointSchedule(StepList{{1'000, {0.1, 0.0}}, {2'000, {0.2, 0.0}}, {1'000, {0.3, 0.0}}}),
      std::invalid_argument);
}

TEST(SetpointSchedule, RejectsNonFiniteValues) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(SetpointSchedule(StepList{{0, {nan, 0.0}}}), std::invalid_argument);
  EXPECT_THROW(SetpointSchedule(StepList{{0, {0.0, nan}}}), std::invalid_argument);
  EXPECT_THROW(SetpointSchedule(StepList{{0, {0.1, 0.0}}, {10, {inf, 0.0}}}),
               std::invalid_argument);
  EXPECT_THROW(SetpointSchedule(StepList{{0, {0.0, -inf}}}), std::invalid_argument);
}

TEST(Scenario, StepsAndPeriodFollowTheDurationAndTheRate) {
  Scenario sc;
  sc.duration_s = 80.0;
  sc.period_s = 0.002;
  EXPECT_EQ(sc.steps(), 40'000u);
  EXPECT_EQ(sc.period_ns(), 2'000'000);
  const Scenario rt = at_rate(sc, 1000.0);
  EXPECT_EQ(rt.steps(), 80'000u);
  EXPECT_EQ(rt.period_ns(), 1'000'000);
  EXPECT_THROW(at_rate(sc, 0.0), std::invalid_argument);
  EXPECT_THROW(at_rate(sc, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

}  // namespace
}  // namespace aero
