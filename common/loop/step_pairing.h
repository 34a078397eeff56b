#pragma once
// A controller's side of the loop: which period to compute next, from the two streams it
// reads (the state of period k, and the input applied during period k-1), whatever order
// they arrive in. Pure: the DDS node feeds samples in and computes what comes out.
//
// Lockstep (LockstepPairing): period k is computed once its state and applied(k-1) are both
// here, in period order, and never twice. A controller that joins a running loop (started
// late, or restarted) starts at the newest period whose applied input it has: working through
// an old backlog first would leave it behind the plant, which does not wait for a shadow that
// is not answering the current period. A shadow that falls further behind than the writers'
// history loses applied inputs for good: it skips those periods (counted), it never stalls.
//
// Real time (RealtimePairing): the newest state with the newest applied input; never look
// back. The same state said again (the plant's start handshake) gets the same answer again.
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

// One period to compute: its state and the input applied in the period before.
struct StepInput {
  TimedState state;
  InputVector applied_v = InputVector::Zero();
};

class LockstepPairing {
 public:
  void add_state(const TimedState& s);
  void add_applied(std::uint64_t k, const InputVector& u_v);
  // The next period to compute, if both of its inputs are here; call until empty.
  std::optional<StepInput> next();
  bool started() const { return started_; }
  std::uint64_t next_k() const { return next_k_; }
  std::uint64_t skipped_periods() const { return skipped_; }

 private:
  void join_at_newest();
  std::map<std::uint64_t, TimedState> states_;
  std::map<std::uint64_t, InputVector> applied_;
  bool started_ = false;
  std::uint64_t next_k_ = 0;
  std::uint64_t skipped_ = 0;
};

class RealtimePairing {
 public:
  enum class Action { kNone, kCompute, kRepeat };
  void add_state(const TimedState& s);
  void add_applied(std::uint64_t k, const InputVector& u_v);
  // kCompute: compute `input`; kRepeat: say the last answer again (the same period came
  // again); kNone: nothing new.
  Action next(StepInput* input);

 private:
  std::optional<TimedState> newest_state_;
  std::optional<std::pair<std::uint64_t, InputVector>> newest_applied_;
  bool started_ = false;
  std::uint64_t next_k_ = 0;
};

}  // namespace aero::loop
