// Lockstep flow control toward the recorder (common/loop/recorder_window.h): the plant begins
// period k only when the recorder has everything through k - window.
#include "aero/loop/recorder_window.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace aero::loop {
namespace {

TEST(RecorderWindow, PeriodsBelowTheWindowMayBeginWithoutAReport) {
  const RecorderWindow w(4);
  EXPECT_TRUE(w.enabled());
  EXPECT_EQ(w.window(), 4u);
  for (std::uint64_t k = 0; k < 4; ++k) EXPECT_TRUE(w.may_begin(k)) << "k=" << k;
  EXPECT_FALSE(w.may_begin(4));
  EXPECT_FALSE(w.may_begin(1000));
}

TEST(RecorderWindow, AfterTheWindowOnlyPeriodsUpToRecordedPlusWindow) {
  RecorderWindow w(4);
  w.report(0);
  EXPECT_TRUE(w.may_begin(4));
  EXPECT_FALSE(w.may_begin(5));
  w.report(10);
  EXPECT_TRUE(w.may_begin(14));
  EXPECT_FALSE(w.may_begin(15));
  // Periods already begun stay allowed.
  EXPECT_TRUE(w.may_begin(3));
  EXPECT_TRUE(w.may_begin(11));
}

TEST(RecorderWindow, WindowZeroAlwaysAllows) {
  RecorderWindow w(0);
  EXPECT_FALSE(w.enabled());
  EXPECT_TRUE(w.may_begin(0));
  EXPECT_TRUE(w.may_begin(std::uint64_t{1} << 62));
  w.report(3);
  EXPECT_TRUE(w.may_begin(1'000'000));
}

TEST(RecorderWindow, ReportsNeverGoBack) {
  RecorderWindow w(2);
  w.report(20);
  ASSERT_TRUE(w.may_begin(22));
  w.report(5);  // a late, older report
  EXPECT_TRUE(w.may_begin(22));
  EXPECT_FALSE(w.may_begin(23));
  w.report(21);
  EXPECT_TRUE(w.may_begin(23));
}

TEST(RecorderWindow, WindowOfOneFollowsTheRecorderPeriodByPeriod) {
  RecorderWindow w(1);
  EXPECT_TRUE(w.may_begin(0));
  EXPECT_FALSE(w.may_begin(1));
  for (std::uint64_t k = 0; k < 50; ++k) {
    w.report(k);
    EXPECT_TRUE(w.may_begin(k + 1)) << "k=" << k;
    EXPECT_FALSE(w.may_begin(k + 2)) << "k=" << k;
  }
}

}  // namespace
}  // namespace aero::loop
