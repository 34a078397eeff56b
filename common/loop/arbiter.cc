#include "aero/loop/arbiter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "aero/loop/actuation_gate.h"

namespace aero::plant {
namespace {
const std::string kNone;
}

Arbiter::Arbiter(std::vector<std::string> known, std::vector<std::string> order, double limit_v,
                 double out_of_range_v)
    : known_(std::move(known)), limit_v_(limit_v), out_of_range_v_(out_of_range_v) {
  if (known_.empty()) throw std::invalid_argument("arbiter: no controller");
  std::string why;
  if (!select(order, &why)) throw std::invalid_argument("arbiter: " + why);
}

bool Arbiter::is_known(const std::string& id) const {
  return std::find(known_.begin(), known_.end(), id) != known_.end();
}

bool Arbiter::select(const std::vector<std::string>& order, std::string* why) {
  for (const auto& id : order) {
    if (!is_known(id)) {
      if (why) *why = "unknown controller '" + id + "'";
      return false;
    }
    if (std::count(order.begin(), order.end(), id) > 1) {
      if (why) *why = "controller '" + id + "' appears twice";
      return false;
    }
  }
  order_ = order;
  return true;
}

const std::string& Arbiter::active() const { return order_.empty() ? kNone : order_.front(); }

bool Arbiter::offer(const std::string& id, std::uint64_t k, const InputVector& u_v) {
  if (!is_known(id)) return false;
  Latest& l = latest_[id];
  if (l.valid && k < l.k) return true;  // an old sample: keep the newest
  l = {k, u_v, true};
  return true;
}

bool Arbiter::live(const std::string& id) const {
  const auto it = stale_.find(id);
  return it == stale_.end() || !it->second;
}

bool Arbiter::answered(const std::string& id, std::uint64_t k) const {
  const auto it = latest_.find(id);
  return it != latest_.end() && it->second.valid && it->second.k == k;
}

bool Arbiter::ready(std::uint64_t k) const {
  for (const auto& id : known_) {
    const bool in_charge = !order_.empty() && id == active();
    if ((in_charge || (live(id) && latest_.count(id))) && !answered(id, k)) return false;
  }
  return true;
}

std::uint32_t Arbiter::deadline_misses(const std::string& id) const {
  const auto it = misses_.find(id);
  return it == misses_.end() ? 0 : it->second;
}

void Arbiter::fail_active(const std::string& why, std::vector<std::string>& events) {
  const std::string failed = active();
  order_.erase(order_.begin());
  ++failovers_;
  events.push_back("failover: " + failed + " " + why + "; " +
                   (order_.empty() ? "no controller left, safe output 0 V"
                                   : "now in charge: " + order_.front()));
}

bool Arbiter::accept(std::uint64_t k, const InputVector& u, Decision& d) {
  if (!u.allFinite()) {
    fail_active("sent a non-finite command at period " + std::to_string(k), d.events);
    return false;
  }
  if (u.cwiseAbs().maxCoeff() > out_of_range_v_) {
    fail_active("sent an out-of-range command at period " + std::to_string(k), d.events);
    return false;
  }
  const GatedInput g = gate_command(u, limit_v_);
  d.u_v = g.u;
  d.saturated = g.saturated;
  d.from = active();
  return true;
}

Decision Arbiter::decide(std::uint64_t k, bool deadline_passed) {
  Decision d;
  for (const auto& id : known_) {
    const bool silent = !answered(id, k);
    if (silent && deadline_passed && live(id) && latest_.count(id)) {
      d.events.push_back("controller " + id + " stopped answering at period " + std::to_string(k));
    }
    stale_[id] = silent && (deadline_passed || !live(id));
  }
  while (!order_.empty()) {
    const std::string id = active();
    if (!answered(id, k)) {
      ++misses_[id];
      fail_active("missed period " + std::to_string(k), d.events);
      continue;
    }
    if (accept(k, latest_[id].u_v, d)) return d;
  }
  return d;
}

Decision Arbiter::decide_latest(std::uint64_t k, std::uint64_t max_age_periods) {
  Decision d;
  while (!order_.empty()) {
    const std::string id = active();
    const auto it = latest_.find(id);
    const bool fresh =
        it != latest_.end() && it->second.valid && it->second.k + max_age_periods >= k;
    if (!fresh) {
      ++misses_[id];
      fail_active("missed its deadline at period " + std::to_string(k) +
                      (it == latest_.end()
                           ? std::string(" (no command yet)")
                           : " (newest command: period " + std::to_string(it->second.k) + ")"),
                  d.events);
      continue;
    }
    if (accept(k, it->second.u_v, d)) return d;
  }
  return d;
}

}  // namespace aero::plant
