// The arbiter's real-time decision (arbiter.h, "Real time"): a controller's own miss against a
// common cause, the hold and its limit, the way back from the safe output.
#include <algorithm>

#include "aero/loop/arbiter.h"

namespace aero::loop {

bool Arbiter::fresh(const std::string& id, std::uint64_t k) const {
  const auto it = latest_.find(id);
  return it != latest_.end() && it->second.k + config_.window_periods >= k;
}

// The one in charge failed by itself: its own answer shows a turn (state taken to command
// written) longer than its deadline, or the state of a period it has not answered reached
// another controller more than its deadline ago, and more than its deadline after it took
// charge. Never on a check the plant itself made late: the commands may be in its own queue.
bool Arbiter::own_miss(const std::string& id, std::uint64_t k, std::int64_t now_ns,
                       const CommonCause& ledger) const {
  if (ledger.plant_late(k)) return false;
  std::uint64_t from = 0;
  const auto it = latest_.find(id);
  if (it != latest_.end()) {
    const Latest& l = it->second;
    if (l.state_taken_ns > 0 && l.written_ns - l.state_taken_ns > config_.deadline_ns) return true;
    from = l.k + 1;
  }
  const auto seen = ledger.first_state_seen(from, k);
  return seen && now_ns - std::max(seen->taken_ns, charge_since_ns_) > config_.deadline_ns;
}

Decision Arbiter::decide_realtime(std::uint64_t k, std::int64_t now_ns, const CommonCause& ledger,
                                  bool may_return) {
  Decision d;
  resolve_pending(k, true, d.events);
  if (order_.empty() && !auto_return(k, now_ns, ledger, may_return, d)) return d;
  while (!order_.empty()) {
    if (charge_since_ns_ == 0) charge_since_ns_ = now_ns;
    const std::string id = active();
    if (fresh(id, k)) {
      Latest& l = latest_[id];
      if (!accept(k, l.u_v, d)) continue;  // failed over for its command: the next is judged
      end_hold(k, ledger, d);
      hand_over(l, d.events);
      return d;
    }
    if (!own_miss(id, k, now_ns, ledger)) return hold(k, now_ns, ledger, d);
    ++misses_[id];
    if (hold_) hold_->blamed = true;
    fail_active(k, EventReason::kMissedDeadline, d.events);
  }
  // Every controller of the order failed over, each for its own fault: the safe output.
  hold_.reset();
  safe_stalled_k_.reset();
  return d;
}

Decision& Arbiter::hold(std::uint64_t k, std::int64_t now_ns, const CommonCause& ledger,
                        Decision& d) {
  if (!hold_) {
    const auto it = latest_.find(active());
    hold_ = Hold{k, it == latest_.end() ? 0 : it->second.k + 1, active(), false};
  }
  if (k - hold_->first_k < config_.hold_limit_periods) {
    d.u_v = last_applied_v_;
    d.from = active();
    d.held = true;
    return d;
  }
  // The limit: a controller of the order that answers takes the motors from the one in charge.
  for (std::size_t i = 1; i < order_.size(); ++i) {
    const std::string next = order_[i];
    if (!fresh(next, k) || !usable(latest_[next].u_v)) continue;
    LoopEvent e;
    e.kind = EventKind::kFailover;
    e.reason = EventReason::kHoldLimit;
    e.k = k;
    e.controller = active();
    e.newest_k = newest(e.controller);
    e.next = next;
    std::vector<std::string> order{next};
    for (const auto& id : order_) {
      if (id != next && id != e.controller) order.push_back(id);
    }
    order_ = order;  // the order as set stays what the safe output returns to
    ++misses_[e.controller];
    ++failovers_;
    charge_since_ns_ = now_ns;
    d.events.push_back(e);
    hold_.reset();
    accept(k, latest_[next].u_v, d);
    return d;
  }
  // Nobody of the order answers: the safe output. Nobody is failed over either.
  said_hold(k, ledger, d);
  safe_stalled_k_ = hold_->stalled_k;
  hold_.reset();
  order_.clear();
  return d;
}

// An answer of the one in charge ends the hold: a common cause, unless a controller was failed
// over meanwhile (its own miss explained it).
void Arbiter::end_hold(std::uint64_t k, const CommonCause& ledger, Decision& d) {
  if (!hold_) return;
  if (!hold_->blamed) said_hold(k, ledger, d).next = active();
  hold_.reset();
}

// The hold that ends at k, with its cause, as an event; counted.
LoopEvent& Arbiter::said_hold(std::uint64_t k, const CommonCause& ledger, Decision& d) {
  d.stall = ledger.cause(hold_->stalled_k, k);
  LoopEvent e;
  e.kind = EventKind::kHold;
  e.reason = d.stall->reason;
  e.k = hold_->first_k;
  e.newest_k = k - 1;
  e.controller = hold_->controller;
  d.events.push_back(e);
  ++holds_;
  longest_hold_periods_ = std::max(longest_hold_periods_, k - hold_->first_k);
  return d.events.back();
}

// The safe output: the first controller of the order as last set that answers in step, with
// usable commands auto_return_periods periods in a row, gets the motors back.
bool Arbiter::auto_return(std::uint64_t k, std::int64_t now_ns, const CommonCause& ledger,
                          bool may_return, Decision& d) {
  if (config_.auto_return_periods == 0 || !may_return) return false;
  for (const auto& id : set_order_) {
    const auto it = latest_.find(id);
    if (it == latest_.end() || !fresh(id, k) ||
        it->second.usable_streak < config_.auto_return_periods) {
      continue;
    }
    LoopEvent e;
    e.kind = EventKind::kAutoReturn;
    if (safe_stalled_k_) d.stall = ledger.cause(*safe_stalled_k_, k);
    e.reason = d.stall ? d.stall->reason : EventReason::kNone;
    e.k = k;
    e.controller = id;
    e.newest_k = it->second.k;
    std::vector<std::string> order{id};
    for (const auto& other : set_order_) {
      if (other != id) order.push_back(other);
    }
    order_ = order;
    charge_since_ns_ = now_ns;
    safe_stalled_k_.reset();
    ++auto_returns_;
    d.events.push_back(e);
    return true;
  }
  return false;
}

}  // namespace aero::loop
