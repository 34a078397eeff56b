#pragma once
// Who is in charge of the motors. The plant owns this decision (ARCHITECTURE.md, "Hot swap,
// shadow, failover"): an ordered list of controller ids, the first in charge. When the one in
// charge misses its period, or sends a non-finite or out-of-range command, it leaves the list
// and the next takes over; with none left the output is the safe 0 V.
//
// Periods: the plant says which period it is waiting for (begin_period). A command counts
// only for that period, in lockstep, or for one at most `window_periods` older, in real time;
// a command for a later period is rejected and counted (it would otherwise become the
// "newest" and hide every real one), an older one is dropped.
//
// Selects: an operator's order takes effect at once when its first controller is in step
// (answering the current period, and the one before it: kWarmPeriods in a row); otherwise it
// is deferred until it is, and refused with the reason after `select_patience_periods`. The
// motors are never handed to a controller that would miss at once, nor to one on its first
// answer: a controller tracks the applied input from its second step on (the back-calculation
// that makes a swap bumpless), so one that just (re)joined would bump the rig.
//
// Real time (decide_realtime): the newest command of the one in charge is applied while it is
// at most window_periods old. Older, the arbiter tells a controller's failure from a common
// cause with the ledger of when each period's sensors, state and commands went where
// (common_cause.h):
//   - the one in charge failed itself when its own answer shows it took longer than its
//     deadline from taking its state, or when a later state reached another controller more
//     than its deadline ago (or, if it took charge since, more than its deadline since then)
//     and it has not answered: it is failed over, as before. The next one gets its own
//     deadline from the moment it takes charge, so one period never runs through the order.
//   - otherwise nobody can be blamed: the last applied command is held, for at most
//     hold_limit_periods. An answer ends the hold (EventKind::kHold with the cause, nobody
//     failed over). At the limit a controller of the order that answers takes the motors
//     (the one in charge failed over, kHoldLimit); none: the safe output, the order kept.
//   - on the safe output, with auto-return on and the rig inside its envelope (the caller's
//     may_return), the first controller of the order set last (at the start, by a select or a
//     hand-over) that has answered auto_return_periods periods in a row with usable commands
//     gets the motors (EventKind::kAutoReturn): bumpless, as a select, having tracked the
//     applied input all along.
//
// Pure logic, no clock: the caller says when a period's deadline has passed, and in real time
// gives the hop clock's time and the ledger.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "aero/loop/common_cause.h"
#include "aero/loop/hop_budget.h"
#include "aero/loop/loop_event.h"
#include "aero/model/rig.h"
#include "aero/model/types.h"

namespace aero::loop {

struct Decision {
  InputVector u_v = InputVector::Zero();  // what goes to the motors
  std::string from;                       // controller id, empty for the safe output
  bool saturated = false;
  bool held = false;                // real time: the last applied command, held (no fresh one)
  std::optional<StallCause> stall;  // real time: what the hold or auto-return said, in detail
  std::vector<LoopEvent> events;    // failovers, selects that took effect, ...
};

enum class Offer { kAccepted, kUnknown, kStale, kFuture };

struct ArbiterConfig {
  std::vector<std::string> known;               // every controller id of the run (at most 8)
  std::vector<std::string> order;               // the failover order at start, first in charge
  double limit_v = rig::kMotorVoltageLimit_v;   // commands are clamped to ±limit_v
  double out_of_range_v = 36.0;                 // a command past this fails its controller over
  std::uint64_t window_periods = 0;             // real time: how old a command may be
  std::uint64_t select_patience_periods = 500;  // a deferred select waits this long
  // Real time (decide_realtime), on the hop clock:
  std::int64_t deadline_ns = 0;           // a controller answers within this of taking its state
  std::uint64_t hold_limit_periods = 0;   // the last applied command is held at most this long
  std::uint64_t auto_return_periods = 0;  // 0: off; else answers in a row to get the motors back
};

class Arbiter {
 public:
  static constexpr std::size_t kMaxControllers = 8;
  static constexpr std::uint64_t kWarmPeriods = 2;

  // Throws std::invalid_argument on no controller, too many, an empty, unknown or repeated id.
  explicit Arbiter(ArbiterConfig config);

  // The plant now waits for period k (k never goes back).
  void begin_period(std::uint64_t k);
  std::uint64_t period() const { return current_k_; }

  // A command of `id` for period k. `hand_over_to`: the command also asks that this controller
  // take charge from the next period; honoured only when `id` is in charge and this command
  // is the one applied, and only towards a controller in step (else refused, never deferred).
  // `times`: the hop times the command carries (real time: the controller's own turn).
  Offer offer(const std::string& id, std::uint64_t k, const InputVector& u_v,
              const std::string& hand_over_to = {}, const HopTimes& times = {});

  // The operator's order; the answer is one of kSelectApplied, kSelectDeferred or
  // kSelectRefused (with its reason), for request `request_id`.
  LoopEvent select(const std::vector<std::string>& order, std::uint32_t request_id);

  // Lockstep: true when the controller in charge and every live shadow have answered period
  // k. Waiting for the shadows too keeps a slow shadow from falling behind the plant, so the
  // run stays deterministic with any number of them. Every controller is live from the start
  // (period 0 waits for all of them) until a deadline passes without its answer.
  bool ready(std::uint64_t k) const;
  // True when the controller in charge has answered period k.
  bool ready_active(std::uint64_t k) const { return !order_.empty() && answered(active(), k); }
  // Lockstep: the voltages for period k. With deadline_passed, a silent controller in charge
  // is failed over and silent shadows stop being waited for (until they answer again).
  Decision decide(std::uint64_t k, bool deadline_passed);
  // Real time, at the close of period k (the header): now_ns on the hop clock; `ledger` has the
  // run's times up to now; may_return: the rig is inside the auto-return envelope.
  Decision decide_realtime(std::uint64_t k, std::int64_t now_ns, const CommonCause& ledger,
                           bool may_return);

  bool is_known(const std::string& id) const;
  const std::string& active() const;
  const std::vector<std::string>& order() const { return order_; }
  bool select_pending() const { return pending_.has_value(); }
  std::uint32_t failovers() const { return failovers_; }
  std::uint32_t deadline_misses(const std::string& id) const { return count(misses_, id); }
  // Commands for a period the plant had not reached, per controller.
  std::uint32_t future_commands(const std::string& id) const { return count(future_, id); }
  std::uint64_t unknown_commands() const { return unknown_commands_; }
  // Real time: holds that ended with an answer or at the limit, the longest, auto-returns.
  std::uint32_t holds() const { return holds_; }
  std::uint64_t longest_hold_periods() const { return longest_hold_periods_; }
  std::uint32_t auto_returns() const { return auto_returns_; }

 private:
  struct Latest {
    std::uint64_t k = 0;
    InputVector u_v = InputVector::Zero();
    std::uint64_t streak = 1;         // periods answered in a row, ending at k
    std::uint64_t usable_streak = 0;  // of them, the last with finite, in-range commands
    std::string hand_over_to;         // asked with this command ("": nothing), cleared once done
    std::int64_t state_taken_ns = 0, written_ns = 0;  // its own turn (0: not carried)
  };
  struct Hold {
    std::uint64_t first_k = 0;    // the first period held
    std::uint64_t stalled_k = 0;  // the first period the one in charge did not answer in time
    std::string controller;       // whose command was applied last
    bool blamed = false;          // a controller was failed over during it: no common cause
  };
  struct PendingSelect {
    std::vector<std::string> order;
    std::uint32_t request_id = 0;
    std::uint64_t since_k = 0;
  };
  static std::uint32_t count(const std::map<std::string, std::uint32_t>& m, const std::string& id);
  std::optional<EventReason> invalid_order(const std::vector<std::string>& order,
                                           std::string* culprit) const;
  bool answered(const std::string& id, std::uint64_t k) const;
  bool live(const std::string& id) const;
  bool in_step(const std::string& id) const;
  bool warm(const std::string& id) const;
  std::uint64_t newest(const std::string& id) const;
  void resolve_pending(std::uint64_t k, bool realtime, std::vector<LoopEvent>& events);
  void fail_active(std::uint64_t k, EventReason why, std::vector<LoopEvent>& events);
  // Gates the in-charge controller's command; false (and a failover) when it is unusable.
  bool accept(std::uint64_t k, const InputVector& u, Decision& d);
  // The hand-over the applied command of the one in charge asked for, if any.
  void hand_over(Latest& applied, std::vector<LoopEvent>& events);
  void set_order(std::vector<std::string> order);
  bool usable(const InputVector& u) const;
  // Real time (arbiter_realtime.cc).
  bool fresh(const std::string& id, std::uint64_t k) const;
  bool own_miss(const std::string& id, std::uint64_t k, std::int64_t now_ns,
                const CommonCause& ledger) const;
  Decision& hold(std::uint64_t k, std::int64_t now_ns, const CommonCause& ledger, Decision& d);
  void end_hold(std::uint64_t k, const CommonCause& ledger, Decision& d);
  LoopEvent& said_hold(std::uint64_t k, const CommonCause& ledger, Decision& d);
  bool auto_return(std::uint64_t k, std::int64_t now_ns, const CommonCause& ledger, bool may_return,
                   Decision& d);

  ArbiterConfig config_;
  std::vector<std::string> order_;
  std::uint64_t current_k_ = 0;
  std::map<std::string, Latest> latest_;
  std::map<std::string, std::uint32_t> misses_, future_;
  std::map<std::string, bool> stale_;  // stopped answering; not waited for until it answers
  std::optional<PendingSelect> pending_;
  std::uint32_t failovers_ = 0;
  std::uint64_t unknown_commands_ = 0;
  // Real time.
  InputVector last_applied_v_ = InputVector::Zero();
  std::optional<Hold> hold_;
  std::int64_t charge_since_ns_ = 0;    // the one in charge took charge then (0: at the next check)
  std::vector<std::string> set_order_;  // the order last set: the safe output returns to it
  std::optional<std::uint64_t> safe_stalled_k_;  // the safe output came of a stall from here
  std::uint32_t holds_ = 0, auto_returns_ = 0;
  std::uint64_t longest_hold_periods_ = 0;
};

}  // namespace aero::loop
