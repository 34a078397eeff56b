// The schedule a reader assembles from aero/setpoint, which the setpoint process says again
// and again for late readers.
#include "aero/service/setpoint_collector.h"

#include <gtest/gtest.h>

namespace aero::service {
namespace {

msg::Setpoint step(std::uint32_t index, std::uint32_t count, std::int64_t t_ns, double pitch_rad) {
  SetpointStep s;
  s.t_from_ns = t_ns;
  s.reference.pitch_rad = pitch_rad;
  return dds::to_msg(s, index, count);
}

TEST(SetpointCollector, CountsARepeatedStepOnce) {
  SetpointCollector c;
  EXPECT_TRUE(c.add(step(0, 2, 0, 0.0)));
  EXPECT_FALSE(c.add(step(0, 2, 0, 0.0)));
  EXPECT_EQ(c.size(), 1u);
  EXPECT_FALSE(c.complete());
}

TEST(SetpointCollector, IsCompleteWithEveryIndexInAnyOrder) {
  SetpointCollector c;
  EXPECT_FALSE(c.complete());  // nothing yet: not even the count is known
  c.add(step(2, 3, 6'000'000'000, 0.3));
  c.add(step(0, 3, 0, 0.0));
  EXPECT_FALSE(c.complete());
  c.add(step(1, 3, 2'000'000'000, 0.2));
  c.add(step(2, 3, 6'000'000'000, 0.3));
  ASSERT_TRUE(c.complete());
  const auto steps = c.steps();
  ASSERT_EQ(steps.size(), 3u);
  EXPECT_EQ(steps[0].t_from_ns, 0);  // in index order, whatever the arrival order
  EXPECT_EQ(steps[1].t_from_ns, 2'000'000'000);
  EXPECT_DOUBLE_EQ(steps[2].reference.pitch_rad, 0.3);
}

}  // namespace
}  // namespace aero::service
