#pragma once
// One observer of a running loop, for every process that follows it without being part of it:
// the recorder (every sample, to the log) and the live view (the page and the Foxglove
// server). It holds one reader per topic and the rules of who may write each stream, so both
// take the same samples by the same rules:
//   - sensors, applied and status from the plant only, state from the estimator only
//     (dds/one_writer.h: another writer's samples are ignored, counted, said once);
//   - a command only as its writer's own id (loop/command_authority.h): a writer bound to
//     controller B that says "A" is refused, and said to the caller;
//   - of the writers bound to one id, the first only (loop/command_writers.h, as the plant):
//     a second one's commands are ignored, counted, and said to the caller once. The plant's
//     word is the last: the commands ignored here are held until it speaks, and when it
//     ignores the writer taken here, the caller is told to forget that writer's (retracted)
//     and gets the held ones of the id's writer, so it loses none of the plant's stream.
// Each sample comes with its CDR bytes as they arrived (dds/raw_topic.h). The readers' QoS is
// the caller's role: the recorder's (reliable, deep) or a viewer's (best effort, volatile,
// never holding the loop up).
#include <algorithm>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "aero/dds/convert.h"
#include "aero/dds/one_writer.h"
#include "aero/dds/participant.h"
#include "aero/dds/raw_topic.h"
#include "aero/dds/topics.h"
#include "aero/loop/command_authority.h"
#include "aero/loop/command_writers.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/service/hop_clock.h"

namespace aero::service {

class LoopObserver {
 public:
  using Info = eprosima::fastdds::dds::SampleInfo;
  template <class T>
  using Handler = std::function<void(const T& sample, const std::string& cdr, const Info& info)>;
  // What the caller does with each admitted sample; an unset handler lets its samples go.
  struct Handlers {
    Handler<msg::Sensors> sensors;
    Handler<msg::State> state;
    // `id`: the controller the command is from (its writer's id, which the sample also says).
    std::function<void(const msg::Command&, const std::string& id, const std::string& cdr,
                       const Info&)>
        command;
    // A command whose writer is not bound to the id it claims: `bound` is "" when unbound.
    std::function<void(const std::string& claimed, const std::string& bound)> refused_command;
    // The first command of a second writer bound to `id` (its GUID, its participant's name).
    std::function<void(const std::string& id, const loop::WriterId& writer,
                       const std::string& participant)>
        second_writer;
    // The commands given so far as `id`'s from `writer` were not the id's: the plant ignores it.
    std::function<void(const std::string& id, const loop::WriterId& writer)> retracted;
    Handler<msg::Applied> applied;
    Handler<msg::Setpoint> setpoint;
    Handler<msg::Status> status;
  };

  template <class Topic>
  using RawReader = dds::Reader<dds::RawTopic<Topic>>;

  // Commands for periods from `binding_periods` on (a k = 2^62 from a stranger) never make
  // their writer an id's first: they pass, and the plant rejects them as from the future.
  LoopObserver(dds::Participant& p, const dds::LoopTiming& timing, dds::ReaderRole role,
               std::uint64_t binding_periods = ~0ull)
      : participant_(p),
        binding_periods_(binding_periods),
        sensors_(p, timing, role),
        state_(p, timing, role),
        command_(p, timing, role, loop::kCommandPartitionPattern),
        applied_(p, timing, role),
        setpoint_(p),
        status_(p),
        plant_status_(p, "aero/status from the plant", dds::kPlantParticipant),
        plant_sensors_(p, "aero/sensors from the plant", dds::kPlantParticipant),
        plant_applied_(p, "aero/applied from the plant", dds::kPlantParticipant),
        estimator_state_(p, "aero/state from the estimator", dds::kEstimatorParticipant) {}

  // Takes everything waiting, topic by topic in this order: sensors, state, command, applied,
  // setpoint, status (the run's end, on status, is seen after the samples before it).
  void take_all(const Handlers& h) {
    // Each period's sensors say when it opened: a controller's writer that owes an answer long
    // after gives way to a new one (loop/command_writers.h).
    sensors_.take_all([&](const dds::RawSample<msg::Sensors>& r, const Info& info) {
      if (!plant_sensors_.admit(info)) return;
      command_writers_.opened(r.sample.k(), service::hop_clock_ns());
      if (h.sensors) h.sensors(r.sample, r.cdr, info);
    });
    take(state_, estimator_state_, h.state);
    command_.take_all(
        [&](const dds::RawSample<msg::Command>& r, const Info& info) { take_command(r, info, h); });
    take(applied_, plant_applied_, h.applied);
    setpoint_.take_all([&](const dds::RawSample<msg::Setpoint>& r, const Info& info) {
      if (h.setpoint) h.setpoint(r.sample, r.cdr, info);
    });
    take(status_, plant_status_, h.status);
    give_held(h);
  }

  RawReader<dds::SensorsTopic>& sensors() { return sensors_; }
  RawReader<dds::StateTopic>& state() { return state_; }
  RawReader<dds::CommandTopic>& command() { return command_; }
  RawReader<dds::AppliedTopic>& applied() { return applied_; }
  RawReader<dds::SetpointTopic>& setpoint() { return setpoint_; }
  RawReader<dds::StatusTopic>& status() { return status_; }
  // The one-writer guards, for what they ignored (the recorder's summary).
  std::vector<const dds::OneWriter*> guards() const {
    return {&plant_status_, &plant_sensors_, &plant_applied_, &estimator_state_};
  }
  // Commands of second writers, ignored, by (id, writer).
  const loop::CommandWriters& command_writers() const { return command_writers_; }
  // The plant said it ignores `writer_hex` under `id` (its kSecondWriter event): the observer
  // follows, whatever order it heard the writers in. Returns the writer and its participant
  // ("" if not known); none if the event names no writer.
  std::optional<std::pair<loop::WriterId, std::string>> ignored_by_plant(
      const std::string& id, const std::string& writer_hex) {
    const auto w = loop::writer_of_hex(writer_hex);
    if (!w) return std::nullopt;
    if (command_writers_.ignored_by_plant(id, *w)) reversed_.emplace_back(id, *w);
    auto& held = held_[id];
    held.erase(std::remove_if(held.begin(), held.end(),
                              [&](const Held& x) { return dds::writer_of(x.info) == *w; }),
               held.end());
    const auto writer = participant_.remote_writer(*w);
    return std::make_pair(*w, writer ? writer->participant : std::string());
  }

 private:
  // Commands ignored here as a second writer's, kept for the plant's word, which it says on
  // the first command of that writer it sees: 4096 is seconds of periods at 1 kHz.
  static constexpr std::size_t kHeldPerId = 4096;
  struct Held {
    dds::RawSample<msg::Command> r;
    Info info;
  };

  void take_command(const dds::RawSample<msg::Command>& r, const Info& info, const Handlers& h) {
    const std::string id = r.sample.controller_id().to_string();
    const auto writer = participant_.remote_writer(dds::writer_of(info));
    const auto bound = writer ? loop::bound_controller(writer->partitions) : std::nullopt;
    if (loop::authority(bound, id) != loop::Authority::kOwn) {
      if (h.refused_command) h.refused_command(id, bound.value_or(""));
      return;
    }
    if (r.sample.k() < binding_periods_ && !first_writer(id, r.sample.k(), info, writer, h)) {
      if (!command_writers_.plant_ignores(id, dds::writer_of(info))) hold(id, r, info);
      return;
    }
    if (h.command) h.command(r.sample, id, r.cdr, info);
  }

  void hold(const std::string& id, const dds::RawSample<msg::Command>& r, const Info& info) {
    auto& held = held_[id];
    if (held.size() == kHeldPerId) held.pop_front();
    held.push_back(Held{r, info});
  }

  // Where the plant's word reversed this reader's: the caller forgets the writer the plant
  // ignores, and gets the commands held of the id's other writers, in the order they came.
  void give_held(const Handlers& h) {
    for (const auto& [id, writer] : std::exchange(reversed_, {})) {
      if (h.retracted) h.retracted(id, writer);
      for (const Held& x : std::exchange(held_[id], {})) take_command(x.r, x.info, h);
    }
  }

  bool first_writer(const std::string& id, std::uint64_t k, const Info& info,
                    const std::optional<dds::RemoteWriter>& writer, const Handlers& h) {
    const loop::WriterId guid = dds::writer_of(info);
    const auto verdict =
        command_writers_.admit(id, guid, k, service::hop_clock_ns(),
                               [&](const auto& w) { return participant_.writer_present(w); });
    if (verdict == loop::CommandWriters::Verdict::kIgnoredFirst && h.second_writer) {
      h.second_writer(id, guid, writer ? writer->participant : std::string("?"));
    }
    return loop::CommandWriters::taken(verdict);
  }

  template <class Reader, class T>
  static void take(Reader& reader, dds::OneWriter& guard, const Handler<T>& handler) {
    reader.take_all([&](const dds::RawSample<T>& r, const Info& info) {
      if (guard.admit(info) && handler) handler(r.sample, r.cdr, info);
    });
  }

  dds::Participant& participant_;
  std::uint64_t binding_periods_;
  loop::CommandWriters command_writers_;
  std::map<std::string, std::deque<Held>> held_;
  std::vector<std::pair<std::string, loop::WriterId>> reversed_;  // (id, writer the plant ignores)
  RawReader<dds::SensorsTopic> sensors_;
  RawReader<dds::StateTopic> state_;
  RawReader<dds::CommandTopic> command_;
  RawReader<dds::AppliedTopic> applied_;
  RawReader<dds::SetpointTopic> setpoint_;
  RawReader<dds::StatusTopic> status_;
  dds::OneWriter plant_status_, plant_sensors_, plant_applied_, estimator_state_;
};

}  // namespace aero::service
