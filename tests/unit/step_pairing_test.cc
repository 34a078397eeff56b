// A controller's choice of the period to compute (common/loop/step_pairing.h): lockstep in
// period order, each once, a late joiner starting at the newest period it has, lost periods
// skipped and counted; real time on the newest state, with the start handshake's repeat. Each
// state carries the input applied in the period before it; they are never mixed.
#include "aero/loop/step_pairing.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <vector>

namespace aero::loop {
namespace {

constexpr double kTol = 1e-12;

// Period k's state and the input applied during k-1, distinct for every k.
StepInput period(std::uint64_t k) {
  StepInput in;
  in.state.k = k;
  in.state.t_ns = static_cast<std::int64_t>(k) * 2'000'000;
  const double v = static_cast<double>(k);
  in.state.x = StateVector(v, -v, 0.5 * v, 0.25 * v);
  in.applied_v = k == 0 ? InputVector::Zero() : InputVector(10.0 + v, -10.0 - v);
  return in;
}

std::vector<StepInput> drain(LockstepPairing& p) {
  std::vector<StepInput> out;
  while (const auto in = p.next()) out.push_back(*in);
  return out;
}

std::vector<std::uint64_t> periods(const std::vector<StepInput>& v) {
  std::vector<std::uint64_t> out;
  for (const auto& in : v) out.push_back(in.state.k);
  return out;
}

void expect_whole(const StepInput& in) {
  const StepInput want = period(in.state.k);
  EXPECT_EQ(in.state.t_ns, want.state.t_ns);
  EXPECT_NEAR((in.state.x - want.state.x).norm(), 0.0, kTol) << "k=" << in.state.k;
  EXPECT_NEAR((in.applied_v - want.applied_v).norm(), 0.0, kTol) << "k=" << in.state.k;
}

std::vector<std::uint64_t> range(std::uint64_t from, std::uint64_t to) {
  std::vector<std::uint64_t> out;
  for (std::uint64_t k = from; k <= to; ++k) out.push_back(k);
  return out;
}

// ---------------------------------------------------------------------------------------
// Lockstep.

TEST(LockstepPairing, NothingBeforeTheFirstState) {
  LockstepPairing p;
  EXPECT_FALSE(p.next().has_value());
  EXPECT_FALSE(p.started());
}

TEST(LockstepPairing, EveryPeriodOnceInOrderWithItsOwnAppliedInput) {
  LockstepPairing p;
  std::vector<StepInput> got;
  for (std::uint64_t k = 0; k < 40; ++k) {
    p.add(period(k));
    for (const auto& in : drain(p)) got.push_back(in);
  }
  ASSERT_EQ(periods(got), range(0, 39));
  for (const auto& in : got) expect_whole(in);
  EXPECT_EQ(p.skipped_periods(), 0u);
  EXPECT_EQ(p.next_k(), 40u);
}

TEST(LockstepPairing, SeveralTakenAtOnceAreComputedInOrder) {
  LockstepPairing p;
  p.add(period(0));
  ASSERT_EQ(periods(drain(p)), range(0, 0));
  for (std::uint64_t k = 1; k <= 8; ++k) p.add(period(k));  // one take of a backlog
  const std::vector<StepInput> got = drain(p);
  ASSERT_EQ(periods(got), range(1, 8));
  for (const auto& in : got) expect_whole(in);
  EXPECT_EQ(p.skipped_periods(), 0u);
}

TEST(LockstepPairing, ReplaysAndRepeatsAreNeverComputedTwice) {
  LockstepPairing q;
  std::vector<StepInput> got;
  for (std::uint64_t k = 0; k < 5; ++k) {
    q.add(period(k));
    for (const auto& in : drain(q)) got.push_back(in);
  }
  ASSERT_EQ(periods(got), range(0, 4));
  // The writer's history replayed to a reader that matched again, and a plain resend.
  for (std::uint64_t k = 0; k < 5; ++k) q.add(period(k));
  q.add(period(4));
  EXPECT_TRUE(drain(q).empty());
  EXPECT_EQ(q.next_k(), 5u);
  q.add(period(5));
  const auto five = q.next();
  ASSERT_TRUE(five.has_value());
  EXPECT_EQ(five->state.k, 5u);
  expect_whole(*five);
  EXPECT_EQ(q.skipped_periods(), 0u);
}

TEST(LockstepPairing, LateJoinerStartsAtTheNewestPeriodItHas) {
  LockstepPairing p;
  for (std::uint64_t k = 100; k <= 110; ++k) p.add(period(k));  // the history, on joining
  const std::vector<StepInput> got = drain(p);
  ASSERT_EQ(periods(got), range(110, 110));
  expect_whole(got[0]);
  EXPECT_TRUE(p.started());
  EXPECT_EQ(p.next_k(), 111u);
  EXPECT_EQ(p.skipped_periods(), 0u) << "joining late is not skipping";

  // It never goes back to the older ones, and goes on from 111.
  for (std::uint64_t k = 100; k <= 110; ++k) p.add(period(k));
  EXPECT_TRUE(drain(p).empty());
  p.add(period(111));
  p.add(period(112));
  EXPECT_EQ(periods(drain(p)), range(111, 112));
}

TEST(LockstepPairing, PeriodsLostBehindTheHistoryAreSkippedAndCounted) {
  // A shadow behind the writer's history: states 4 and 5 never come. It goes on at 6, and
  // says it skipped two periods.
  LockstepPairing p;
  std::vector<StepInput> got;
  for (std::uint64_t k = 0; k <= 3; ++k) {
    p.add(period(k));
    for (const auto& in : drain(p)) got.push_back(in);
  }
  p.add(period(6));
  for (const auto& in : drain(p)) got.push_back(in);
  ASSERT_EQ(periods(got), (std::vector<std::uint64_t>{0, 1, 2, 3, 6}));
  expect_whole(got.back());
  EXPECT_EQ(p.skipped_periods(), 2u);
  EXPECT_EQ(p.next_k(), 7u);
}

// ---------------------------------------------------------------------------------------
// Real time.

TEST(RealtimePairing, NothingToComputeWithoutAState) {
  RealtimePairing p;
  StepInput in;
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kNone);
}

TEST(RealtimePairing, ComputesTheNewestStateWithItsOwnAppliedInput) {
  RealtimePairing p;
  p.add(period(4));
  p.add(period(6));
  p.add(period(5));  // older than the newest: ignored
  StepInput in;
  ASSERT_EQ(p.next(&in), RealtimePairing::Action::kCompute);
  EXPECT_EQ(in.state.k, 6u);
  expect_whole(in);
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kNone) << "nothing new";
}

TEST(RealtimePairing, SameStateAgainIsARepeat) {
  RealtimePairing p;
  p.add(period(0));
  StepInput in;
  ASSERT_EQ(p.next(&in), RealtimePairing::Action::kCompute);
  p.add(period(0));  // the plant's start handshake says period 0 again
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kRepeat);
  p.add(period(0));
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kRepeat);
  p.add(period(1));
  ASSERT_EQ(p.next(&in), RealtimePairing::Action::kCompute);
  EXPECT_EQ(in.state.k, 1u);
  expect_whole(in);
}

TEST(RealtimePairing, OlderStateIsNothing) {
  RealtimePairing p;
  p.add(period(7));
  StepInput in;
  ASSERT_EQ(p.next(&in), RealtimePairing::Action::kCompute);
  p.add(period(5));
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kNone);
  EXPECT_EQ(in.state.k, 7u) << "the input is left alone";
}

}  // namespace
}  // namespace aero::loop
