// The run digest (common/scoring/run_digest.h): FNV-1a 64 as published, independent of the
// order the samples arrived in, and changed by any change of a sample.
#include "aero/scoring/run_digest.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace aero {
namespace {

struct Entry {
  std::string topic, writer;
  std::uint64_t k;
  std::string payload;
};

std::string digest_of(const std::vector<Entry>& entries) {
  RunDigest d;
  for (const auto& e : entries) d.add(e.topic, e.writer, e.k, e.payload);
  return d.hex();
}

std::vector<Entry> some_run() {
  std::vector<Entry> v;
  for (std::uint64_t k = 0; k < 20; ++k) {
    const std::string p(1, static_cast<char>(k));
    v.push_back({"aero/sensors", "plant", k, "s" + p + std::string("\0\x01", 2)});
    v.push_back({"aero/state", "estimator", k, "x" + p});
    v.push_back({"aero/command", "cascade", k, "c" + p});
    v.push_back({"aero/command", "lqr", k, "l" + p});
  }
  return v;
}

TEST(Fnv1a64, MatchesThePublishedTestVectors) {
  Fnv1a64 empty;
  EXPECT_EQ(empty.value(), 0xcbf29ce484222325ULL);
  EXPECT_EQ(empty.hex(), "cbf29ce484222325");
  Fnv1a64 a;
  a.add(std::string("a"));
  EXPECT_EQ(a.value(), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(a.hex(), "af63dc4c8601ec8c");
  Fnv1a64 foobar;
  foobar.add(std::string("foobar"));
  EXPECT_EQ(foobar.value(), 0x85944171f73967e8ULL);
}

TEST(Fnv1a64, AddingInPiecesEqualsAddingAtOnce) {
  Fnv1a64 whole, pieces;
  whole.add(std::string("foobar"));
  pieces.add(std::string("foo"));
  pieces.add(std::string("bar"));
  EXPECT_EQ(whole.value(), pieces.value());
}

TEST(Fnv1a64, HexIsSixteenDigitsWithLeadingZeros) {
  // Search a short input whose hash has a leading zero nibble: hex() must keep it.
  for (int i = 0; i < 100000; ++i) {
    Fnv1a64 h;
    h.add(std::to_string(i));
    if ((h.value() >> 60) == 0) {
      EXPECT_EQ(h.hex().size(), 16u);
      EXPECT_EQ(h.hex()[0], '0');
      return;
    }
  }
  FAIL() << "no hash with a leading zero nibble found";
}

TEST(RunDigest, IndependentOfInsertionOrder) {
  std::vector<Entry> run = some_run();
  const std::string reference = digest_of(run);
  EXPECT_EQ(reference.size(), 16u);
  for (unsigned seed = 1; seed <= 10; ++seed) {
    std::mt19937 rng(seed);
    std::shuffle(run.begin(), run.end(), rng);
    EXPECT_EQ(digest_of(run), reference) << "seed " << seed;
  }
  std::reverse(run.begin(), run.end());
  EXPECT_EQ(digest_of(run), reference);
}

TEST(RunDigest, EmptyRunHasADigest) {
  const RunDigest d;
  EXPECT_EQ(d.entries(), 0u);
  EXPECT_EQ(d.hex(), Fnv1a64().hex());
}

TEST(RunDigest, ChangesWhenAnyPayloadByteChanges) {
  const std::vector<Entry> run = some_run();
  const std::string reference = digest_of(run);
  // Every byte of the first sensors payload, each flipped in turn.
  for (std::size_t i = 0; i < run[0].payload.size(); ++i) {
    for (unsigned char bit : {0x01, 0x80}) {
      std::vector<Entry> changed = run;
      changed[0].payload[i] = static_cast<char>(changed[0].payload[i] ^ bit);
      EXPECT_NE(digest_of(changed), reference) << "byte " << i << " bit " << int(bit);
    }
  }
  std::vector<Entry> longer = run;
  longer[5].payload.push_back('\0');
  EXPECT_NE(digest_of(longer), reference);
}

TEST(RunDigest, ChangesWhenKTopicOrWriterChanges) {
  const std::vector<Entry> run = some_run();
  const std::string reference = digest_of(run);
  std::vector<Entry> k = run;
  k[7].k = 1000;
  EXPECT_NE(digest_of(k), reference);
  std::vector<Entry> topic = run;
  topic[7].topic = "aero/applied";
  EXPECT_NE(digest_of(topic), reference);
  std::vector<Entry> writer = run;
  writer[7].writer = "mpc";
  EXPECT_NE(digest_of(writer), reference);
}

TEST(RunDigest, SwappingTwoPayloadsBetweenPeriodsChangesIt) {
  std::vector<Entry> run = some_run();
  const std::string reference = digest_of(run);
  // The state payloads of periods 0 and 1 exchanged: the same multiset of payloads.
  std::swap(run[1].payload, run[5].payload);
  EXPECT_NE(digest_of(run), reference);
}

TEST(RunDigest, MovingCharactersBetweenTopicAndWriterChangesIt) {
  // Equal digests mean equal runs: a sample's fields must not run into each other.
  const std::string a = digest_of({{"aero/command", "lqr", 1, "p"}});
  EXPECT_NE(digest_of({{"aero/commandl", "qr", 1, "p"}}), a);
  EXPECT_NE(digest_of({{"aero/comman", "dlqr", 1, "p"}}), a);
}

TEST(RunDigest, ADroppedOrAddedSampleChangesIt) {
  std::vector<Entry> run = some_run();
  const std::string reference = digest_of(run);
  std::vector<Entry> dropped = run;
  dropped.erase(dropped.begin() + 3);
  EXPECT_NE(digest_of(dropped), reference);
  std::vector<Entry> doubled = run;
  doubled.push_back(run[3]);
  EXPECT_NE(digest_of(doubled), reference);
}

TEST(RunDigest, ManySmallRunsGiveDistinctDigests) {
  std::set<std::string> seen;
  for (std::uint64_t k = 0; k < 500; ++k) {
    seen.insert(digest_of({{"aero/state", "estimator", k, "x"}}));
  }
  EXPECT_EQ(seen.size(), 500u);
}

}  // namespace
}  // namespace aero
