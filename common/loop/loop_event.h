#pragma once
// What the plant decides, as typed events: the same kinds as the wire's EventKind and
// EventReason (idl/aero.idl; common/dds/convert.cc checks the values match at compile time).
// Processes exchange these fields, never words; describe() gives the words for people.
#include <cstdint>
#include <string>

namespace aero::loop {

enum class EventKind : std::uint8_t {
  kHeartbeat,
  kStarted,
  kFinished,
  kStopped,
  kFailover,
  kStoppedAnswering,
  kSelectApplied,
  kSelectDeferred,
  kSelectRefused,
  kCommandRejected,
  kHold,          // real time: the last applied command held, nobody to blame (common_cause.h)
  kAutoReturn,    // real time: after the safe output, `controller` has the motors again
  kSecondWriter,  // commands under `controller`'s id from a second writer, ignored
};

enum class EventReason : std::uint8_t {
  kNone,
  kMissedPeriod,
  kMissedDeadline,
  kNonFinite,
  kOutOfRange,
  kNotInStep,
  kUnknownController,
  kEmptyOrder,
  kDuplicate,
  kFuturePeriod,
  kSignal,
  kPeersMissing,
  kRecorderSilent,
  kNotItsId,  // a command claiming an id its writer is not bound to; `next`: the bound id
  kHandOver,  // select: `next`, in charge, handed the motors to `controller`
  // Why nobody answered in time (kHold, kAutoReturn; loop/common_cause.h):
  kPlantLate,         // the plant itself ran late (its wake-up, or taking the commands)
  kSensorsLate,       // the sensors reached the estimator late
  kEstimatorStalled,  // the estimator was not running (sensors waited a period or more)
  kStateLate,         // the state reached every controller late
  kControllersLate,   // every controller answered late (each its own turn)
  // failover: the one in charge did not answer within the hold limit while another did
  kHoldLimit,
};

struct LoopEvent {
  EventKind kind = EventKind::kHeartbeat;
  EventReason reason = EventReason::kNone;
  std::uint64_t k = 0;           // the period it happened at
  std::string controller;        // whom it is about
  std::string next;              // failover: who is in charge now ("": the safe output);
                                 // kNotItsId: the id the writer is bound to ("": none);
                                 // kHandOver: who handed the motors over;
                                 // kHold: who is in charge after it ("": the safe output);
                                 // kSecondWriter: the ignored writer (its GUID, hex)
  std::uint32_t request_id = 0;  // select: the request answered (0: scripted)
  std::uint64_t newest_k = 0;    // the newest period `controller` answered, where it matters;
                                 // kHold: the last period held (`k`: the first)

  // An event of `kind` at period k, for `reason`; the caller fills in the rest.
  static LoopEvent at(EventKind kind, std::uint64_t k, EventReason reason = EventReason::kNone) {
    LoopEvent e;
    e.kind = kind;
    e.k = k;
    e.reason = reason;
    return e;
  }

  bool operator==(const LoopEvent& o) const {
    return kind == o.kind && reason == o.reason && k == o.k && controller == o.controller &&
           next == o.next && request_id == o.request_id && newest_k == o.newest_k;
  }
};

const char* to_string(EventKind kind);
const char* to_string(EventReason reason);

// One line for people: "k=812: failover: cascade missed period 812; now in charge: lqr".
std::string describe(const LoopEvent& e);

// True for the events a run's summary lists (everything but heartbeats and the start).
bool is_notable(EventKind kind);

}  // namespace aero::loop
