#pragma once
// The setpoint schedule as a reader assembles it from aero/setpoint: each index once, complete
// when every one of the `count` steps is in. The setpoint process says the schedule again now
// and then (a late reader may miss the transient-local history, eProsima/Fast-DDS#3822), so a
// reader sees each step several times and must count it once.
#include <cstdint>
#include <map>
#include <vector>

#include "aero/dds/convert.h"
#include "aero/msg/aero.h"
#include "aero/scenario/setpoint_schedule.h"

namespace aero::service {

class SetpointCollector {
 public:
  // True when this index is new (the caller records it); false for a repeat.
  bool add(const msg::Setpoint& m) {
    expected_ = m.count();
    return steps_.emplace(m.index(), dds::from_msg(m)).second;
  }
  bool complete() const { return expected_ > 0 && steps_.size() >= expected_; }
  std::size_t size() const { return steps_.size(); }
  std::uint64_t expected() const { return expected_; }
  std::vector<SetpointStep> steps() const {
    std::vector<SetpointStep> v;
    v.reserve(steps_.size());
    for (const auto& [index, step] : steps_) v.push_back(step);
    return v;
  }

 private:
  std::map<std::uint32_t, SetpointStep> steps_;  // by index
  std::uint64_t expected_ = 0;
};

}  // namespace aero::service
