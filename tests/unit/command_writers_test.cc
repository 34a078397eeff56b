// One writer per controller id (common/loop/command_writers.h): the first writer bound to an id
// is taken, a second one ignored and counted by writer while the first writes; a writer that
// left, or fell silent for kTakeOverAfter_ns (a controller restarted after kill -9), gives way.
#include "aero/loop/command_writers.h"

#include <gtest/gtest.h>

namespace aero::loop {
namespace {

using V = CommandWriters::Verdict;
constexpr std::int64_t kMs = 1'000'000;

WriterId writer(std::uint8_t n) {
  WriterId w{};
  w[0] = 0x01;
  w[15] = n;
  return w;
}
const auto kThere = [](const WriterId&) { return true; };
const auto kGone = [](const WriterId&) { return false; };

TEST(CommandWriters, TheFirstWriterOfAnIdIsTakenAndASecondIsIgnoredAndCounted) {
  CommandWriters w;
  EXPECT_EQ(w.admit("cascade", writer(1), 0, kThere), V::kNewWriter);
  EXPECT_EQ(w.admit("cascade", writer(1), 2 * kMs, kThere), V::kTaken);
  EXPECT_EQ(w.admit("cascade", writer(2), 2 * kMs, kThere), V::kIgnoredFirst);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(w.admit("cascade", writer(1), (3 + i) * kMs, kThere), V::kTaken);
    EXPECT_EQ(w.admit("cascade", writer(2), (3 + i) * kMs, kThere), V::kIgnored);
  }
  ASSERT_EQ(w.ignored().size(), 1u);
  EXPECT_EQ(w.ignored().at({"cascade", writer(2)}), 101u);
  EXPECT_FALSE(CommandWriters::taken(V::kIgnoredFirst));
  EXPECT_TRUE(CommandWriters::taken(V::kNewWriter));
}

TEST(CommandWriters, EachIdHasItsOwnWriter) {
  CommandWriters w;
  EXPECT_EQ(w.admit("cascade", writer(1), 0, kThere), V::kNewWriter);
  EXPECT_EQ(w.admit("lqr", writer(2), 0, kThere), V::kNewWriter);
  EXPECT_EQ(w.admit("lqr", writer(1), 0, kThere), V::kIgnoredFirst) << "cascade's writer as lqr";
  EXPECT_EQ(w.admit("lqr", writer(2), 1, kThere), V::kTaken);
}

TEST(CommandWriters, AWriterThatLeftTheDomainGivesWayAtOnce) {
  CommandWriters w;
  w.admit("cascade", writer(1), 0, kThere);
  EXPECT_EQ(w.admit("cascade", writer(2), 2 * kMs, kGone), V::kNewWriter);
  EXPECT_EQ(w.admit("cascade", writer(1), 4 * kMs, kThere), V::kIgnoredFirst)
      << "the old one back is now the second";
}

TEST(CommandWriters, ARestartedControllerTakesOverFromADeadWriterStillInItsLease) {
  CommandWriters w;
  w.admit("cascade", writer(1), 0, kThere);
  w.admit("cascade", writer(1), 10 * kMs, kThere);  // killed after this one
  EXPECT_EQ(w.admit("cascade", writer(2), 10 * kMs + CommandWriters::kTakeOverAfter_ns - 1, kThere),
            V::kIgnoredFirst);
  EXPECT_EQ(w.admit("cascade", writer(2), 10 * kMs + CommandWriters::kTakeOverAfter_ns, kThere),
            V::kNewWriter);
}

TEST(CommandWriters, WriterIdsReadAsHex) {
  EXPECT_EQ(writer_hex(writer(0xab)), "010000000000000000000000000000ab");
}

}  // namespace
}  // namespace aero::loop
