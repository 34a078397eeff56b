#pragma once
// Real time: a miss that every controller has at once is a common cause, not a failure of the
// controller in charge. This ledger keeps, for the last kPeriodsKept periods, when the plant
// opened each period (its sensors written against when they were due), when it checked the
// period's deadline against when that was due, and the per-hop times of the first answer to
// reach the plant (hop_budget.h: the estimator's and the controller's own stamps, carried by
// the command). From those it answers the two questions the arbiter asks:
//
//   - Did the state of a later period reach a controller, and when?  The one in charge is
//     judged from that moment (its own deadline runs from when the state was there for it,
//     not from the period's start). No answer of a later period from anyone: nobody can be
//     blamed, the plant holds the last applied command.
//   - Why did nobody answer from period s on?  cause(s, k) names the part of the loop that took
//     the longest, when it took more than T/2 (T: the period):
//       the plant's own wake-up (it opened or checked a period of s..k late, up to the first
//       answered one: after it the loop ran again), or its taking of
//       the first answer (command written to taken): plant late;
//       the first answer's sensors waiting for the estimator: for a period or more, or behind
//       periods nobody answered, the estimator was not running (the next sample was due
//       before it took this one; the controllers took only the newest of its backlog):
//       estimator stalled; for less: sensors late; the estimator's own update: estimator
//       stalled;
//       the state waiting for the controllers: state late (the first answer is the fastest:
//       every other controller took it later still);
//       the first answer's own turn (state taken to command written): controllers late;
//     not known: no answer yet and the plant on time, or no part over T/2.
//     Only the first answer of the first answered period of s..k is read: the estimator
//     answers every sensors sample in order, and a controller every state as it lands, so
//     after a stall the backlog comes in order and its first waited the longest.
//
// Pure, allocation-free after construction: times are the hop clock's (service/hop_clock.h),
// given by the caller; none of it is control math.
#include <array>
#include <cstdint>
#include <optional>

#include "aero/loop/hop_budget.h"
#include "aero/loop/loop_event.h"

namespace aero::loop {

struct StallCause {
  EventReason reason = EventReason::kNone;  // kNone: not known (yet)
  std::int64_t late_ns = 0;                 // how long the part that carried it took
  std::uint64_t k = 0;                      // the period whose times say so
  const char* part = "";                    // that part, in words ("the commands' wait ...")
};

class CommonCause {
 public:
  static constexpr std::size_t kPeriodsKept = 1024;

  // Throws std::invalid_argument on a period that is not positive.
  explicit CommonCause(std::int64_t period_ns);

  // The plant opened period k: due at due_ns, its sensors written at sensors_written_ns.
  void opened(std::uint64_t k, std::int64_t due_ns, std::int64_t sensors_written_ns);
  // The plant checked period k's answers at checked_ns; the check was due at due_ns.
  void checked(std::uint64_t k, std::int64_t due_ns, std::int64_t checked_ns);
  // A command for period k reached the plant; t.sensors_written is taken from opened().
  void answered(std::uint64_t k, const HopTimes& t);

  // The plant checked period k more than half a period late: nobody is judged on that check.
  bool plant_late(std::uint64_t k) const;
  // The first period of from..k whose state a controller is known to have taken, with the
  // earliest time one did.
  struct StateSeen {
    std::uint64_t k = 0;
    std::int64_t taken_ns = 0;
  };
  std::optional<StateSeen> first_state_seen(std::uint64_t from, std::uint64_t k) const;
  // Why nobody answered from period `stalled` on, as far as the times up to period `through`
  // tell (see the header).
  StallCause cause(std::uint64_t stalled, std::uint64_t through) const;

  std::int64_t period_ns() const { return period_ns_; }

 private:
  static constexpr std::uint64_t kNoPeriod = ~0ull;
  struct Record {
    std::uint64_t k = kNoPeriod;
    std::int64_t due_ns = 0, sensors_written_ns = 0, check_due_ns = 0, checked_ns = 0;
    std::int64_t state_taken_ns = 0;  // the earliest of every answer
    HopTimes first;                   // the first answer to reach the plant
    bool answered = false;
  };
  Record& slot(std::uint64_t k);
  const Record* find(std::uint64_t k) const;
  std::int64_t plant_lateness_ns(const Record& r) const;

  std::int64_t period_ns_;
  std::array<Record, kPeriodsKept> records_{};
};

}  // namespace aero::loop
