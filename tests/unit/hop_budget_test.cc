// The per-hop budget of a period (common/loop/hop_budget.h): the five hops from the times the
// samples carry, percentiles per hop, and periods with a missing or backward time left out.
#include "aero/loop/hop_budget.h"

#include <gtest/gtest.h>

namespace aero::loop {
namespace {

HopTimes period(std::int64_t t0, std::int64_t scale) {
  // 10, 20, 30, 40, 50 µs hops, times `scale`.
  HopTimes t;
  t.sensors_written = t0;
  t.sensors_taken = t.sensors_written + 10000 * scale;
  t.state_written = t.sensors_taken + 20000 * scale;
  t.state_taken = t.state_written + 30000 * scale;
  t.command_written = t.state_taken + 40000 * scale;
  t.command_taken = t.command_written + 50000 * scale;
  return t;
}

TEST(HopBudget, SplitsEachPeriodIntoItsFiveHops) {
  HopBudget b;
  for (int i = 0; i < 98; ++i) b.add(period(1000000 + i * 2000000, 1));
  b.add(period(500000000, 10));  // two slow periods: the p99, not the p50
  b.add(period(600000000, 10));
  ASSERT_EQ(b.periods(), 100u);
  EXPECT_DOUBLE_EQ(b.percentile_us(0, 0.5), 10.0);
  EXPECT_DOUBLE_EQ(b.percentile_us(4, 0.5), 50.0);
  EXPECT_DOUBLE_EQ(b.percentile_us(3, 0.99), 400.0);
}

TEST(HopBudget, LeavesOutPeriodsWithAMissingOrBackwardTime) {
  HopBudget b;
  HopTimes missing = period(1000000, 1);
  missing.state_taken = 0;  // a controller that does not stamp its commands
  b.add(missing);
  HopTimes backward = period(1000000, 1);
  backward.command_taken = backward.command_written - 1;
  b.add(backward);
  EXPECT_EQ(b.periods(), 0u);
  EXPECT_DOUBLE_EQ(b.percentile_us(0, 0.5), 0.0);
}

}  // namespace
}  // namespace aero::loop
