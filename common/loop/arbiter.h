#pragma once
// Who is in charge of the motors. The plant owns this decision (ARCHITECTURE.md, "Hot swap,
// shadow, failover"): an ordered list of controller ids, the first in charge. When the one in
// charge misses its step, or sends a non-finite or out-of-range command, it leaves the list
// and the next takes over; with none left the output is the safe 0 V.
//
// Pure logic, no clock: the caller says when a period's deadline has passed.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "aero/model/types.h"

namespace aero::plant {

struct Decision {
  InputVector u_v = InputVector::Zero();  // what goes to the motors
  std::string from;                       // controller id, empty for the safe output
  bool saturated = false;
  std::vector<std::string> events;        // failovers etc., in words
};

class Arbiter {
 public:
  // `known` are every controller id of the run; `order` the failover order (a subset).
  // Throws std::invalid_argument on an empty or unknown id.
  Arbiter(std::vector<std::string> known, std::vector<std::string> order, double limit_v,
          double out_of_range_v);

  // The operator's choice; unknown ids are refused with the reason.
  bool select(const std::vector<std::string>& order, std::string* why);

  bool is_known(const std::string& id) const;
  // A command of `id` for period k. Unknown ids are ignored (returns false).
  bool offer(const std::string& id, std::uint64_t k, const InputVector& u_v);
  // Lockstep: true when the controller in charge and every live shadow have answered period
  // k. Waiting for the shadows too keeps a slow shadow from falling behind the plant, so the
  // run stays deterministic with any number of them.
  bool ready(std::uint64_t k) const;
  // True when the controller in charge has answered period k.
  bool ready_active(std::uint64_t k) const { return !order_.empty() && answered(active(), k); }
  // Lockstep: the voltages for period k. With deadline_passed, a silent controller in charge
  // is failed over and silent shadows stop being waited for (until they answer again).
  Decision decide(std::uint64_t k, bool deadline_passed);
  // Real time: the newest command of the one in charge holds while it is at most
  // `max_age_periods` old; older, the controller has missed its deadline and is failed over.
  Decision decide_latest(std::uint64_t k, std::uint64_t max_age_periods);

  const std::string& active() const;
  const std::vector<std::string>& order() const { return order_; }
  std::uint32_t failovers() const { return failovers_; }
  std::uint32_t deadline_misses(const std::string& id) const;

 private:
  struct Latest {
    std::uint64_t k = 0;
    InputVector u_v = InputVector::Zero();
    bool valid = false;
  };
  bool answered(const std::string& id, std::uint64_t k) const;
  bool live(const std::string& id) const;
  void fail_active(const std::string& why, std::vector<std::string>& events);
  // Gates the in-charge controller's command; false (and a failover) when it is unusable.
  bool accept(std::uint64_t k, const InputVector& u, Decision& d);

  std::vector<std::string> known_;
  std::vector<std::string> order_;
  double limit_v_;
  double out_of_range_v_;
  std::map<std::string, Latest> latest_;
  std::map<std::string, std::uint32_t> misses_;
  std::map<std::string, bool> stale_;  // stopped answering; not waited for until it answers
  std::uint32_t failovers_ = 0;
};

}  // namespace aero::plant
