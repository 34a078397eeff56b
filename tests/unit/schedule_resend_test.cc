// When the setpoint process says its schedule again (services/common/schedule_resend.h): every
// 0.5 s for 5 s after each new reader matched, and not at all in between.
#include "aero/service/schedule_resend.h"

#include <gtest/gtest.h>

namespace aero::service {
namespace {

using Clock = ScheduleResend::Clock;
using std::chrono::milliseconds;

// How often it is due over [from, to) ms, polled every 200 ms (the process's wait), with
// `matches` readers matched so far.
int resends(ScheduleResend& r, Clock::time_point t0, int from_ms, int to_ms,
            std::uint32_t matches) {
  int n = 0;
  for (int ms = from_ms; ms < to_ms; ms += 200) n += r.due(t0 + milliseconds(ms), matches) ? 1 : 0;
  return n;
}

TEST(ScheduleResend, SaysItAgainForFiveSecondsAfterTheReadersMatchedThenStops) {
  ScheduleResend r;
  const Clock::time_point t0{};
  const int first = resends(r, t0, 0, 5200, 5);
  EXPECT_GE(first, 7);  // every 0.5 s at a 200 ms poll: every 600 ms
  EXPECT_LE(first, 10);
  EXPECT_EQ(resends(r, t0, 5200, 60000, 5), 0) << "no resend while nobody new came";
}

TEST(ScheduleResend, ANewReaderStartsTheResendsAgain) {
  ScheduleResend r;
  const Clock::time_point t0{};
  resends(r, t0, 0, 10000, 5);
  // A controller restarted after kill -9: one more reader than ever before.
  EXPECT_FALSE(r.due(t0 + milliseconds(30000), 6)) << "not at once: it has just been published";
  EXPECT_GE(resends(r, t0, 30200, 35200, 6), 7);
  EXPECT_EQ(resends(r, t0, 35200, 60000, 6), 0);
}

TEST(ScheduleResend, AReaderThatLeftIsNoNewOne) {
  ScheduleResend r;
  const Clock::time_point t0{};
  resends(r, t0, 0, 10000, 5);
  EXPECT_EQ(resends(r, t0, 10000, 20000, 5), 0);
}

}  // namespace
}  // namespace aero::service
