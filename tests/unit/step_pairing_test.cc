// A controller's pairing of the state of period k with the input applied in period k-1
// (common/loop/step_pairing.h): lockstep in period order whatever the arrival order, a late
// joiner starting at the newest period it can compute, lost applied inputs skipped and
// counted; real time on the newest samples, with the start handshake's repeat.
#include "aero/loop/step_pairing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

namespace aero::loop {
namespace {

constexpr double kTol = 1e-12;

TimedState state(std::uint64_t k) {
  TimedState s;
  s.k = k;
  s.t_ns = static_cast<std::int64_t>(k) * 2'000'000;
  const double v = static_cast<double>(k);
  s.x = StateVector(v, -v, 0.5 * v, 0.25 * v);
  return s;
}

InputVector applied(std::uint64_t k) {
  const double v = static_cast<double>(k);
  return InputVector(10.0 + v, -10.0 - v);
}

// Every period computed now, in the order next() gives them.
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

void expect_paired(const StepInput& in) {
  const std::uint64_t k = in.state.k;
  EXPECT_EQ(in.state.t_ns, state(k).t_ns);
  EXPECT_NEAR(in.state.x[kPitch], static_cast<double>(k), kTol);
  if (k == 0) {
    EXPECT_NEAR(in.applied_v.norm(), 0.0, kTol);
  } else {
    EXPECT_NEAR(in.applied_v[kV0], applied(k - 1)[kV0], kTol) << "k=" << k;
    EXPECT_NEAR(in.applied_v[kV1], applied(k - 1)[kV1], kTol) << "k=" << k;
  }
}

// ---------------------------------------------------------------------------------------
// Lockstep.

TEST(LockstepPairing, PeriodZeroNeedsNoAppliedInput) {
  LockstepPairing p;
  EXPECT_FALSE(p.next().has_value());
  p.add_state(state(0));
  const auto in = p.next();
  ASSERT_TRUE(in.has_value());
  EXPECT_EQ(in->state.k, 0u);
  expect_paired(*in);
  EXPECT_TRUE(p.started());
  EXPECT_EQ(p.next_k(), 1u);
  EXPECT_FALSE(p.next().has_value());
}

TEST(LockstepPairing, PeriodNeedsBothItsStateAndThePreviousAppliedInput) {
  LockstepPairing p;
  p.add_state(state(0));
  ASSERT_TRUE(p.next().has_value());
  p.add_state(state(1));
  EXPECT_FALSE(p.next().has_value()) << "state(1) without applied(0)";
  p.add_applied(0, applied(0));
  const auto one = p.next();
  ASSERT_TRUE(one.has_value());
  EXPECT_EQ(one->state.k, 1u);
  expect_paired(*one);

  p.add_applied(1, applied(1));
  EXPECT_FALSE(p.next().has_value()) << "applied(1) without state(2)";
  p.add_state(state(2));
  const auto two = p.next();
  ASSERT_TRUE(two.has_value());
  EXPECT_EQ(two->state.k, 2u);
  expect_paired(*two);
  EXPECT_EQ(p.skipped_periods(), 0u);
}

TEST(LockstepPairing, AnyArrivalOrderComputesEveryPeriodOnceInOrder) {
  // Periods 0..39 of both streams, shuffled, fed one sample at a time. Each stream is in
  // order on its own (reliable, per writer); only the interleaving varies.
  constexpr std::uint64_t kN = 40;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    std::vector<bool> is_state;  // the interleaving: true = the next state, false = applied
    for (std::uint64_t k = 0; k < kN; ++k) {
      is_state.push_back(true);
      is_state.push_back(false);
    }
    std::shuffle(is_state.begin(), is_state.end(), rng);
    LockstepPairing p;
    std::uint64_t next_state = 0, next_applied = 0;
    std::vector<StepInput> got;
    // Period 0 first, as the plant does: the loop starts with state(0).
    p.add_state(state(next_state++));
    for (bool s : is_state) {
      if (s && next_state < kN) p.add_state(state(next_state++));
      if (!s && next_applied < kN) {
        p.add_applied(next_applied, applied(next_applied));
        ++next_applied;
      }
      for (const auto& in : drain(p)) got.push_back(in);
    }
    std::vector<std::uint64_t> want(kN);
    for (std::uint64_t k = 0; k < kN; ++k) want[k] = k;
    ASSERT_EQ(periods(got), want) << "seed " << seed;
    for (const auto& in : got) expect_paired(in);
    EXPECT_EQ(p.skipped_periods(), 0u);
  }
}

TEST(LockstepPairing, StateBeforeTheAppliedInputOrAfterGivesTheSamePairs) {
  LockstepPairing states_first, applied_first;
  states_first.add_state(state(0));
  applied_first.add_state(state(0));
  std::vector<StepInput> a = drain(states_first), b = drain(applied_first);
  for (std::uint64_t k = 1; k < 10; ++k) {
    states_first.add_state(state(k));
    states_first.add_applied(k - 1, applied(k - 1));
    applied_first.add_applied(k - 1, applied(k - 1));
    applied_first.add_state(state(k));
    for (const auto& in : drain(states_first)) a.push_back(in);
    for (const auto& in : drain(applied_first)) b.push_back(in);
  }
  ASSERT_EQ(periods(a), periods(b));
  ASSERT_EQ(a.size(), 10u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].applied_v, b[i].applied_v);
    EXPECT_EQ(a[i].state.x, b[i].state.x);
  }
}

TEST(LockstepPairing, ReplaysAndRepeatsAreNeverComputedTwice) {
  LockstepPairing p;
  p.add_state(state(0));
  std::vector<StepInput> got = drain(p);
  for (std::uint64_t k = 1; k < 5; ++k) {
    p.add_applied(k - 1, applied(k - 1));
    p.add_state(state(k));
    for (const auto& in : drain(p)) got.push_back(in);
  }
  ASSERT_EQ(periods(got), (std::vector<std::uint64_t>{0, 1, 2, 3, 4}));
  // The writers' history replayed to a reader that matched again, and a plain resend.
  for (std::uint64_t k = 0; k < 5; ++k) {
    p.add_state(state(k));
    if (k > 0) p.add_applied(k - 1, applied(k - 1));
  }
  p.add_state(state(4));
  EXPECT_TRUE(drain(p).empty());
  EXPECT_EQ(p.next_k(), 5u);
  // The next period still computes normally.
  p.add_applied(4, applied(4));
  p.add_state(state(5));
  const auto five = p.next();
  ASSERT_TRUE(five.has_value());
  EXPECT_EQ(five->state.k, 5u);
  expect_paired(*five);
}

TEST(LockstepPairing, LateJoinerStartsAtTheNewestPeriodWithItsAppliedInput) {
  LockstepPairing p;
  for (std::uint64_t k = 100; k <= 110; ++k) p.add_state(state(k));
  for (std::uint64_t k = 99; k <= 105; ++k) p.add_applied(k, applied(k));
  const std::vector<StepInput> got = drain(p);
  // applied(105) is the newest applied input: state(106) is the newest it completes.
  ASSERT_EQ(periods(got), std::vector<std::uint64_t>{106});
  expect_paired(got[0]);
  EXPECT_TRUE(p.started());
  EXPECT_EQ(p.next_k(), 107u);
  EXPECT_EQ(p.skipped_periods(), 0u);

  // It never goes back to the older ones, and goes on from 107 as its inputs come.
  for (std::uint64_t k = 100; k <= 105; ++k) p.add_state(state(k));
  EXPECT_TRUE(drain(p).empty());
  p.add_applied(106, applied(106));
  p.add_applied(107, applied(107));
  EXPECT_EQ(periods(drain(p)), (std::vector<std::uint64_t>{107, 108}));
}

TEST(LockstepPairing, JoinerWithoutAnyAppliedInputWaitsOnTheNewestState) {
  LockstepPairing p;
  for (std::uint64_t k = 50; k <= 53; ++k) p.add_state(state(k));
  EXPECT_FALSE(p.next().has_value());
  EXPECT_FALSE(p.started());
  p.add_applied(52, applied(52));
  const std::vector<StepInput> got = drain(p);
  ASSERT_EQ(periods(got), std::vector<std::uint64_t>{53});
  expect_paired(got[0]);
}

TEST(LockstepPairing, StartedPairingSkipsAPeriodWhoseAppliedInputIsLostAndCountsIt) {
  LockstepPairing p;
  p.add_state(state(0));
  std::vector<StepInput> first = drain(p);
  for (std::uint64_t k = 1; k <= 3; ++k) {
    p.add_applied(k - 1, applied(k - 1));
    p.add_state(state(k));
    for (const auto& in : drain(p)) first.push_back(in);
  }
  ASSERT_EQ(periods(first), (std::vector<std::uint64_t>{0, 1, 2, 3}));

  // applied(3) and applied(4) are lost for good; applied(5) came, so did the states.
  p.add_state(state(4));
  p.add_state(state(5));
  EXPECT_TRUE(drain(p).empty()) << "no applied input after 3 yet: wait, do not skip";
  EXPECT_EQ(p.skipped_periods(), 0u);
  p.add_applied(5, applied(5));
  p.add_state(state(6));
  const std::vector<StepInput> got = drain(p);
  ASSERT_EQ(periods(got), std::vector<std::uint64_t>{6});
  expect_paired(got[0]);
  EXPECT_EQ(p.skipped_periods(), 2u);  // 4 and 5
  EXPECT_EQ(p.next_k(), 7u);
}

TEST(LockstepPairing, PeriodsLostWithTheirStatesAreCountedAsSkippedToo) {
  // A shadow behind the writers' history loses the oldest samples of both streams: states
  // 4 and 5 and applied 3 and 4 never come. It goes on at 6, and says it skipped two periods.
  LockstepPairing p;
  p.add_state(state(0));
  std::vector<StepInput> got = drain(p);
  for (std::uint64_t k = 1; k <= 3; ++k) {
    p.add_applied(k - 1, applied(k - 1));
    p.add_state(state(k));
    for (const auto& in : drain(p)) got.push_back(in);
  }
  ASSERT_EQ(periods(got), (std::vector<std::uint64_t>{0, 1, 2, 3}));
  p.add_applied(5, applied(5));
  p.add_state(state(6));
  const std::vector<StepInput> after = drain(p);
  ASSERT_EQ(periods(after), std::vector<std::uint64_t>{6});
  expect_paired(after[0]);
  EXPECT_EQ(p.skipped_periods(), 2u);  // 4 and 5
}

TEST(LockstepPairing, JoiningLateIsNotSkipping) {
  LockstepPairing p;
  for (std::uint64_t k = 100; k <= 110; ++k) p.add_state(state(k));
  for (std::uint64_t k = 99; k <= 109; ++k) p.add_applied(k, applied(k));
  EXPECT_EQ(periods(drain(p)), std::vector<std::uint64_t>{110});
  EXPECT_EQ(p.skipped_periods(), 0u);
}

// ---------------------------------------------------------------------------------------
// Real time.

TEST(RealtimePairing, NothingToComputeWithoutAState) {
  RealtimePairing p;
  StepInput in;
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kNone);
  p.add_applied(3, applied(3));
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kNone);
}

TEST(RealtimePairing, ComputesTheNewestStateWithTheNewestAppliedInput) {
  RealtimePairing p;
  p.add_state(state(4));
  p.add_state(state(6));
  p.add_state(state(5));  // older than the newest: ignored
  p.add_applied(3, applied(3));
  p.add_applied(5, applied(5));
  p.add_applied(4, applied(4));  // older: ignored
  StepInput in;
  ASSERT_EQ(p.next(&in), RealtimePairing::Action::kCompute);
  EXPECT_EQ(in.state.k, 6u);
  EXPECT_NEAR(in.state.x[kPitch], 6.0, kTol);
  EXPECT_NEAR(in.applied_v[kV0], applied(5)[kV0], kTol);
  EXPECT_NEAR(in.applied_v[kV1], applied(5)[kV1], kTol);
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kNone) << "nothing new";
}

TEST(RealtimePairing, FirstStateWithoutAnAppliedInputUsesZero) {
  RealtimePairing p;
  p.add_state(state(0));
  StepInput in;
  in.applied_v = InputVector(5.0, 5.0);
  ASSERT_EQ(p.next(&in), RealtimePairing::Action::kCompute);
  EXPECT_EQ(in.state.k, 0u);
  EXPECT_NEAR(in.applied_v.norm(), 0.0, kTol);
}

TEST(RealtimePairing, SameStateAgainIsARepeat) {
  RealtimePairing p;
  p.add_state(state(0));
  StepInput in;
  ASSERT_EQ(p.next(&in), RealtimePairing::Action::kCompute);
  p.add_state(state(0));  // the plant's start handshake says period 0 again
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kRepeat);
  p.add_state(state(0));
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kRepeat);
  p.add_state(state(1));
  ASSERT_EQ(p.next(&in), RealtimePairing::Action::kCompute);
  EXPECT_EQ(in.state.k, 1u);
}

TEST(RealtimePairing, OlderStateIsNothing) {
  RealtimePairing p;
  p.add_state(state(7));
  StepInput in;
  ASSERT_EQ(p.next(&in), RealtimePairing::Action::kCompute);
  p.add_state(state(5));
  EXPECT_EQ(p.next(&in), RealtimePairing::Action::kNone);
  EXPECT_EQ(in.state.k, 7u) << "the input is left alone";
}

}  // namespace
}  // namespace aero::loop
