#include "aero/loop/step_pairing.h"

namespace aero::loop {

void LockstepPairing::add(const StepInput& in) {
  if (started_ && in.state.k < next_k_) return;  // done already (a repeat or a history replay)
  pending_[in.state.k] = in;
}

std::optional<StepInput> LockstepPairing::next() {
  if (pending_.empty()) return std::nullopt;
  // Joining: only the newest period here counts; what came before it is an old backlog.
  if (!started_) pending_.erase(pending_.begin(), std::prev(pending_.end()));
  auto it = pending_.begin();
  const StepInput in = it->second;
  // One writer, delivered in order: a period missing before this one never comes.
  if (started_) skipped_ += in.state.k - next_k_;
  started_ = true;
  next_k_ = in.state.k + 1;
  pending_.erase(it);
  return in;
}

void RealtimePairing::add(const StepInput& in) {
  if (!newest_ || in.state.k >= newest_->state.k) newest_ = in;
}

RealtimePairing::Action RealtimePairing::next(StepInput* input) {
  if (!newest_) return Action::kNone;
  const StepInput in = *newest_;
  newest_.reset();
  if (!started_ || in.state.k >= next_k_) {
    *input = in;
    started_ = true;
    next_k_ = in.state.k + 1;
    return Action::kCompute;
  }
  return in.state.k + 1 == next_k_ ? Action::kRepeat : Action::kNone;
}

}  // namespace aero::loop
