#pragma once
// Follows aero/status so that a process ends with the run: when the plant reports the run
// finished or failed, every other process finishes its work and exits by itself.
#include <string>

#include "aero/msg/aeroPubSubTypes.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"

namespace aero::service {

enum PlantMode : std::uint8_t { kStarting = 0, kRunning = 1, kSafe = 2, kFinished = 3, kFailed = 4 };

class RunWatch {
 public:
  explicit RunWatch(dds::Participant& p)
      : status_(p, dds::kStatusTopic, dds::state_reader_qos(16)) {}

  // Takes new status samples; true once the plant said the run is over.
  bool over() {
    status_.take_all([&](const msg::Status& s, const auto&) {
      last_ = s;
      if (s.mode() == kFinished || s.mode() == kFailed) over_ = true;
    });
    return over_;
  }
  const msg::Status& last() const { return last_; }
  eprosima::fastdds::dds::Condition& condition() { return status_.condition(); }

 private:
  dds::Reader<msg::Status, msg::StatusPubSubType> status_;
  msg::Status last_;
  bool over_ = false;
};

}  // namespace aero::service
