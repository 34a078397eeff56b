#include "aero/loop/step_pairing.h"

namespace aero::loop {

void LockstepPairing::add_state(const TimedState& s) {
  if (started_ && s.k < next_k_) return;  // done already (a repeat or a history replay)
  states_[s.k] = s;
}

void LockstepPairing::add_applied(std::uint64_t k, const InputVector& u_v) {
  if (started_ && k + 1 < next_k_) return;
  applied_[k] = u_v;
}

void LockstepPairing::join_at_newest() {
  for (auto it = states_.rbegin(); it != states_.rend(); ++it) {
    const std::uint64_t k = it->first;
    if (k == 0 || applied_.count(k - 1)) {
      states_.erase(states_.begin(), states_.find(k));
      return;
    }
  }
}

std::optional<StepInput> LockstepPairing::next() {
  if (!started_) join_at_newest();
  while (!states_.empty()) {
    auto it = states_.begin();
    const std::uint64_t k = it->first;
    StepInput in{it->second, InputVector::Zero()};
    if (k > 0) {
      const auto a = applied_.find(k - 1);
      if (a == applied_.end()) {
        // Not started and no applied input for any state yet: keep only the newest state.
        // Started, with a later applied input here (the stream is in order): this one is
        // lost for good; skip the period.
        const bool lost = !applied_.empty() && applied_.rbegin()->first >= k;
        if ((!started_ && states_.size() > 1) || lost) {
          if (started_) {
            skipped_ += k + 1 - next_k_;  // this one and any before it that never came
            next_k_ = k + 1;
          }
          states_.erase(it);
          continue;
        }
        return std::nullopt;
      }
      in.applied_v = a->second;
    }
    // Every period between the last computed and this one is skipped, whether its applied
    // input or its state (or both, behind the writers' history) never came.
    if (started_) skipped_ += k - next_k_;
    started_ = true;
    next_k_ = k + 1;
    states_.erase(it);
    applied_.erase(applied_.begin(), applied_.lower_bound(k));
    return in;
  }
  return std::nullopt;
}

void RealtimePairing::add_state(const TimedState& s) {
  if (!newest_state_ || s.k >= newest_state_->k) newest_state_ = s;
}

void RealtimePairing::add_applied(std::uint64_t k, const InputVector& u_v) {
  if (!newest_applied_ || k >= newest_applied_->first) newest_applied_ = {k, u_v};
}

RealtimePairing::Action RealtimePairing::next(StepInput* input) {
  if (!newest_state_) return Action::kNone;
  const TimedState s = *newest_state_;
  newest_state_.reset();
  if (!started_ || s.k >= next_k_) {
    input->state = s;
    input->applied_v = newest_applied_ ? newest_applied_->second : InputVector::Zero();
    started_ = true;
    next_k_ = s.k + 1;
    return Action::kCompute;
  }
  return s.k + 1 == next_k_ ? Action::kRepeat : Action::kNone;
}

}  // namespace aero::loop
