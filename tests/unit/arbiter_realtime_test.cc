// The arbiter in real time (common/loop/arbiter.h, "Real time"; arbiter_realtime.cc): a miss
// every controller has at once holds the last applied command and fails over nobody; one that
// misses while the others answer is failed over from its own deadline, measured from when the
// state was there for it; the next one gets its own; the hold limit ends every hold (a
// controller that answers, else the safe output); the way back from the safe output.
//
// Each test plays the plant: periods opened on their 500 Hz tick, checked 0.8 T later, answers
// with the per-hop times a command carries.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aero/loop/arbiter.h"
#include "aero/loop/auto_return.h"
#include "aero/loop/hold_limit.h"

namespace aero::loop {
namespace {

constexpr std::int64_t kT = 2'000'000;
constexpr std::int64_t kBase = 1'000'000'000;
constexpr std::int64_t kCheckAfter = kT * 8 / 10;

std::int64_t tick(std::uint64_t k) { return kBase + static_cast<std::int64_t>(k) * kT; }
InputVector volts(double v0, double v1) { return InputVector(v0, v1); }

struct Options {
  std::uint64_t deadline_periods = 2;
  std::uint64_t hold_limit_periods = 10;
  std::uint64_t auto_return_periods = 50;
};

class Realtime : public ::testing::Test {
 protected:
  void make(std::vector<std::string> order, Options o = {}) {
    ArbiterConfig c;
    c.known = order;
    c.order = std::move(order);
    c.window_periods = o.deadline_periods - 1;
    c.deadline_ns = static_cast<std::int64_t>(o.deadline_periods) * kT;
    c.hold_limit_periods = o.hold_limit_periods;
    c.auto_return_periods = o.auto_return_periods;
    arbiter_ = std::make_unique<Arbiter>(c);
  }
  Arbiter& a() { return *arbiter_; }

  void open(std::uint64_t k) {
    a().begin_period(k);
    ledger_.opened(k, tick(k), tick(k));
  }
  // id answers period j; its sensors waited `sensors_wait` for the estimator, its own turn
  // took `turn`.
  Offer answer(const std::string& id, std::uint64_t j, InputVector u,
               std::int64_t sensors_wait = 100'000, std::int64_t turn = 5'000) {
    HopTimes t;
    t.sensors_written = tick(j);
    t.sensors_taken = t.sensors_written + sensors_wait;
    t.state_written = t.sensors_taken + 2'000;
    t.state_taken = t.state_written + 100'000;
    t.command_written = t.state_taken + turn;
    t.command_taken = t.command_written + 60'000;
    const Offer o = a().offer(id, j, u, {}, t);
    if (o == Offer::kAccepted) ledger_.answered(j, t);
    return o;
  }
  Decision close(std::uint64_t k, std::int64_t checked_late = 0, bool may_return = true) {
    const std::int64_t due = tick(k) + kCheckAfter;
    ledger_.checked(k, due, due + checked_late);
    return a().decide_realtime(k, due + checked_late, ledger_, may_return);
  }
  // Period k where `ids` answer it on time with their own voltages (1, 2, 3, ... V).
  Decision period(std::uint64_t k, const std::vector<std::string>& ids) {
    open(k);
    for (const auto& id : ids) answer(id, k, volts(volts_of(id), -volts_of(id)));
    return close(k);
  }
  double volts_of(const std::string& id) const {
    const auto& known = ids_;
    for (std::size_t i = 0; i < known.size(); ++i) {
      if (known[i] == id) return 1.0 + static_cast<double>(i);
    }
    return 9.0;
  }
  static std::vector<LoopEvent> events_of(const Decision& d, EventKind kind) {
    std::vector<LoopEvent> out;
    for (const auto& e : d.events) {
      if (e.kind == kind) out.push_back(e);
    }
    return out;
  }

  const std::vector<std::string> ids_{"cascade", "lqr", "mpc", "mrac"};
  std::unique_ptr<Arbiter> arbiter_;
  CommonCause ledger_{kT};
};

TEST_F(Realtime, FreshCommandIsAppliedAndNothingIsHeld) {
  make(ids_);
  for (std::uint64_t k = 0; k < 5; ++k) {
    const Decision d = period(k, ids_);
    EXPECT_EQ(d.from, "cascade");
    EXPECT_FALSE(d.held);
    EXPECT_EQ(d.u_v, volts(1.0, -1.0));
    EXPECT_TRUE(d.events.empty());
  }
  EXPECT_EQ(a().holds(), 0u);
}

TEST_F(Realtime, ACommandOnePeriodOldIsStillFresh) {
  make(ids_);
  period(0, ids_);
  open(1);
  const Decision d = close(1);  // nobody answered 1 yet: cascade's command of 0 holds
  EXPECT_FALSE(d.held);
  EXPECT_EQ(d.from, "cascade");
  EXPECT_EQ(d.u_v, volts(1.0, -1.0));
}

TEST_F(Realtime, EveryControllerLateAtOnceHoldsTheLastAppliedCommandAndFailsOverNobody) {
  make(ids_);
  for (std::uint64_t k = 0; k < 10; ++k) period(k, ids_);
  // The estimator stops for 8 ms: nobody answers 10..13.
  for (std::uint64_t k = 10; k < 14; ++k) {
    open(k);
    const Decision d = close(k);
    EXPECT_EQ(d.from, "cascade");
    EXPECT_EQ(d.u_v, volts(1.0, -1.0)) << "cascade's last applied command, k=" << k;
    EXPECT_EQ(d.held, k >= 11) << "k=10 still has cascade's command of 9 in its window";
    EXPECT_TRUE(d.events.empty());
  }
  // It runs again: the backlog, its sensors of 10 taken 8 ms late, then 14 on time.
  open(14);
  for (std::uint64_t j = 10; j <= 14; ++j) {
    for (const auto& id : ids_) {
      answer(id, j, volts(volts_of(id) + 0.5, 0.0), j == 14 ? 100'000 : tick(14) - tick(j));
    }
  }
  const Decision d = close(14);
  EXPECT_FALSE(d.held);
  EXPECT_EQ(d.u_v, volts(1.5, 0.0));
  const auto holds = events_of(d, EventKind::kHold);
  ASSERT_EQ(holds.size(), 1u);
  EXPECT_EQ(holds[0].k, 11u);
  EXPECT_EQ(holds[0].newest_k, 13u);
  EXPECT_EQ(holds[0].controller, "cascade");
  EXPECT_EQ(holds[0].next, "cascade");
  EXPECT_EQ(holds[0].reason, EventReason::kEstimatorStalled);
  EXPECT_EQ(a().failovers(), 0u);
  EXPECT_EQ(a().deadline_misses("cascade"), 0u);
  EXPECT_EQ(a().holds(), 1u);
  EXPECT_EQ(a().longest_hold_periods(), 3u);
  EXPECT_EQ(describe(holds[0]),
            "k=11: held cascade's last applied command for 3 periods (to k=13): a common "
            "cause, the estimator stalled; nobody failed over");
}

TEST_F(Realtime, ACheckThePlantMadeLateBlamesNobody) {
  make({"cascade", "lqr"});
  for (std::uint64_t k = 0; k < 10; ++k) period(k, {"cascade", "lqr"});
  // lqr answers 10 and 11; cascade does not; the plant checks 12 a whole 10 ms late.
  open(10);
  answer("lqr", 10, volts(2.0, -2.0));
  close(10);
  open(11);
  answer("lqr", 11, volts(2.0, -2.0));
  close(11);
  open(12);
  const Decision d = close(12, 5 * kT);
  EXPECT_TRUE(d.held) << "its own late check is no controller's miss";
  EXPECT_EQ(d.from, "cascade");
  EXPECT_EQ(a().failovers(), 0u);
  // On time again, the evidence stands: cascade had lqr's state of 10 for more than 4 ms.
  open(13);
  answer("lqr", 13, volts(2.0, -2.0));
  const Decision d13 = close(13);
  ASSERT_EQ(events_of(d13, EventKind::kFailover).size(), 1u);
  EXPECT_EQ(d13.from, "lqr");
}

TEST_F(Realtime, OneControllerLateWhileTheOthersAnswerIsFailedOverFromItsState) {
  make(ids_);
  for (std::uint64_t k = 0; k < 10; ++k) period(k, ids_);
  const std::vector<std::string> others{"lqr", "mpc", "mrac"};
  EXPECT_EQ(period(10, others).from, "cascade") << "its command of 9 is in the window";
  // 11: the state of 10 reached the others 3.4 ms ago, less than cascade's 4 ms deadline.
  const Decision d11 = period(11, others);
  EXPECT_TRUE(d11.held);
  EXPECT_EQ(d11.from, "cascade");
  // 12: 5.4 ms: cascade's own miss. lqr, fresh, takes over at once.
  const Decision d12 = period(12, others);
  const auto f = events_of(d12, EventKind::kFailover);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].controller, "cascade");
  EXPECT_EQ(f[0].reason, EventReason::kMissedDeadline);
  EXPECT_EQ(f[0].newest_k, 9u);
  EXPECT_EQ(f[0].next, "lqr");
  EXPECT_FALSE(d12.held);
  EXPECT_EQ(d12.from, "lqr");
  EXPECT_EQ(d12.u_v, volts(2.0, -2.0));
  EXPECT_TRUE(events_of(d12, EventKind::kHold).empty()) << "the hold was cascade's own miss";
  EXPECT_EQ(a().holds(), 0u);
  EXPECT_EQ(a().deadline_misses("cascade"), 1u);
  EXPECT_EQ(a().order(), (std::vector<std::string>{"lqr", "mpc", "mrac"}));
}

TEST_F(Realtime, TheNextGetsItsOwnDeadlineFromTakingCharge) {
  make({"cascade", "lqr", "mpc"});
  for (std::uint64_t k = 0; k < 10; ++k) period(k, {"cascade", "lqr", "mpc"});
  // Only mpc answers from 10 on: cascade, then lqr, each on its own deadline.
  std::vector<std::uint64_t> failed_at;
  for (std::uint64_t k = 10; k < 20; ++k) {
    const Decision d = period(k, {"mpc"});
    const auto f = events_of(d, EventKind::kFailover);
    EXPECT_LE(f.size(), 1u) << "k=" << k << ": one period never runs through the order";
    if (!f.empty()) failed_at.push_back(k);
  }
  ASSERT_EQ(failed_at.size(), 2u);
  EXPECT_EQ(failed_at[0], 12u);  // cascade: the state of 10 reached mpc more than 4 ms ago
  EXPECT_EQ(failed_at[1], 15u);  // lqr: 4 ms after it took charge at the check of 12
  EXPECT_EQ(a().active(), "mpc");
}

TEST_F(Realtime, AnAnswerWhoseOwnTurnTookLongerThanTheDeadlineFailsOverAtOnce) {
  make({"cascade", "lqr"});
  for (std::uint64_t k = 0; k < 10; ++k) period(k, {"cascade", "lqr"});
  open(10);
  answer("lqr", 10, volts(2.0, -2.0));
  close(10);
  open(11);
  answer("lqr", 11, volts(2.0, -2.0));
  answer("cascade", 9 + 1, volts(1.0, -1.0), 100'000, 5 * kT / 2);  // 5 ms in its step
  // cascade answered 10 (in the window at 11): applied, though slow.
  EXPECT_EQ(close(11).from, "cascade");
  open(12);
  answer("lqr", 12, volts(2.0, -2.0));
  const Decision d = close(12);
  ASSERT_EQ(events_of(d, EventKind::kFailover).size(), 1u);
  EXPECT_EQ(d.from, "lqr");
}

TEST_F(Realtime, NobodyAnsweringWithinTheHoldLimitGivesTheSafeOutputAndKeepsTheOrder) {
  make(ids_);
  for (std::uint64_t k = 0; k < 10; ++k) period(k, ids_);
  std::uint64_t held = 0;
  Decision safe;
  for (std::uint64_t k = 10; k < 30; ++k) {
    open(k);
    const Decision d = close(k);
    held += d.held ? 1 : 0;
    if (!events_of(d, EventKind::kHold).empty()) safe = d;
    if (k > 21) {
      EXPECT_EQ(d.from, "") << "k=" << k;
    }
  }
  EXPECT_EQ(held, 10u) << "the hold limit: 10 periods, 20 ms";
  const auto e = events_of(safe, EventKind::kHold);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].k, 11u);
  EXPECT_EQ(e[0].newest_k, 20u);
  EXPECT_EQ(e[0].next, "");
  EXPECT_EQ(e[0].reason, EventReason::kNone) << "nobody answered: not known";
  EXPECT_EQ(safe.u_v, volts(0.0, 0.0));
  EXPECT_EQ(a().failovers(), 0u) << "nobody is failed over for a common cause";
  EXPECT_EQ(a().longest_hold_periods(), 10u);
  EXPECT_EQ(describe(e[0]),
            "k=11: held cascade's last applied command for 10 periods (to k=20): no controller "
            "of the order answered within the hold limit (cause not known): safe output 0 V");
}

TEST_F(Realtime, AfterTheSafeOutputTheFirstOfTheOrderAnsweringFiftyPeriodsInARowReturns) {
  make(ids_);
  for (std::uint64_t k = 0; k < 10; ++k) period(k, ids_);
  for (std::uint64_t k = 10; k < 22; ++k) {
    open(k);
    close(k);
  }
  ASSERT_EQ(a().active(), "");
  // mpc and mrac answer from 22 on; cascade and lqr from 40 (the order's first comes first).
  std::uint64_t returned_at = 0;
  Decision back;
  for (std::uint64_t k = 22; k < 100 && !returned_at; ++k) {
    std::vector<std::string> who{"mpc", "mrac"};
    if (k >= 40) who = ids_;
    // The first answer after the stall: sensors waited 25 ms (the estimator stalled).
    open(k);
    for (const auto& id : who)
      answer(id, k, volts(volts_of(id), 0.0), k == 22 ? 25 * kT / 2 : 100'000);
    const Decision d = close(k);
    if (!events_of(d, EventKind::kAutoReturn).empty()) {
      returned_at = k;
      back = d;
    } else {
      EXPECT_EQ(d.from, "") << "k=" << k;
    }
  }
  EXPECT_EQ(returned_at, 22u + 49u) << "mpc's 50th answer in a row";
  const auto e = events_of(back, EventKind::kAutoReturn);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].controller, "mpc");
  EXPECT_EQ(e[0].reason, EventReason::kEstimatorStalled);
  EXPECT_EQ(back.from, "mpc");
  EXPECT_EQ(back.u_v, volts(3.0, 0.0));
  EXPECT_EQ(a().order(), (std::vector<std::string>{"mpc", "cascade", "lqr", "mrac"}));
  EXPECT_EQ(a().auto_returns(), 1u);
  EXPECT_EQ(describe(e[0]),
            "k=71: auto-return: mpc answered in step after the safe output: in charge (the "
            "stall: the estimator stalled)");
}

TEST_F(Realtime, WithAutoReturnOffTheSafeOutputWaitsForASelect) {
  Options o;
  o.auto_return_periods = 0;
  make({"cascade", "lqr"}, o);
  for (std::uint64_t k = 0; k < 5; ++k) period(k, {"cascade", "lqr"});
  for (std::uint64_t k = 5; k < 17; ++k) {
    open(k);
    close(k);
  }
  for (std::uint64_t k = 17; k < 200; ++k) EXPECT_EQ(period(k, {"cascade", "lqr"}).from, "");
  EXPECT_EQ(a().select({"lqr", "cascade"}, 7).kind, EventKind::kSelectApplied);
  EXPECT_EQ(period(200, {"cascade", "lqr"}).from, "lqr");
  EXPECT_EQ(a().auto_returns(), 0u);
}

TEST_F(Realtime, AutoReturnWaitsUntilTheRigIsInsideItsEnvelope) {
  make({"cascade"});
  period(0, {"cascade"});
  for (std::uint64_t k = 1; k < 13; ++k) {
    open(k);
    close(k);
  }
  ASSERT_EQ(a().active(), "");
  for (std::uint64_t k = 13; k < 100; ++k) {
    open(k);
    answer("cascade", k, volts(1.0, 0.0));
    EXPECT_EQ(close(k, 0, false).from, "") << "outside the envelope, k=" << k;
  }
  open(100);
  answer("cascade", 100, volts(1.0, 0.0));
  EXPECT_EQ(close(100, 0, true).from, "cascade");
}

TEST_F(Realtime, OnlyUsableAnswersInARowCountTowardsTheReturn) {
  make({"cascade"});
  period(0, {"cascade"});
  for (std::uint64_t k = 1; k < 13; ++k) {
    open(k);
    close(k);
  }
  std::uint64_t returned_at = 0;
  for (std::uint64_t k = 13; k < 200 && !returned_at; ++k) {
    open(k);
    // NaN until 30; then a gap at 60.
    if (k != 60) answer("cascade", k, k < 30 ? volts(std::nan(""), 0.0) : volts(1.0, 0.0));
    if (close(k).from == "cascade") returned_at = k;
  }
  EXPECT_EQ(returned_at, 61u + 49u);
}

// A deadline longer than the hold limit: cascade misses its own (the state of 10 reached mpc
// 24 ms ago) and lqr, silent too, takes charge with 24 ms of its own; the hold (from 21, when
// cascade's command left the window) ends first: mpc, which answers, takes the motors.
TEST_F(Realtime, AtTheHoldLimitAControllerThatAnswersTakesTheMotors) {
  Options o;
  o.deadline_periods = 12;
  make({"cascade", "lqr", "mpc"}, o);
  for (std::uint64_t k = 0; k < 10; ++k) period(k, {"cascade", "lqr", "mpc"});
  std::vector<LoopEvent> failovers;
  std::vector<std::uint64_t> at;
  for (std::uint64_t k = 10; k < 40; ++k) {
    const Decision d = period(k, {"mpc"});
    for (const auto& e : events_of(d, EventKind::kFailover)) {
      failovers.push_back(e);
      at.push_back(k);
    }
    if (k >= 21 && k < 31) {
      EXPECT_TRUE(d.held) << "k=" << k;
      EXPECT_EQ(d.u_v, volts(1.0, -1.0)) << "cascade's last applied command, k=" << k;
    }
  }
  ASSERT_EQ(failovers.size(), 2u);
  EXPECT_EQ(at[0], 22u);
  EXPECT_EQ(failovers[0].controller, "cascade");
  EXPECT_EQ(failovers[0].reason, EventReason::kMissedDeadline);
  EXPECT_EQ(failovers[0].next, "lqr");
  EXPECT_EQ(at[1], 31u) << "21 + the hold limit of 10 periods";
  EXPECT_EQ(failovers[1].controller, "lqr");
  EXPECT_EQ(failovers[1].reason, EventReason::kHoldLimit);
  EXPECT_EQ(failovers[1].next, "mpc");
  EXPECT_EQ(a().active(), "mpc");
}

TEST_F(Realtime, WithNoHoldTheSafeOutputOrTheFailoverComesAtOnce) {
  Options o;
  o.hold_limit_periods = 0;
  make({"cascade", "lqr"}, o);
  for (std::uint64_t k = 0; k < 5; ++k) period(k, {"cascade", "lqr"});
  open(5);
  EXPECT_FALSE(close(5).held);  // the window
  open(6);
  const Decision d = close(6);
  EXPECT_FALSE(d.held);
  EXPECT_EQ(d.from, "");
  EXPECT_EQ(a().failovers(), 0u);
}

// Property: whatever the pattern of answers, the last applied command is never held for more
// than the hold limit in a row, and never a period without a controller while one in the order
// answers in step.
TEST_F(Realtime, NoHoldEverOutlastsTheLimit) {
  make(ids_);
  std::mt19937 rng(24);
  std::uniform_int_distribution<int> pick(0, 99);
  std::uint64_t held_in_a_row = 0, most = 0;
  bool silent = false;
  for (std::uint64_t k = 0; k < 20000; ++k) {
    if (pick(rng) < 2) silent = !silent;  // stalls of every length
    open(k);
    for (const auto& id : ids_) {
      const bool late_alone = pick(rng) < 3;
      if (!silent && !late_alone) answer(id, k, volts(volts_of(id), 0.0));
    }
    const Decision d = close(k);
    held_in_a_row = d.held ? held_in_a_row + 1 : 0;
    most = std::max(most, held_in_a_row);
  }
  EXPECT_LE(most, 10u);
  EXPECT_GT(a().holds(), 0u);
}

TEST_F(Realtime, AFutureCommandNeverHidesTheRealOnes) {
  make({"cascade", "lqr"});
  open(0);
  EXPECT_EQ(answer("cascade", std::uint64_t{1} << 62, volts(20.0, 20.0)), Offer::kFuture);
  answer("cascade", 0, volts(1.0, -1.0));
  answer("lqr", 0, volts(2.0, -2.0));
  EXPECT_EQ(close(0).from, "cascade");
  for (std::uint64_t k = 1; k < 4; ++k) period(k, {"lqr"});
  // cascade's real command is three periods old: the future one did not hold it up.
  EXPECT_EQ(a().active(), "lqr");
  EXPECT_EQ(a().future_commands("cascade"), 1u);
}

TEST(HoldLimit, IsCheckedAgainstTheRigsRanges) {
  EXPECT_EQ(hold_limit_error(0.020, 0.002), "");
  EXPECT_EQ(hold_limit_error(0.0, 0.002), "") << "0: no hold";
  EXPECT_EQ(hold_limit_error(0.002, 0.002), "");
  EXPECT_NEAR(kMaxHoldLimit_s, 0.0418879, 1e-6);
  EXPECT_EQ(hold_limit_error(kMaxHoldLimit_s, 0.002), "");
  EXPECT_NE(hold_limit_error(0.050, 0.002).find("41.9 ms"), std::string::npos);
  EXPECT_NE(hold_limit_error(0.001, 0.002).find("shorter than one period (2.0 ms)"),
            std::string::npos);
  EXPECT_NE(hold_limit_error(-0.001, 0.002), "");
  EXPECT_NE(hold_limit_error(std::nan(""), 0.002), "");
  EXPECT_NE(hold_limit_error(INFINITY, 0.002), "");
}

TEST(AutoReturnEnvelope, AllowsOnlyInsideItAndNeverOnUnknownRates) {
  AutoReturn off;
  EXPECT_FALSE(off.allows(0.0, 0.0, 0.0));
  const AutoReturn sim = AutoReturn::anywhere();
  EXPECT_TRUE(sim.allows(1.0, 40.0, std::nan("")));
  AutoReturn rig = AutoReturn::anywhere();
  rig.envelope = ReturnEnvelope{0.2, 0.5};
  EXPECT_TRUE(rig.allows(0.1, -0.4, 0.3));
  EXPECT_FALSE(rig.allows(-0.3, 0.0, 0.0));
  EXPECT_FALSE(rig.allows(0.0, 0.6, 0.0));
  EXPECT_FALSE(rig.allows(0.0, 0.0, -0.6));
  EXPECT_FALSE(rig.allows(0.0, std::nan(""), 0.0)) << "no gyro: outside";
}

}  // namespace
}  // namespace aero::loop
