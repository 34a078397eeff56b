#pragma once
// A controller's side of the loop: which period to compute next, from the state stream it
// reads. Each state sample carries the input applied during the period before it, so the two
// always belong together. Pure: the DDS node feeds samples in and computes what comes out.
//
// Lockstep (LockstepPairing): every period once, in period order. A controller that joins a
// running loop (started late, or restarted) starts at the newest period it has: working
// through an old backlog first would leave it behind the plant, which does not wait for a
// shadow that is not answering the current period. A shadow that falls further behind than
// the writers' history loses periods for good: it skips them (counted), it never stalls.
//
// Real time (RealtimePairing): the newest state; never look back. The same state said again
// (the plant's start handshake) gets the same answer again.
#include <cstdint>
#include <map>
#include <optional>

#include "aero/model/types.h"

namespace aero::loop {

struct TimedState {
  std::uint64_t k = 0;
  std::int64_t t_ns = 0;
  StateVector x = StateVector::Zero();
};

// One period to compute: its state and the input applied in the period before (0 at k = 0).
struct StepInput {
  TimedState state;
  InputVector applied_v = InputVector::Zero();
};

class LockstepPairing {
 public:
  void add(const StepInput& in);
  // The next period to compute, if it is here; call until empty.
  std::optional<StepInput> next();
  bool started() const { return started_; }
  std::uint64_t next_k() const { return next_k_; }
  std::uint64_t skipped_periods() const { return skipped_; }

 private:
  std::map<std::uint64_t, StepInput> pending_;
  bool started_ = false;
  std::uint64_t next_k_ = 0;
  std::uint64_t skipped_ = 0;
};

class RealtimePairing {
 public:
  enum class Action { kNone, kCompute, kRepeat };
  void add(const StepInput& in);
  // kCompute: compute `input`; kRepeat: say the last answer again (the same period came
  // again); kNone: nothing new.
  Action next(StepInput* input);

 private:
  std::optional<StepInput> newest_;
  bool started_ = false;
  std::uint64_t next_k_ = 0;
};

}  // namespace aero::loop
