#include "aero/loop/loop_event.h"

namespace aero::loop {

const char* to_string(EventKind kind) {
  switch (kind) {
    case EventKind::kHeartbeat:
      return "running";
    case EventKind::kStarted:
      return "started";
    case EventKind::kFinished:
      return "finished";
    case EventKind::kStopped:
      return "stopped";
    case EventKind::kFailover:
      return "failover";
    case EventKind::kStoppedAnswering:
      return "stopped answering";
    case EventKind::kSelectApplied:
      return "select applied";
    case EventKind::kSelectDeferred:
      return "select deferred";
    case EventKind::kSelectRefused:
      return "select refused";
    case EventKind::kCommandRejected:
      return "commands rejected";
    case EventKind::kHold:
      return "hold";
    case EventKind::kAutoReturn:
      return "auto-return";
    case EventKind::kSecondWriter:
      return "second writer";
  }
  return "?";
}

const char* to_string(EventReason reason) {
  switch (reason) {
    case EventReason::kNone:
      return "";
    case EventReason::kMissedPeriod:
      return "missed period";
    case EventReason::kMissedDeadline:
      return "missed its deadline";
    case EventReason::kNonFinite:
      return "sent a non-finite command";
    case EventReason::kOutOfRange:
      return "sent an out-of-range command";
    case EventReason::kNotInStep:
      return "is not answering the current period";
    case EventReason::kUnknownController:
      return "is not a controller of this run";
    case EventReason::kEmptyOrder:
      return "names no controller";
    case EventReason::kDuplicate:
      return "names a controller twice";
    case EventReason::kFuturePeriod:
      return "answers a period the plant has not reached";
    case EventReason::kSignal:
      return "stopped by a signal";
    case EventReason::kPeersMissing:
      return "not every process was there";
    case EventReason::kRecorderSilent:
      return "the recorder stopped recording";
    case EventReason::kNotItsId:
      return "sent by a writer bound to another controller";
    case EventReason::kHandOver:
      return "handed over by the controller in charge";
    case EventReason::kPlantLate:
      return "the plant itself ran late";
    case EventReason::kSensorsLate:
      return "the sensors reached the estimator late";
    case EventReason::kEstimatorStalled:
      return "the estimator stalled";
    case EventReason::kStateLate:
      return "the state reached every controller late";
    case EventReason::kControllersLate:
      return "every controller answered late";
    case EventReason::kHoldLimit:
      return "did not answer within the hold limit while another did";
  }
  return "?";
}

bool is_notable(EventKind kind) {
  return kind != EventKind::kHeartbeat && kind != EventKind::kStarted;
}

std::string describe(const LoopEvent& e) {
  const std::string at = "k=" + std::to_string(e.k) + ": ";
  const std::string req = e.request_id ? " (request " + std::to_string(e.request_id) + ")" : "";
  const std::string newest =
      e.newest_k ? " (newest command: period " + std::to_string(e.newest_k) + ")" : "";
  switch (e.kind) {
    case EventKind::kFailover:
      return at + "failover: " + e.controller + " " + to_string(e.reason) + newest + "; " +
             (e.next.empty() ? "no controller left, safe output 0 V" : "now in charge: " + e.next);
    case EventKind::kStoppedAnswering:
      return at + "controller " + e.controller + " stopped answering";
    case EventKind::kSelectApplied:
      if (e.reason == EventReason::kHandOver) {
        return at + e.next + " handed the motors to " + e.controller + ": in charge " +
               e.controller;
      }
      return at + "select" + req + ": in charge " + e.controller;
    case EventKind::kSelectDeferred:
      return at + "select" + req + ": deferred until " + e.controller + " is in step";
    case EventKind::kSelectRefused:
      return at + "select refused" + req + ": " +
             (e.controller.empty() ? "" : "'" + e.controller + "' ") + to_string(e.reason) + newest;
    case EventKind::kCommandRejected:
      if (e.reason == EventReason::kNotItsId) {
        return at + "commands claiming '" + e.controller + "' rejected: sent by a writer " +
               (e.next.empty() ? "bound to no controller" : "bound to '" + e.next + "'");
      }
      return at + "commands of '" + e.controller + "' rejected: " + to_string(e.reason);
    case EventKind::kStopped:
      return at + "plant stopped: " + to_string(e.reason);
    case EventKind::kHold: {
      const std::string held = "held " + e.controller + "'s last applied command for " +
                               std::to_string(e.newest_k + 1 - e.k) +
                               " periods (to k=" + std::to_string(e.newest_k) + "): ";
      const std::string cause =
          e.reason == EventReason::kNone ? "cause not known" : to_string(e.reason);
      if (e.next.empty()) {
        return at + held + "no controller of the order answered within the hold limit (" + cause +
               "): safe output 0 V";
      }
      return at + held + "a common cause, " + cause + "; nobody failed over";
    }
    case EventKind::kAutoReturn:
      return at + "auto-return: " + e.controller +
             " answered in step after the safe output: in charge" +
             (e.reason == EventReason::kNone
                  ? ""
                  : " (the stall: " + std::string(to_string(e.reason)) + ")");
    case EventKind::kSecondWriter:
      return at + "commands for '" + e.controller + "' from a second writer (" + e.next +
             ") ignored: only the first writer bound to its id is taken";
    default:
      return at + to_string(e.kind);
  }
}

}  // namespace aero::loop
