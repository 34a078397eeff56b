// The plant's intake of commands: whose a command is (its writer's own id, the id's first
// writer) before the arbiter weighs it.
#include <spdlog/spdlog.h>

#include <algorithm>

#include "aero/dds/convert.h"
#include "aero/loop/command_authority.h"
#include "aero/service/hop_clock.h"
#include "plant_node.h"

namespace aero::plant {

namespace fdds = eprosima::fastdds::dds;

// A command claiming an id its writer is not bound to: dropped before the arbiter sees it,
// counted, and said once per (claimed id, writer's id).
void PlantNode::reject_not_its_id(std::uint64_t k, const std::string& claimed,
                                  const std::optional<std::string>& bound) {
  ++not_its_id_;
  if (!not_its_id_said_.insert({claimed, bound.value_or("")}).second) return;
  loop::LoopEvent e =
      loop::LoopEvent::at(loop::EventKind::kCommandRejected, k, loop::EventReason::kNotItsId);
  e.controller = claimed;
  e.next = bound.value_or("");
  publish(e);
}

void PlantNode::take_commands(std::uint64_t k) {
  commands_.take_all([&](const msg::Command& c, const fdds::SampleInfo& info) {
    const std::string id = c.controller_id().to_string();
    const auto writer = participant_.remote_writer(dds::writer_of(info));
    const auto bound = writer ? loop::bound_controller(writer->partitions) : std::nullopt;
    if (loop::authority(bound, id) != loop::Authority::kOwn) {
      reject_not_its_id(k, id, bound);
      return;
    }
    if (!from_its_writer(k, c.k(), id, dds::writer_of(info))) return;
    const loop::HopTimes times{sensors_written_ns_, c.sensors_taken_ns(), c.state_written_ns(),
                               c.state_taken_ns(),  c.written_ns(),       service::hop_clock_ns()};
    const loop::Offer offer =
        arbiter_.offer(id, c.k(), dds::voltages(c), c.hand_over_to().to_string(), times);
    if (offer == loop::Offer::kAccepted && config_.timing.mode == dds::TimingMode::kRealtime) {
      ledger_.answered(c.k(), times);
    }
    if (offer == loop::Offer::kAccepted && c.k() == k && id == arbiter_.active() && hops_k_ != k) {
      hops_.add(times);
      hops_k_ = k;
    }
    if (offer != loop::Offer::kUnknown && offer != loop::Offer::kFuture) return;
    // Said once per writer id; every one is counted (Arbiter::unknown_commands, future_commands).
    if (std::find(rejected_.begin(), rejected_.end(), id) != rejected_.end()) return;
    rejected_.push_back(id);
    loop::LoopEvent e =
        loop::LoopEvent::at(loop::EventKind::kCommandRejected, k,
                            offer == loop::Offer::kUnknown ? loop::EventReason::kUnknownController
                                                           : loop::EventReason::kFuturePeriod);
    e.controller = id;
    e.newest_k = c.k();
    publish(e);
  });
}

// A command for a period the plant has reached, of an id of the run, from a writer bound to that
// id: taken only from the id's first writer. A second one is ignored, counted (by the recorder,
// which writes summary.json) and said once per writer.
bool PlantNode::from_its_writer(std::uint64_t k, std::uint64_t command_k, const std::string& id,
                                const loop::WriterId& writer) {
  // Unknown ids and periods the plant has not reached: the arbiter rejects and counts them.
  if (!arbiter_.is_known(id) || command_k > arbiter_.period()) return true;
  const auto verdict =
      writers_.admit(id, writer, command_k, service::hop_clock_ns(),
                     [&](const auto& w) { return participant_.writer_present(w); });
  if (verdict == loop::CommandWriters::Verdict::kNewWriter && k > 0) {
    spdlog::info("k={}: commands of '{}' now from writer {}", k, id, loop::writer_hex(writer));
  }
  if (verdict != loop::CommandWriters::Verdict::kIgnoredFirst) {
    return loop::CommandWriters::taken(verdict);
  }
  loop::LoopEvent e = loop::LoopEvent::at(loop::EventKind::kSecondWriter, k);
  e.controller = id;
  e.next = loop::writer_hex(writer);
  publish(e);
  return false;
}

}  // namespace aero::plant
