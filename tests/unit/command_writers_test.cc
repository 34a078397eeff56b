// One writer per controller id (common/loop/command_writers.h): the first writer bound to an id
// is taken, a second one ignored and counted by writer while the first answers; a writer that
// left, or has owed an answer for kTakeOverAfter_ns (a controller restarted after kill -9,
// before the dead one's lease ended), gives way; the whole loop silent (the plant waiting) is
// no reason to.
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
  w.opened(0, 0);
  EXPECT_EQ(w.admit("cascade", writer(1), 0, 1 * kMs, kThere), V::kNewWriter);
  EXPECT_EQ(w.admit("cascade", writer(2), 0, 1 * kMs, kThere), V::kIgnoredFirst);
  for (std::uint64_t k = 1; k <= 100; ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k) * 2 * kMs;
    w.opened(k, t);
    EXPECT_EQ(w.admit("cascade", writer(2), k, t + kMs / 10, kThere), V::kIgnored) << k;
    EXPECT_EQ(w.admit("cascade", writer(1), k, t + kMs / 5, kThere), V::kTaken) << k;
  }
  ASSERT_EQ(w.ignored().size(), 1u);
  EXPECT_EQ(w.ignored().at({"cascade", writer(2)}), 101u);
  EXPECT_FALSE(CommandWriters::taken(V::kIgnoredFirst));
  EXPECT_TRUE(CommandWriters::taken(V::kNewWriter));
}

TEST(CommandWriters, EachIdHasItsOwnWriter) {
  CommandWriters w;
  w.opened(0, 0);
  EXPECT_EQ(w.admit("cascade", writer(1), 0, 0, kThere), V::kNewWriter);
  EXPECT_EQ(w.admit("lqr", writer(2), 0, 0, kThere), V::kNewWriter);
  EXPECT_EQ(w.admit("lqr", writer(1), 0, 0, kThere), V::kIgnoredFirst) << "cascade's writer as lqr";
  EXPECT_EQ(w.admit("lqr", writer(2), 0, 1, kThere), V::kTaken);
}

TEST(CommandWriters, AWriterThatLeftTheDomainGivesWayAtOnce) {
  CommandWriters w;
  w.opened(0, 0);
  w.admit("cascade", writer(1), 0, 0, kThere);
  w.opened(1, 2 * kMs);
  EXPECT_EQ(w.admit("cascade", writer(2), 1, 2 * kMs, kGone), V::kNewWriter);
  EXPECT_EQ(w.admit("cascade", writer(1), 1, 3 * kMs, kThere), V::kIgnoredFirst)
      << "the old one back is now the second";
}

// Lockstep: cascade killed after answering 10; the plant waits for period 11 (its step
// timeout) and the restarted cascade answers it 0.6 s after it opened, the dead writer still in
// its lease.
TEST(CommandWriters, ARestartedControllerTakesOverFromOneThatOwesAnAnswer) {
  CommandWriters w;
  for (std::uint64_t k = 0; k <= 10; ++k) {
    w.opened(k, static_cast<std::int64_t>(k) * kMs);
    w.admit("cascade", writer(1), k, static_cast<std::int64_t>(k) * kMs, kThere);
  }
  w.opened(11, 11 * kMs);
  const std::int64_t opened = 11 * kMs;
  EXPECT_EQ(
      w.admit("cascade", writer(2), 11, opened + CommandWriters::kTakeOverAfter_ns - 1, kThere),
      V::kIgnoredFirst)
      << "owed for less than 100 ms";
  EXPECT_EQ(w.admit("cascade", writer(2), 11, opened + 600 * kMs, kThere), V::kNewWriter);
}

// A second writer that wrote while the id's writer answered (a second lab machine running
// "cascade"): the id's writer then owes an answer for 600 ms (a stall of a loaded machine) and
// the second answers first; it is still the second, until the id's writer leaves.
TEST(CommandWriters, ASecondWriterTakesNoIdFromAWriterThatIsSlowOnlyFromOneThatLeft) {
  CommandWriters w;
  for (std::uint64_t k = 0; k <= 10; ++k) {
    w.opened(k, static_cast<std::int64_t>(k) * kMs);
    w.admit("cascade", writer(1), k, static_cast<std::int64_t>(k) * kMs, kThere);
    if (k >= 5) w.admit("cascade", writer(2), k, static_cast<std::int64_t>(k) * kMs, kThere);
  }
  w.opened(11, 11 * kMs);
  EXPECT_EQ(w.admit("cascade", writer(2), 11, 611 * kMs, kThere), V::kIgnored);
  EXPECT_EQ(w.admit("cascade", writer(1), 11, 612 * kMs, kThere), V::kTaken);
  w.opened(12, 613 * kMs);
  EXPECT_EQ(w.admit("cascade", writer(2), 12, 614 * kMs, kGone), V::kNewWriter);
}

// Real time: the dead writer owes every period since its last; the first was long ago.
TEST(CommandWriters, InRealTimeADeadWriterGivesWayToTheNewOne) {
  CommandWriters w;
  w.opened(0, 0);
  w.admit("cascade", writer(1), 0, 0, kThere);
  for (std::uint64_t k = 1; k <= 600; ++k) w.opened(k, static_cast<std::int64_t>(k) * 2 * kMs);
  EXPECT_EQ(w.admit("cascade", writer(2), 600, 1200 * kMs + kMs / 5, kThere), V::kNewWriter);
}

// Lockstep: the plant waits 500 ms for the recorder; nobody writes; then period 11 opens and
// the second writer happens to answer first. The first owes nothing long: it stays.
TEST(CommandWriters, TheWholeLoopSilentIsNoTakeOver) {
  CommandWriters w;
  for (std::uint64_t k = 0; k <= 10; ++k) {
    w.opened(k, static_cast<std::int64_t>(k) * kMs);
    w.admit("cascade", writer(1), k, static_cast<std::int64_t>(k) * kMs, kThere);
    w.admit("cascade", writer(2), k, static_cast<std::int64_t>(k) * kMs, kThere);
  }
  w.opened(11, 510 * kMs);
  EXPECT_EQ(w.admit("cascade", writer(2), 11, 510 * kMs + kMs / 5, kThere), V::kIgnored);
  EXPECT_EQ(w.admit("cascade", writer(1), 11, 510 * kMs + kMs / 4, kThere), V::kTaken);
}

TEST(CommandWriters, WriterIdsReadAsHex) {
  EXPECT_EQ(writer_hex(writer(0xab)), "010000000000000000000000000000ab");
}

TEST(CommandWriters, AWriterIsReadBackFromItsHexAndNothingElseIs) {
  EXPECT_EQ(writer_of_hex(writer_hex(writer(0xab))), writer(0xab));
  EXPECT_EQ(writer_of_hex("010000000000000000000000000000a"), std::nullopt) << "31 digits";
  EXPECT_EQ(writer_of_hex("01000000000000000000000000000AB"), std::nullopt) << "upper case";
  EXPECT_EQ(writer_of_hex("0100000000000000000000000000zzab"), std::nullopt);
}

// The recorder heard the hijack first, the plant the controller: the plant's word decides.
TEST(CommandWriters, ThePlantsWordOverridesTheOrderThisReaderHeard) {
  CommandWriters w;
  w.opened(0, 0);
  EXPECT_EQ(w.admit("cascade", writer(1), 0, 0, kThere), V::kNewWriter);
  EXPECT_EQ(w.admit("cascade", writer(1), 0, 1, kThere), V::kTaken);
  EXPECT_EQ(w.admit("cascade", writer(2), 0, 2, kThere), V::kIgnoredFirst);
  EXPECT_FALSE(w.plant_ignores("cascade", writer(1)));
  EXPECT_TRUE(w.ignored_by_plant("cascade", writer(1))) << "the writer taken here";
  EXPECT_TRUE(w.plant_ignores("cascade", writer(1)));
  EXPECT_FALSE(w.plant_ignores("cascade", writer(2)));
  w.opened(1, 2 * kMs);
  EXPECT_EQ(w.admit("cascade", writer(1), 1, 2 * kMs, kThere), V::kIgnored);
  EXPECT_EQ(w.admit("cascade", writer(2), 1, 2 * kMs, kThere), V::kNewWriter);
  EXPECT_EQ(w.admit("cascade", writer(2), 2, 3 * kMs, kThere), V::kTaken);
  ASSERT_EQ(w.ignored().size(), 1u) << "writer 2 is the id's writer, not a second one";
  EXPECT_EQ(w.ignored().at({"cascade", writer(1)}), 3u) << "the two taken before, one after";
  EXPECT_FALSE(w.ignored_by_plant("cascade", writer(1))) << "said again";
  EXPECT_EQ(w.ignored().at({"cascade", writer(1)}), 3u) << "said again: counted once";
}

TEST(CommandWriters, ThePlantsWordThatAgreesChangesNothing) {
  CommandWriters w;
  w.opened(0, 0);
  w.admit("cascade", writer(1), 0, 0, kThere);
  EXPECT_EQ(w.admit("cascade", writer(2), 0, 1, kThere), V::kIgnoredFirst);
  EXPECT_FALSE(w.ignored_by_plant("cascade", writer(2))) << "not the writer taken here";
  EXPECT_EQ(w.admit("cascade", writer(1), 0, 2, kThere), V::kTaken);
  EXPECT_EQ(w.admit("cascade", writer(2), 0, 3, kThere), V::kIgnored);
  EXPECT_EQ(w.ignored().at({"cascade", writer(2)}), 2u);
  w.ignored_by_plant("lqr", writer(3));
  EXPECT_EQ(w.admit("lqr", writer(4), 0, 4, kThere), V::kNewWriter) << "another id: its own";
  EXPECT_EQ(w.admit("lqr", writer(3), 0, 5, kThere), V::kIgnored);
}

}  // namespace
}  // namespace aero::loop
