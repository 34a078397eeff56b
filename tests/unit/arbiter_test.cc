// The arbiter (common/loop/arbiter.h): who is in charge of the motors, period by period.
// Lockstep (window 0, decide) and real time's window (decide_realtime; its holds and own
// deadlines are arbiter_realtime_test.cc's); failover on a miss,
// a non-finite or an out-of-range command; stale, repeated, future and unknown commands;
// immediate, deferred and refused selects; the constructor's checks; determinism.
#include "aero/loop/arbiter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace aero::loop {
namespace {

constexpr double kTolV = 1e-12;

InputVector volts(double v0, double v1) { return InputVector(v0, v1); }

ArbiterConfig config(std::vector<std::string> order, std::uint64_t window = 0) {
  ArbiterConfig c;
  c.known = order;
  c.order = std::move(order);
  c.window_periods = window;
  return c;
}

std::vector<LoopEvent> events_of(const Decision& d, EventKind kind) {
  std::vector<LoopEvent> out;
  for (const auto& e : d.events) {
    if (e.kind == kind) out.push_back(e);
  }
  return out;
}

bool has_failover_of(const Decision& d, const std::string& id) {
  for (const auto& e : events_of(d, EventKind::kFailover)) {
    if (e.controller == id) return true;
  }
  return false;
}

void expect_volts(const InputVector& u, double v0, double v1) {
  EXPECT_NEAR(u[kV0], v0, kTolV);
  EXPECT_NEAR(u[kV1], v1, kTolV);
}

// Real time with nothing in the ledger: no controller can be blamed for a stale command.
Decision rt(Arbiter& a, std::uint64_t k) {
  static const CommonCause nothing_seen(2'000'000);
  return a.decide_realtime(k, 1, nothing_seen, true);
}

// Both controllers answer period k with their own voltages.
void both_answer(Arbiter& a, std::uint64_t k) {
  ASSERT_EQ(a.offer("cascade", k, volts(1.0, 2.0)), Offer::kAccepted);
  ASSERT_EQ(a.offer("lqr", k, volts(3.0, 4.0)), Offer::kAccepted);
}

// ---------------------------------------------------------------------------------------
// Commands that fail the controller in charge over, and clamping.

TEST(ArbiterCommand, NanCommandFailsOverAtOnce) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ASSERT_EQ(a.offer("cascade", 0, volts(nan, 1.0)), Offer::kAccepted);
  ASSERT_EQ(a.offer("lqr", 0, volts(3.0, 4.0)), Offer::kAccepted);
  const Decision d = a.decide(0, false);
  ASSERT_EQ(d.events.size(), 1u);
  EXPECT_EQ(d.events[0].kind, EventKind::kFailover);
  EXPECT_EQ(d.events[0].reason, EventReason::kNonFinite);
  EXPECT_EQ(d.events[0].controller, "cascade");
  EXPECT_EQ(d.events[0].next, "lqr");
  EXPECT_EQ(d.events[0].k, 0u);
  EXPECT_EQ(d.from, "lqr");
  expect_volts(d.u_v, 3.0, 4.0);
  EXPECT_EQ(a.active(), "lqr");
  EXPECT_EQ(a.failovers(), 1u);
  // A bad command is not a missed period.
  EXPECT_EQ(a.deadline_misses("cascade"), 0u);
}

TEST(ArbiterCommand, InfiniteCommandFailsOverAtOnce) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  ASSERT_EQ(a.offer("cascade", 0, volts(0.0, -std::numeric_limits<double>::infinity())),
            Offer::kAccepted);
  ASSERT_EQ(a.offer("lqr", 0, volts(3.0, 4.0)), Offer::kAccepted);
  const Decision d = a.decide(0, false);
  ASSERT_EQ(events_of(d, EventKind::kFailover).size(), 1u);
  EXPECT_EQ(d.events[0].reason, EventReason::kNonFinite);
  EXPECT_EQ(d.from, "lqr");
  EXPECT_TRUE(d.u_v.allFinite());
}

TEST(ArbiterCommand, NonFiniteCommandOfTheLastControllerGivesTheSafeOutput) {
  Arbiter a(config({"cascade"}));
  a.begin_period(0);
  a.offer("cascade", 0, volts(std::numeric_limits<double>::quiet_NaN(), 0.0));
  const Decision d = a.decide(0, false);
  EXPECT_EQ(d.from, "");
  expect_volts(d.u_v, 0.0, 0.0);
  ASSERT_EQ(d.events.size(), 1u);
  EXPECT_EQ(d.events[0].next, "");
  EXPECT_TRUE(a.order().empty());
}

TEST(ArbiterCommand, OutOfRangeCommandFailsOver) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  a.offer("cascade", 0, volts(2.0, -36.5));  // past out_of_range_v = 36
  a.offer("lqr", 0, volts(3.0, 4.0));
  const Decision d = a.decide(0, false);
  ASSERT_EQ(d.events.size(), 1u);
  EXPECT_EQ(d.events[0].kind, EventKind::kFailover);
  EXPECT_EQ(d.events[0].reason, EventReason::kOutOfRange);
  EXPECT_EQ(d.events[0].controller, "cascade");
  EXPECT_EQ(d.from, "lqr");
  expect_volts(d.u_v, 3.0, 4.0);
}

TEST(ArbiterCommand, CommandAtTheOutOfRangeBoundIsClampedNotFailedOver) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  a.offer("cascade", 0, volts(36.0, -36.0));
  a.offer("lqr", 0, volts(3.0, 4.0));
  const Decision d = a.decide(0, false);
  EXPECT_TRUE(d.events.empty());
  EXPECT_EQ(d.from, "cascade");
  EXPECT_TRUE(d.saturated);
  expect_volts(d.u_v, 24.0, -24.0);
}

TEST(ArbiterCommand, CommandPastTheLimitIsClampedAndSaturated) {
  Arbiter a(config({"cascade"}));
  a.begin_period(0);
  a.offer("cascade", 0, volts(30.0, -5.0));
  const Decision d = a.decide(0, false);
  EXPECT_EQ(d.from, "cascade");
  EXPECT_TRUE(d.saturated);
  expect_volts(d.u_v, 24.0, -5.0);
  EXPECT_TRUE(d.events.empty());
}

TEST(ArbiterCommand, CommandWithinTheLimitPassesUnchanged) {
  Arbiter a(config({"cascade"}));
  a.begin_period(0);
  a.offer("cascade", 0, volts(-24.0, 11.5));
  const Decision d = a.decide(0, false);
  EXPECT_FALSE(d.saturated);
  expect_volts(d.u_v, -24.0, 11.5);
}

// ---------------------------------------------------------------------------------------
// Lockstep deadlines.

TEST(ArbiterLockstep, SilentActiveFailsOverToTheNextAtTheDeadline) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  both_answer(a, 0);
  EXPECT_TRUE(a.ready(0));
  EXPECT_EQ(a.decide(0, false).from, "cascade");

  a.begin_period(1);
  a.offer("lqr", 1, volts(5.0, 6.0));
  EXPECT_FALSE(a.ready_active(1));
  EXPECT_FALSE(a.ready(1));
  const Decision d = a.decide(1, true);
  const auto failovers = events_of(d, EventKind::kFailover);
  ASSERT_EQ(failovers.size(), 1u);
  EXPECT_EQ(failovers[0].reason, EventReason::kMissedPeriod);
  EXPECT_EQ(failovers[0].controller, "cascade");
  EXPECT_EQ(failovers[0].next, "lqr");
  EXPECT_EQ(failovers[0].k, 1u);
  EXPECT_EQ(failovers[0].newest_k, 0u);
  EXPECT_EQ(d.from, "lqr");
  expect_volts(d.u_v, 5.0, 6.0);
  EXPECT_EQ(a.deadline_misses("cascade"), 1u);
  EXPECT_EQ(a.deadline_misses("lqr"), 0u);
  EXPECT_EQ(a.failovers(), 1u);
  EXPECT_EQ(a.order(), std::vector<std::string>{"lqr"});
}

TEST(ArbiterLockstep, NoControllerLeftGivesTheSafeOutput) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  const Decision d = a.decide(0, true);
  const auto failovers = events_of(d, EventKind::kFailover);
  ASSERT_EQ(failovers.size(), 2u);
  EXPECT_EQ(failovers[0].controller, "cascade");
  EXPECT_EQ(failovers[0].next, "lqr");
  EXPECT_EQ(failovers[1].controller, "lqr");
  EXPECT_EQ(failovers[1].next, "");
  EXPECT_EQ(d.from, "");
  expect_volts(d.u_v, 0.0, 0.0);
  EXPECT_FALSE(d.saturated);
  EXPECT_EQ(a.active(), "");
  EXPECT_FALSE(a.ready_active(0));

  // Later periods stay on the safe output, with no more events.
  a.begin_period(1);
  EXPECT_EQ(a.offer("cascade", 1, volts(1.0, 1.0)), Offer::kAccepted);
  const Decision later = a.decide(1, true);
  EXPECT_EQ(later.from, "");
  expect_volts(later.u_v, 0.0, 0.0);
  EXPECT_TRUE(events_of(later, EventKind::kFailover).empty());
  EXPECT_EQ(a.failovers(), 2u);
}

TEST(ArbiterLockstep, SelectFromTheSafeOutputHandsTheMotorsBackOnceTheControllerAnswers) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  a.decide(0, true);  // nobody answered: both failed over, the safe output
  ASSERT_EQ(a.active(), "");

  // The operator's way back: a select of a controller that answers again.
  a.begin_period(1);
  const LoopEvent e = a.select({"lqr", "cascade"}, 7);
  EXPECT_EQ(e.kind, EventKind::kSelectDeferred);  // lqr has not answered in a while
  std::uint64_t k = 1;
  for (; k < 10 && a.active() != "lqr"; ++k) {
    if (k > 1) a.begin_period(k);
    both_answer(a, k);
    const Decision d = a.decide(k, false);
    for (const auto& applied : events_of(d, EventKind::kSelectApplied)) {
      EXPECT_EQ(applied.request_id, 7u);
    }
    if (a.active() == "lqr") expect_volts(d.u_v, 3.0, 4.0);
  }
  EXPECT_EQ(a.active(), "lqr") << "still on the safe output after period " << k;
  EXPECT_EQ(a.order(), (std::vector<std::string>{"lqr", "cascade"}));
}

TEST(ArbiterLockstep, SilentShadowStopsBeingWaitedForAndIsWaitedForAgainOnceItAnswers) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  both_answer(a, 0);
  a.decide(0, false);

  // Period 1: the shadow is silent; the plant waits for it until the deadline.
  a.begin_period(1);
  a.offer("cascade", 1, volts(1.0, 2.0));
  EXPECT_TRUE(a.ready_active(1));
  EXPECT_FALSE(a.ready(1));
  const Decision d1 = a.decide(1, true);
  const auto stopped = events_of(d1, EventKind::kStoppedAnswering);
  ASSERT_EQ(stopped.size(), 1u);
  EXPECT_EQ(stopped[0].controller, "lqr");
  EXPECT_EQ(stopped[0].k, 1u);
  EXPECT_EQ(stopped[0].newest_k, 0u);
  EXPECT_TRUE(events_of(d1, EventKind::kFailover).empty());
  EXPECT_EQ(d1.from, "cascade");

  // Period 2: no longer waited for, and said only once.
  a.begin_period(2);
  a.offer("cascade", 2, volts(1.0, 2.0));
  EXPECT_TRUE(a.ready(2));
  const Decision d2 = a.decide(2, true);
  EXPECT_TRUE(d2.events.empty());

  // Period 3: it answers the current period; from period 4 on it is waited for again.
  a.begin_period(3);
  a.offer("cascade", 3, volts(1.0, 2.0));
  EXPECT_TRUE(a.ready(3));
  ASSERT_EQ(a.offer("lqr", 3, volts(3.0, 4.0)), Offer::kAccepted);
  EXPECT_TRUE(a.ready(3));
  EXPECT_TRUE(a.decide(3, false).events.empty());

  a.begin_period(4);
  a.offer("cascade", 4, volts(1.0, 2.0));
  EXPECT_FALSE(a.ready(4));
  a.offer("lqr", 4, volts(3.0, 4.0));
  EXPECT_TRUE(a.ready(4));
}

// Period 0 waits for every controller of the run, not only those already heard from: a
// shadow that starts late (its schedule not in yet) would otherwise join at a later period
// and its first commands would be missing from the run (CI: lqr's periods 0-24).
TEST(ArbiterLockstep, ShadowThatNeverAnsweredIsWaitedForUntilADeadlinePasses) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  a.offer("cascade", 0, volts(1.0, 2.0));
  EXPECT_FALSE(a.ready(0)) << "lqr has not answered period 0";
  const Decision d = a.decide(0, true);
  EXPECT_EQ(d.from, "cascade");
  a.begin_period(1);
  a.offer("cascade", 1, volts(1.0, 2.0));
  EXPECT_TRUE(a.ready(1)) << "after a passed deadline the silent shadow is not waited for";
  a.decide(1, false);
  a.begin_period(2);
  a.offer("lqr", 2, volts(3.0, 4.0));
  a.offer("cascade", 2, volts(1.0, 2.0));
  a.decide(2, false);
  a.begin_period(3);
  a.offer("cascade", 3, volts(1.0, 2.0));
  EXPECT_FALSE(a.ready(3)) << "answering the current period makes it live again";
}

TEST(ArbiterLockstep, WithoutAPassedDeadlineASilentShadowIsStillWaitedFor) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  both_answer(a, 0);
  a.decide(0, false);
  a.begin_period(1);
  a.offer("cascade", 1, volts(1.0, 2.0));
  const Decision d = a.decide(1, false);
  EXPECT_TRUE(events_of(d, EventKind::kStoppedAnswering).empty());
  a.begin_period(2);
  a.offer("cascade", 2, volts(1.0, 2.0));
  EXPECT_FALSE(a.ready(2));
}

// ---------------------------------------------------------------------------------------
// Which commands count.

TEST(ArbiterOffer, StaleCommandIsDropped) {
  Arbiter a(config({"cascade"}));
  a.begin_period(5);
  EXPECT_EQ(a.offer("cascade", 4, volts(9.0, 9.0)), Offer::kStale);
  EXPECT_EQ(a.offer("cascade", 0, volts(9.0, 9.0)), Offer::kStale);
  EXPECT_FALSE(a.ready(5));
  EXPECT_EQ(a.offer("cascade", 5, volts(1.0, 2.0)), Offer::kAccepted);
  EXPECT_TRUE(a.ready(5));
}

TEST(ArbiterOffer, RepeatOfTheSamePeriodIsDroppedAndDoesNotReplaceTheFirst) {
  Arbiter a(config({"cascade"}));
  a.begin_period(2);
  ASSERT_EQ(a.offer("cascade", 2, volts(1.0, 2.0)), Offer::kAccepted);
  EXPECT_EQ(a.offer("cascade", 2, volts(7.0, 8.0)), Offer::kStale);
  const Decision d = a.decide(2, false);
  expect_volts(d.u_v, 1.0, 2.0);
}

TEST(ArbiterOffer, FutureCommandIsRejectedAndCountedPerController) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(3);
  EXPECT_EQ(a.offer("cascade", 4, volts(1.0, 1.0)), Offer::kFuture);
  EXPECT_EQ(a.offer("cascade", 100, volts(1.0, 1.0)), Offer::kFuture);
  EXPECT_EQ(a.future_commands("cascade"), 2u);
  EXPECT_EQ(a.future_commands("lqr"), 0u);
  EXPECT_FALSE(a.ready_active(3));
  EXPECT_FALSE(a.ready_active(4));
}

TEST(ArbiterOffer, FutureCommandNeverBecomesTheNewest) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  const std::uint64_t far = std::uint64_t{1} << 62;
  EXPECT_EQ(a.offer("cascade", far, volts(20.0, 20.0)), Offer::kFuture);
  for (std::uint64_t k = 0; k < 3; ++k) {
    a.begin_period(k);
    const double v = 1.0 + static_cast<double>(k);
    ASSERT_EQ(a.offer("cascade", k, volts(v, -v)), Offer::kAccepted) << "k=" << k;
    ASSERT_EQ(a.offer("lqr", k, volts(0.5, 0.5)), Offer::kAccepted) << "k=" << k;
    EXPECT_TRUE(a.ready(k));
    const Decision d = a.decide(k, false);
    EXPECT_TRUE(d.events.empty()) << "k=" << k;
    EXPECT_EQ(d.from, "cascade");
    expect_volts(d.u_v, v, -v);
  }
  EXPECT_EQ(a.future_commands("cascade"), 1u);
  EXPECT_EQ(a.failovers(), 0u);
}

TEST(ArbiterOffer, UnknownIdIsRejectedAndCounted) {
  Arbiter a(config({"cascade"}));
  a.begin_period(0);
  EXPECT_EQ(a.offer("mpc", 0, volts(5.0, 5.0)), Offer::kUnknown);
  EXPECT_EQ(a.offer("", 0, volts(5.0, 5.0)), Offer::kUnknown);
  EXPECT_EQ(a.unknown_commands(), 2u);
  EXPECT_FALSE(a.is_known("mpc"));
  EXPECT_FALSE(a.ready(0));
  a.offer("cascade", 0, volts(1.0, 2.0));
  const Decision d = a.decide(0, false);
  EXPECT_EQ(d.from, "cascade");
  expect_volts(d.u_v, 1.0, 2.0);
}

TEST(ArbiterOffer, PeriodNeverGoesBack) {
  Arbiter a(config({"cascade"}));
  a.begin_period(7);
  a.begin_period(3);
  EXPECT_EQ(a.period(), 7u);
  EXPECT_EQ(a.offer("cascade", 5, volts(1.0, 1.0)), Offer::kStale);
}

// ---------------------------------------------------------------------------------------
// Real time.

TEST(ArbiterRealtime, CommandOlderThanTheWindowIsStale) {
  Arbiter a(config({"cascade"}, 1));
  a.begin_period(3);
  EXPECT_EQ(a.offer("cascade", 1, volts(1.0, 1.0)), Offer::kStale);
  EXPECT_EQ(a.offer("cascade", 2, volts(1.0, 1.0)), Offer::kAccepted);
  EXPECT_EQ(a.offer("cascade", 2, volts(1.0, 1.0)), Offer::kStale);
  EXPECT_EQ(a.offer("cascade", 3, volts(2.0, 2.0)), Offer::kAccepted);
  // An older one after a newer one does not replace it.
  EXPECT_EQ(a.offer("cascade", 2, volts(9.0, 9.0)), Offer::kStale);
  expect_volts(rt(a, 3).u_v, 2.0, 2.0);
}

// ---------------------------------------------------------------------------------------
// Selects.

TEST(ArbiterSelect, EmptyOrderIsRefused) {
  Arbiter a(config({"cascade", "lqr"}));
  const LoopEvent e = a.select({}, 11);
  EXPECT_EQ(e.kind, EventKind::kSelectRefused);
  EXPECT_EQ(e.reason, EventReason::kEmptyOrder);
  EXPECT_EQ(e.request_id, 11u);
  EXPECT_EQ(a.order(), (std::vector<std::string>{"cascade", "lqr"}));
  EXPECT_FALSE(a.select_pending());
}

TEST(ArbiterSelect, UnknownControllerIsRefusedAndNamed) {
  Arbiter a(config({"cascade", "lqr"}));
  const LoopEvent e = a.select({"lqr", "mpc"}, 12);
  EXPECT_EQ(e.kind, EventKind::kSelectRefused);
  EXPECT_EQ(e.reason, EventReason::kUnknownController);
  EXPECT_EQ(e.controller, "mpc");
  EXPECT_EQ(e.request_id, 12u);
  EXPECT_EQ(a.active(), "cascade");
  EXPECT_FALSE(a.select_pending());
}

TEST(ArbiterSelect, DuplicateControllerIsRefused) {
  Arbiter a(config({"cascade", "lqr"}));
  const LoopEvent e = a.select({"lqr", "cascade", "lqr"}, 13);
  EXPECT_EQ(e.kind, EventKind::kSelectRefused);
  EXPECT_EQ(e.reason, EventReason::kDuplicate);
  EXPECT_EQ(e.controller, "lqr");
  EXPECT_EQ(e.request_id, 13u);
  EXPECT_EQ(a.order(), (std::vector<std::string>{"cascade", "lqr"}));
}

TEST(ArbiterSelect, SelectOfAControllerInStepAppliesAtOnce) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  both_answer(a, 0);
  a.decide(0, false);
  a.begin_period(1);
  both_answer(a, 1);
  const LoopEvent e = a.select({"lqr", "cascade"}, 7);
  EXPECT_EQ(e.kind, EventKind::kSelectApplied);
  EXPECT_EQ(e.request_id, 7u);
  EXPECT_EQ(e.controller, "lqr");
  EXPECT_EQ(e.k, 1u);
  EXPECT_FALSE(a.select_pending());
  EXPECT_EQ(a.active(), "lqr");
  EXPECT_EQ(a.order(), (std::vector<std::string>{"lqr", "cascade"}));
  const Decision d = a.decide(1, false);
  EXPECT_TRUE(d.events.empty());
  EXPECT_EQ(d.from, "lqr");
  expect_volts(d.u_v, 3.0, 4.0);
}

TEST(ArbiterSelect, SelectOfALiveShadowNotYetHeardThisPeriodAppliesAndIsWaitedFor) {
  // lqr answered the two periods before and is waited for: in step, it will answer this one.
  Arbiter a(config({"cascade", "lqr"}));
  for (std::uint64_t k = 0; k <= 1; ++k) {
    a.begin_period(k);
    both_answer(a, k);
    a.decide(k, false);
  }
  a.begin_period(2);
  a.offer("cascade", 2, volts(1.0, 2.0));
  EXPECT_EQ(a.select({"lqr", "cascade"}, 8).kind, EventKind::kSelectApplied);
  EXPECT_FALSE(a.ready_active(2));
  EXPECT_FALSE(a.ready(2)) << "the plant waits for the new one in charge";
  a.offer("lqr", 2, volts(3.0, 4.0));
  EXPECT_TRUE(a.ready(2));
  const Decision d = a.decide(2, false);
  EXPECT_TRUE(d.events.empty());
  EXPECT_EQ(d.from, "lqr");
}

TEST(ArbiterSelect, SelectOfAControllerOnItsFirstAnswerWaitsForItsSecond) {
  // A controller tracks the applied input from its second step on: on its first answer it
  // would bump the rig, so the select waits one period more.
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  a.offer("cascade", 0, volts(1.0, 2.0));
  a.decide(0, false);
  a.begin_period(1);
  a.offer("cascade", 1, volts(1.0, 2.0));
  a.offer("lqr", 1, volts(3.0, 4.0));  // lqr's first answer (it just joined)
  EXPECT_EQ(a.select({"lqr"}, 5).kind, EventKind::kSelectDeferred);
  EXPECT_EQ(a.decide(1, false).from, "cascade");
  a.begin_period(2);
  both_answer(a, 2);
  const Decision d = a.decide(2, false);
  ASSERT_EQ(events_of(d, EventKind::kSelectApplied).size(), 1u);
  EXPECT_EQ(d.from, "lqr");
}

TEST(ArbiterSelect, SelectOfTheControllerInChargeAppliesAtOnce) {
  Arbiter a(config({"cascade", "lqr"}));
  const LoopEvent e = a.select({"cascade"}, 3);
  EXPECT_EQ(e.kind, EventKind::kSelectApplied);
  EXPECT_EQ(a.order(), std::vector<std::string>{"cascade"});
}

TEST(ArbiterSelect, SelectOfAControllerThatNeverAnsweredIsDeferredUntilItAnswers) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  a.offer("cascade", 0, volts(1.0, 2.0));
  a.decide(0, false);

  a.begin_period(1);
  const LoopEvent e = a.select({"lqr", "cascade"}, 9);
  EXPECT_EQ(e.kind, EventKind::kSelectDeferred);
  EXPECT_EQ(e.reason, EventReason::kNotInStep);
  EXPECT_EQ(e.request_id, 9u);
  EXPECT_EQ(e.controller, "lqr");
  EXPECT_TRUE(a.select_pending());
  EXPECT_EQ(a.active(), "cascade");

  // Periods 1 and 2: lqr still silent, past the deadline; the motors stay with cascade.
  for (std::uint64_t k = 1; k <= 2; ++k) {
    a.begin_period(k);
    a.offer("cascade", k, volts(1.0, 2.0));
    const Decision d = a.decide(k, true);
    EXPECT_EQ(d.from, "cascade") << "k=" << k;
    EXPECT_TRUE(events_of(d, EventKind::kSelectApplied).empty()) << "k=" << k;
    EXPECT_FALSE(has_failover_of(d, "lqr")) << "k=" << k;
    EXPECT_FALSE(has_failover_of(d, "cascade")) << "k=" << k;
    EXPECT_TRUE(a.select_pending());
  }

  // Period 3: lqr's first answer; still deferred (it tracks the input from its second step).
  a.begin_period(3);
  both_answer(a, 3);
  EXPECT_EQ(a.decide(3, false).from, "cascade");
  EXPECT_TRUE(a.select_pending());
  // Period 4: its second; the select takes effect in this decision, and only now.
  a.begin_period(4);
  both_answer(a, 4);
  const Decision d = a.decide(4, false);
  const auto applied = events_of(d, EventKind::kSelectApplied);
  ASSERT_EQ(applied.size(), 1u);
  EXPECT_EQ(applied[0].request_id, 9u);
  EXPECT_EQ(applied[0].controller, "lqr");
  EXPECT_EQ(applied[0].k, 4u);
  EXPECT_TRUE(events_of(d, EventKind::kFailover).empty());
  EXPECT_EQ(d.from, "lqr");
  expect_volts(d.u_v, 3.0, 4.0);
  EXPECT_FALSE(a.select_pending());
  EXPECT_EQ(a.order(), (std::vector<std::string>{"lqr", "cascade"}));
  EXPECT_EQ(a.failovers(), 0u);
}

TEST(ArbiterSelect, SelectOfAControllerBehindIsDeferredAndNeverHandsTheMotorsIntoAMiss) {
  Arbiter a(config({"cascade", "lqr"}));
  a.begin_period(0);
  both_answer(a, 0);
  a.decide(0, false);
  // lqr goes silent from period 1 on: stopped answering at 1, behind from then on.
  for (std::uint64_t k = 1; k <= 4; ++k) {
    a.begin_period(k);
    a.offer("cascade", k, volts(1.0, 2.0));
    a.decide(k, true);
  }
  a.begin_period(5);
  const LoopEvent e = a.select({"lqr"}, 21);
  EXPECT_EQ(e.kind, EventKind::kSelectDeferred);
  EXPECT_EQ(e.reason, EventReason::kNotInStep);
  EXPECT_EQ(e.newest_k, 0u);
  EXPECT_EQ(a.active(), "cascade");

  a.offer("cascade", 5, volts(1.0, 2.0));
  const Decision d5 = a.decide(5, true);
  EXPECT_EQ(d5.from, "cascade");
  EXPECT_FALSE(has_failover_of(d5, "lqr"));

  a.begin_period(6);
  both_answer(a, 6);
  EXPECT_EQ(a.decide(6, false).from, "cascade") << "lqr's first answer since it fell behind";
  a.begin_period(7);
  both_answer(a, 7);
  const Decision d6 = a.decide(7, false);
  ASSERT_EQ(events_of(d6, EventKind::kSelectApplied).size(), 1u);
  EXPECT_EQ(events_of(d6, EventKind::kSelectApplied)[0].request_id, 21u);
  EXPECT_FALSE(has_failover_of(d6, "lqr"));
  EXPECT_EQ(d6.from, "lqr");
  expect_volts(d6.u_v, 3.0, 4.0);
  EXPECT_EQ(a.deadline_misses("lqr"), 0u);
}

TEST(ArbiterSelect, DeferredSelectIsRefusedAfterThePatience) {
  ArbiterConfig c = config({"cascade", "lqr"});
  c.select_patience_periods = 3;
  Arbiter a(c);
  a.begin_period(0);
  a.offer("cascade", 0, volts(1.0, 2.0));
  a.decide(0, false);
  a.begin_period(1);
  ASSERT_EQ(a.select({"lqr", "cascade"}, 5).kind, EventKind::kSelectDeferred);
  for (std::uint64_t k = 1; k <= 3; ++k) {
    a.begin_period(k);
    a.offer("cascade", k, volts(1.0, 2.0));
    const Decision d = a.decide(k, true);
    EXPECT_TRUE(events_of(d, EventKind::kSelectRefused).empty()) << "k=" << k;
    EXPECT_TRUE(a.select_pending()) << "k=" << k;
  }
  a.begin_period(4);
  a.offer("cascade", 4, volts(1.0, 2.0));
  const Decision d = a.decide(4, true);
  const auto refused = events_of(d, EventKind::kSelectRefused);
  ASSERT_EQ(refused.size(), 1u);
  EXPECT_EQ(refused[0].reason, EventReason::kNotInStep);
  EXPECT_EQ(refused[0].request_id, 5u);
  EXPECT_EQ(refused[0].controller, "lqr");
  EXPECT_EQ(refused[0].k, 4u);
  EXPECT_FALSE(a.select_pending());
  EXPECT_EQ(d.from, "cascade");
  EXPECT_EQ(a.order(), (std::vector<std::string>{"cascade", "lqr"}));

  // A late answer no longer applies the refused select.
  a.begin_period(5);
  both_answer(a, 5);
  const Decision late = a.decide(5, false);
  EXPECT_TRUE(events_of(late, EventKind::kSelectApplied).empty());
  EXPECT_EQ(late.from, "cascade");
}

TEST(ArbiterSelect, DeferredSelectInRealTimeAppliesOnceTheCommandIsFresh) {
  Arbiter a(config({"cascade", "lqr"}, 1));
  a.begin_period(0);
  a.offer("cascade", 0, volts(1.0, 2.0));
  rt(a, 0);
  a.begin_period(1);
  ASSERT_EQ(a.select({"lqr"}, 4).kind, EventKind::kSelectDeferred);
  a.offer("cascade", 1, volts(1.0, 2.0));
  const Decision d1 = rt(a, 1);
  EXPECT_EQ(d1.from, "cascade");
  EXPECT_TRUE(d1.events.empty());
  a.begin_period(2);
  a.offer("cascade", 2, volts(1.0, 2.0));
  a.offer("lqr", 2, volts(3.0, 4.0));
  EXPECT_EQ(rt(a, 2).from, "cascade") << "lqr's first answer";
  a.begin_period(3);
  a.offer("cascade", 3, volts(1.0, 2.0));
  a.offer("lqr", 3, volts(3.0, 4.0));
  const Decision d2 = rt(a, 3);
  ASSERT_EQ(events_of(d2, EventKind::kSelectApplied).size(), 1u);
  EXPECT_EQ(events_of(d2, EventKind::kSelectApplied)[0].request_id, 4u);
  EXPECT_EQ(d2.from, "lqr");
  expect_volts(d2.u_v, 3.0, 4.0);
}

// ---------------------------------------------------------------------------------------
// Construction.

TEST(ArbiterConstruction, RejectsNoController) {
  EXPECT_THROW(Arbiter(ArbiterConfig{}), std::invalid_argument);
}

TEST(ArbiterConstruction, RejectsMoreThanEightControllers) {
  std::vector<std::string> ids;
  for (int i = 0; i < 9; ++i) ids.push_back("c" + std::to_string(i));
  EXPECT_THROW(Arbiter(config(ids)), std::invalid_argument);
  ids.pop_back();
  EXPECT_NO_THROW(Arbiter(config(ids)));
}

TEST(ArbiterConstruction, RejectsAnEmptyId) {
  EXPECT_THROW(Arbiter(config({"cascade", ""})), std::invalid_argument);
}

TEST(ArbiterConstruction, RejectsARepeatedId) {
  ArbiterConfig c;
  c.known = {"cascade", "lqr", "cascade"};
  c.order = {"cascade"};
  EXPECT_THROW(Arbiter{c}, std::invalid_argument);
}

TEST(ArbiterConstruction, RejectsABadOrder) {
  ArbiterConfig c;
  c.known = {"cascade", "lqr"};
  c.order = {};
  EXPECT_THROW(Arbiter{c}, std::invalid_argument);
  c.order = {"cascade", "mpc"};
  EXPECT_THROW(Arbiter{c}, std::invalid_argument);
  c.order = {"lqr", "lqr"};
  EXPECT_THROW(Arbiter{c}, std::invalid_argument);
  c.order = {"lqr"};  // a subset of the known ones is a good order
  EXPECT_NO_THROW(Arbiter{c});
}

// ---------------------------------------------------------------------------------------
// Determinism: the same calls give the same decisions.

std::vector<Decision> scripted_run() {
  ArbiterConfig c;
  c.known = {"cascade", "lqr", "mpc"};
  c.order = {"cascade", "lqr", "mpc"};
  c.select_patience_periods = 4;
  Arbiter a(c);
  std::vector<Decision> out;
  for (std::uint64_t k = 0; k < 40; ++k) {
    a.begin_period(k);
    const double t = static_cast<double>(k);
    if (k != 12) a.offer("cascade", k, volts(std::sin(t) * 30.0, std::cos(t)));
    if (k == 7) a.offer("cascade", k + 3, volts(1.0, 1.0));  // future
    if (k < 20 || k > 25) a.offer("lqr", k, volts(0.1 * t, -0.2 * t));
    if (k % 3 != 0) a.offer("mpc", k, volts(2.0, std::numeric_limits<double>::quiet_NaN()));
    a.offer("nobody", k, volts(1.0, 1.0));
    if (k == 15) a.select({"mpc", "lqr"}, 1);
    if (k == 22) a.select({"lqr", "cascade"}, 2);
    if (k == 30) a.select({"cascade", "lqr", "mpc"}, 3);
    out.push_back(a.decide(k, true));
  }
  return out;
}

TEST(ArbiterDeterminism, SameCallsGiveTheSameDecisions) {
  const std::vector<Decision> first = scripted_run();
  const std::vector<Decision> second = scripted_run();
  ASSERT_EQ(first.size(), second.size());
  std::size_t events = 0;
  for (std::size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].from, second[i].from) << "k=" << i;
    EXPECT_EQ(first[i].saturated, second[i].saturated) << "k=" << i;
    EXPECT_EQ(first[i].u_v, second[i].u_v) << "k=" << i;  // bit for bit
    EXPECT_EQ(first[i].events, second[i].events) << "k=" << i;
    events += first[i].events.size();
  }
  // The script exercises the arbiter: saturation, failovers, selects.
  EXPECT_GT(events, 3u);
  bool saturated = false;
  for (const auto& d : first) saturated = saturated || d.saturated;
  EXPECT_TRUE(saturated);
}

}  // namespace
}  // namespace aero::loop

// ---------------------------------------------------------------------------------------
// Hand-over: the controller in charge hands the motors to another with its command (the
// self-tuning controller's promotion), through the select path.
namespace aero::loop {
namespace {

std::vector<std::string> three() { return {"st-a", "st-b", "cascade"}; }

void all_answer(Arbiter& a, std::uint64_t k, const std::string& a_hands_to = {}) {
  ASSERT_EQ(a.offer("st-a", k, volts(1.0, 1.0), a_hands_to), Offer::kAccepted);
  ASSERT_EQ(a.offer("st-b", k, volts(2.0, 2.0)), Offer::kAccepted);
  ASSERT_EQ(a.offer("cascade", k, volts(3.0, 3.0)), Offer::kAccepted);
}

TEST(ArbiterHandOver, TheOneInChargeHandsOverFromTheNextPeriod) {
  Arbiter a(config(three()));
  for (std::uint64_t k = 0; k < 3; ++k) {
    a.begin_period(k);
    all_answer(a, k);
    a.decide(k, false);
  }
  a.begin_period(3);
  all_answer(a, 3, "st-b");
  const Decision d = a.decide(3, false);
  expect_volts(d.u_v, 1.0, 1.0);  // period 3 is still st-a's
  EXPECT_EQ(d.from, "st-a");
  const auto applied = events_of(d, EventKind::kSelectApplied);
  ASSERT_EQ(applied.size(), 1u);
  EXPECT_EQ(applied[0].reason, EventReason::kHandOver);
  EXPECT_EQ(applied[0].controller, "st-b");
  EXPECT_EQ(applied[0].next, "st-a");
  EXPECT_EQ(applied[0].k, 3u);
  EXPECT_EQ(a.order(), (std::vector<std::string>{"st-b", "st-a", "cascade"}));
  a.begin_period(4);
  all_answer(a, 4);
  expect_volts(a.decide(4, false).u_v, 2.0, 2.0);
  EXPECT_EQ(describe(applied[0]), "k=3: st-a handed the motors to st-b: in charge st-b");
}

TEST(ArbiterHandOver, AShadowCannotHandOverWhatItDoesNotHold) {
  Arbiter a(config(three()));
  for (std::uint64_t k = 0; k < 4; ++k) {
    a.begin_period(k);
    ASSERT_EQ(a.offer("st-a", k, volts(1.0, 1.0)), Offer::kAccepted);
    ASSERT_EQ(a.offer("st-b", k, volts(2.0, 2.0), "st-b"), Offer::kAccepted);
    ASSERT_EQ(a.offer("cascade", k, volts(3.0, 3.0), "cascade"), Offer::kAccepted);
    const Decision d = a.decide(k, false);
    EXPECT_TRUE(d.events.empty());
    EXPECT_EQ(d.from, "st-a");
  }
}

TEST(ArbiterHandOver, IsRefusedTowardsAControllerNotInStepOrUnknown) {
  Arbiter a(config(three()));
  for (std::uint64_t k = 0; k < 3; ++k) {
    a.begin_period(k);
    ASSERT_EQ(a.offer("st-a", k, volts(1.0, 1.0)), Offer::kAccepted);
    if (k != 2) {
      ASSERT_EQ(a.offer("st-b", k, volts(2.0, 2.0)), Offer::kAccepted);
    }
    a.decide(k, true);
  }
  // st-b missed period 2: on its first answer again it is not warm, so not in step.
  a.begin_period(3);
  ASSERT_EQ(a.offer("st-a", 3, volts(1.0, 1.0), "st-b"), Offer::kAccepted);
  ASSERT_EQ(a.offer("st-b", 3, volts(2.0, 2.0)), Offer::kAccepted);
  Decision d = a.decide(3, true);
  auto refused = events_of(d, EventKind::kSelectRefused);
  ASSERT_EQ(refused.size(), 1u);
  EXPECT_EQ(refused[0].reason, EventReason::kNotInStep);
  EXPECT_EQ(a.active(), "st-a");
  a.begin_period(4);
  ASSERT_EQ(a.offer("st-a", 4, volts(1.0, 1.0), "nobody"), Offer::kAccepted);
  d = a.decide(4, true);
  refused = events_of(d, EventKind::kSelectRefused);
  ASSERT_EQ(refused.size(), 1u);
  EXPECT_EQ(refused[0].reason, EventReason::kUnknownController);
  EXPECT_EQ(a.active(), "st-a");
}

// Real time: a command held over several periods hands over once.
TEST(ArbiterHandOver, RealTimeActsOnceOnAHeldCommand) {
  Arbiter a(config(three(), 3));
  for (std::uint64_t k = 0; k < 3; ++k) {
    a.begin_period(k);
    all_answer(a, k);
    rt(a, k);
  }
  a.begin_period(3);
  all_answer(a, 3, "st-b");
  EXPECT_EQ(events_of(rt(a, 3), EventKind::kSelectApplied).size(), 1u);
  a.begin_period(4);  // nobody answers 4: st-b's command of 3 holds, nothing is handed again
  const Decision d = rt(a, 4);
  EXPECT_TRUE(events_of(d, EventKind::kSelectApplied).empty());
  EXPECT_EQ(d.from, "st-b");
}

}  // namespace
}  // namespace aero::loop
