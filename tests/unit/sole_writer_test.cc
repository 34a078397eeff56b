// One writer at a time for a one-writer stream (common/loop/sole_writer.h): of the stream's
// process, the first is taken, any other is ignored and counted while it is there, and a new
// one is taken once it has left; a writer of another process never.
#include "aero/loop/sole_writer.h"

#include <gtest/gtest.h>

namespace aero::loop {
namespace {

WriterId writer(std::uint8_t n) {
  WriterId id{};
  id[15] = n;
  return id;
}

using V = SoleWriter::Verdict;

TEST(SoleWriter, TheFirstWriterIsTakenAndKept) {
  SoleWriter s;
  EXPECT_EQ(s.admit(writer(1), true, false), V::kNewWriter);
  EXPECT_EQ(s.admit(writer(1), true, true), V::kTaken);
  EXPECT_EQ(s.admit(writer(1), true, false),
            V::kTaken);  // its own samples, whatever discovery says
  EXPECT_EQ(s.writers_taken(), 1u);
  EXPECT_EQ(s.ignored_samples(), 0u);
}

TEST(SoleWriter, AnotherWriterIsIgnoredAndCountedWhileTheFirstIsThere) {
  SoleWriter s;
  s.admit(writer(1), true, false);
  EXPECT_EQ(s.admit(writer(2), true, true), V::kIgnoredFirst);
  EXPECT_EQ(s.admit(writer(2), true, true), V::kIgnored);
  EXPECT_EQ(s.admit(writer(3), true, true), V::kIgnoredFirst);
  EXPECT_EQ(s.admit(writer(1), true, true), V::kTaken);
  EXPECT_EQ(s.ignored_samples(), 3u);
  EXPECT_EQ(s.ignored_writers(), 2u);
  EXPECT_FALSE(SoleWriter::taken(V::kIgnoredFirst));
  EXPECT_FALSE(SoleWriter::taken(V::kIgnored));
}

TEST(SoleWriter, ANewWriterIsTakenOnceTheFirstHasLeft) {
  // A restarted estimator: its new writer takes over when the old one left the domain.
  SoleWriter s;
  s.admit(writer(1), true, false);
  EXPECT_EQ(s.admit(writer(2), true, true), V::kIgnoredFirst);
  EXPECT_EQ(s.admit(writer(2), true, false), V::kNewWriter);
  EXPECT_EQ(*s.current(), writer(2));
  EXPECT_EQ(s.admit(writer(1), true, true), V::kIgnoredFirst);  // the old one back: now the other
  EXPECT_EQ(s.writers_taken(), 2u);
}

TEST(SoleWriter, AWriterOfAnotherProcessIsNeverTaken) {
  // A third party's status saying "finished" before the plant's first one must not be taken.
  SoleWriter s;
  EXPECT_EQ(s.admit(writer(9), false, false), V::kIgnoredFirst);
  EXPECT_EQ(s.admit(writer(1), true, false), V::kNewWriter);
  EXPECT_EQ(s.admit(writer(9), false, false), V::kIgnored);  // even once the plant's is gone
  EXPECT_EQ(s.admit(writer(1), true, true), V::kTaken);
  EXPECT_EQ(s.ignored_samples(), 2u);
}

}  // namespace
}  // namespace aero::loop
