#pragma once
// Follows aero/status so that a process ends with the run: when the plant reports the run
// finished or failed, every other process finishes its work and exits by itself. Only the
// plant's status counts: another writer saying "finished" is ignored, counted and said.
#include "aero/dds/one_writer.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/msg/aeroPubSubTypes.h"

namespace aero::service {

class RunWatch {
 public:
  explicit RunWatch(dds::Participant& p)
      : status_(p), plant_(p, "aero/status from the plant", dds::kPlantParticipant) {}

  // Takes new status samples; true once the plant said the run is over.
  bool over() {
    status_.take_all([&](const msg::Status& s, const auto& info) {
      if (!plant_.admit(info)) return;
      last_ = s;
      if (s.mode() != msg::PLANT_STARTING) started_ = true;
      if (s.mode() == msg::PLANT_FINISHED || s.mode() == msg::PLANT_FAILED) over_ = true;
    });
    return over_;
  }
  // True once period 0 has begun (the start handshake is over).
  bool started() const { return started_; }
  const msg::Status& last() const { return last_; }
  eprosima::fastdds::dds::Condition& condition() { return status_.condition(); }
  template <class Reporter>
  void watched_by(Reporter& r) {
    r.watch(status_);
  }

 private:
  dds::Reader<dds::StatusTopic> status_;
  dds::OneWriter plant_;
  msg::Status last_;
  bool over_ = false;
  bool started_ = false;
};

}  // namespace aero::service
