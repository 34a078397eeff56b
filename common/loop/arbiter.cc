#include "aero/loop/arbiter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "aero/loop/actuation_gate.h"

namespace aero::loop {
namespace {
const std::string kNone;
}

Arbiter::Arbiter(ArbiterConfig config) : config_(std::move(config)) {
  if (config_.known.empty()) throw std::invalid_argument("arbiter: no controller");
  if (config_.known.size() > kMaxControllers) {
    throw std::invalid_argument("arbiter: more than " + std::to_string(kMaxControllers) +
                                " controllers");
  }
  for (const auto& id : config_.known) {
    if (id.empty()) throw std::invalid_argument("arbiter: an empty controller id");
    if (std::count(config_.known.begin(), config_.known.end(), id) > 1) {
      throw std::invalid_argument("arbiter: controller '" + id + "' given twice");
    }
  }
  std::string culprit;
  if (const auto why = invalid_order(config_.order, &culprit)) {
    throw std::invalid_argument("arbiter: order " + std::string(to_string(*why)) +
                                (culprit.empty() ? "" : " ('" + culprit + "')"));
  }
  set_order(config_.order);
}

// Who is in charge is set (the start, a select, a hand-over, an auto-return): the safe output
// returns to this order, and in real time the new one's deadline runs from its next check.
void Arbiter::set_order(std::vector<std::string> order) {
  order_ = std::move(order);
  set_order_ = order_;
  charge_since_ns_ = 0;
}

bool Arbiter::usable(const InputVector& u) const {
  return u.allFinite() && u.cwiseAbs().maxCoeff() <= config_.out_of_range_v;
}

std::uint32_t Arbiter::count(const std::map<std::string, std::uint32_t>& m, const std::string& id) {
  const auto it = m.find(id);
  return it == m.end() ? 0 : it->second;
}

bool Arbiter::is_known(const std::string& id) const {
  return std::find(config_.known.begin(), config_.known.end(), id) != config_.known.end();
}

const std::string& Arbiter::active() const { return order_.empty() ? kNone : order_.front(); }

void Arbiter::begin_period(std::uint64_t k) { current_k_ = std::max(current_k_, k); }

Offer Arbiter::offer(const std::string& id, std::uint64_t k, const InputVector& u_v,
                     const std::string& hand_over_to, const HopTimes& times) {
  if (!is_known(id)) {
    ++unknown_commands_;
    return Offer::kUnknown;
  }
  if (k > current_k_) {
    ++future_[id];
    return Offer::kFuture;
  }
  if (k + config_.window_periods < current_k_) return Offer::kStale;
  const auto it = latest_.find(id);
  if (it != latest_.end() && k <= it->second.k) return Offer::kStale;  // a repeat, or older
  const bool next = it != latest_.end() && k == it->second.k + 1;
  const std::uint64_t streak = next ? it->second.streak + 1 : 1;
  const std::uint64_t usable_streak = usable(u_v) ? (next ? it->second.usable_streak + 1 : 1) : 0;
  latest_[id] = {
      k, u_v, streak, usable_streak, hand_over_to, times.state_taken, times.command_written};
  return Offer::kAccepted;
}

std::optional<EventReason> Arbiter::invalid_order(const std::vector<std::string>& order,
                                                  std::string* culprit) const {
  if (order.empty()) return EventReason::kEmptyOrder;
  for (const auto& id : order) {
    *culprit = id;
    if (!is_known(id)) return EventReason::kUnknownController;
    if (std::count(order.begin(), order.end(), id) > 1) return EventReason::kDuplicate;
  }
  culprit->clear();
  return std::nullopt;
}

bool Arbiter::answered(const std::string& id, std::uint64_t k) const {
  const auto it = latest_.find(id);
  return it != latest_.end() && it->second.k == k;
}

std::uint64_t Arbiter::newest(const std::string& id) const {
  const auto it = latest_.find(id);
  return it == latest_.end() ? 0 : it->second.k;
}

bool Arbiter::live(const std::string& id) const {
  const auto it = stale_.find(id);
  return it == stale_.end() || !it->second;
}

// Lockstep: answering the current period, or (the plant has not heard from it yet this
// period) the one before, and waited for: it will answer this one. Real time: its newest
// command is fresh enough to hold at this very period.
bool Arbiter::warm(const std::string& id) const {
  const auto it = latest_.find(id);
  return it != latest_.end() && it->second.streak >= kWarmPeriods;
}

bool Arbiter::in_step(const std::string& id) const {
  if (!latest_.count(id) || !live(id) || !warm(id)) return false;
  return newest(id) + std::max<std::uint64_t>(config_.window_periods, 1) >= current_k_;
}

LoopEvent Arbiter::select(const std::vector<std::string>& order, std::uint32_t request_id) {
  LoopEvent e;
  e.k = current_k_;
  e.request_id = request_id;
  if (const auto why = invalid_order(order, &e.controller)) {
    e.kind = EventKind::kSelectRefused;
    e.reason = *why;
    return e;
  }
  e.controller = order.front();
  if (order.front() == active() || in_step(order.front())) {
    set_order(order);
    pending_.reset();
    e.kind = EventKind::kSelectApplied;
    return e;
  }
  pending_ = PendingSelect{order, request_id, current_k_};
  e.kind = EventKind::kSelectDeferred;
  e.reason = EventReason::kNotInStep;
  e.newest_k = newest(order.front());
  return e;
}

void Arbiter::resolve_pending(std::uint64_t k, bool realtime, std::vector<LoopEvent>& events) {
  if (!pending_) return;
  LoopEvent e;
  e.k = k;
  e.request_id = pending_->request_id;
  e.controller = pending_->order.front();
  const bool fresh =
      warm(e.controller) &&
      (realtime ? newest(e.controller) + config_.window_periods >= k : answered(e.controller, k));
  if (fresh) {
    set_order(pending_->order);
    e.kind = EventKind::kSelectApplied;
  } else if (k >= pending_->since_k + config_.select_patience_periods) {
    e.kind = EventKind::kSelectRefused;
    e.reason = EventReason::kNotInStep;
    e.newest_k = newest(e.controller);
  } else {
    return;
  }
  pending_.reset();
  events.push_back(e);
}

void Arbiter::fail_active(std::uint64_t k, EventReason why, std::vector<LoopEvent>& events) {
  LoopEvent e;
  e.kind = EventKind::kFailover;
  e.reason = why;
  e.k = k;
  e.controller = active();
  e.newest_k = newest(e.controller);
  order_.erase(order_.begin());
  e.next = active();
  charge_since_ns_ = 0;  // the next one's own deadline runs from its first check in charge
  ++failovers_;
  events.push_back(e);
}

// The order after a hand-over: the new one in charge, the one that handed over, the rest as
// they were. Applied at once or refused: a controller that asks to hand over is in charge
// now, and a hand-over that waited would land on a rig the asker no longer predicted.
void Arbiter::hand_over(Latest& applied, std::vector<LoopEvent>& events) {
  if (applied.hand_over_to.empty()) return;
  const std::string to = std::move(applied.hand_over_to);
  applied.hand_over_to.clear();
  const std::string from = active();
  LoopEvent e;
  e.k = current_k_;
  e.controller = to;
  e.next = from;
  if (!is_known(to) || to == from) {
    e.kind = EventKind::kSelectRefused;
    e.reason = is_known(to) ? EventReason::kDuplicate : EventReason::kUnknownController;
  } else if (!in_step(to)) {
    e.kind = EventKind::kSelectRefused;
    e.reason = EventReason::kNotInStep;
    e.newest_k = newest(to);
  } else {
    std::vector<std::string> order{to, from};
    for (const auto& id : order_) {
      if (id != to && id != from) order.push_back(id);
    }
    set_order(order);  // an operator's deferred select still stands, and wins when it resolves
    e.kind = EventKind::kSelectApplied;
    e.reason = EventReason::kHandOver;
  }
  events.push_back(e);
}

bool Arbiter::accept(std::uint64_t k, const InputVector& u, Decision& d) {
  if (!u.allFinite()) {
    fail_active(k, EventReason::kNonFinite, d.events);
    return false;
  }
  if (u.cwiseAbs().maxCoeff() > config_.out_of_range_v) {
    fail_active(k, EventReason::kOutOfRange, d.events);
    return false;
  }
  const GatedInput g = gate_command(u, config_.limit_v);
  d.u_v = g.u;
  last_applied_v_ = g.u;  // real time holds it when no fresh command comes
  d.saturated = g.saturated;
  d.from = active();
  return true;
}

// Every controller is waited for from the start, heard from or not, until a deadline passes
// without its answer (then it is stale until it answers the current period again).
bool Arbiter::ready(std::uint64_t k) const {
  for (const auto& id : config_.known) {
    const bool in_charge = !order_.empty() && id == active();
    if ((in_charge || live(id)) && !answered(id, k)) return false;
  }
  return true;
}

Decision Arbiter::decide(std::uint64_t k, bool deadline_passed) {
  Decision d;
  for (const auto& id : config_.known) {
    const bool silent = !answered(id, k);
    if (silent && deadline_passed && live(id) && id != active()) {
      LoopEvent e;
      e.kind = EventKind::kStoppedAnswering;
      e.k = k;
      e.controller = id;
      e.newest_k = newest(id);
      d.events.push_back(e);
    }
    stale_[id] = silent && (deadline_passed || !live(id));
  }
  resolve_pending(k, false, d.events);
  while (!order_.empty()) {
    const std::string id = active();
    if (!answered(id, k)) {
      ++misses_[id];
      fail_active(k, EventReason::kMissedPeriod, d.events);
      continue;
    }
    if (accept(k, latest_[id].u_v, d)) {
      hand_over(latest_[id], d.events);
      return d;
    }
  }
  return d;
}

}  // namespace aero::loop
