#pragma once
// Every topic of the loop in one place: its name, its type and its QoS, bound once per topic
// (as PX4's ORB_ID binds a uORB topic), so no endpoint pairs them by hand. Writer<SensorsTopic>
// and Reader<SensorsTopic> (dds/participant.h) take all three from here.
//
// QoS per mode (docs/DESIGN.md, "QoS per mode"):
//   lockstep, loop topics: reliable, keep last kLockstepDepth; the writers and the recorder's
//     readers are transient local, the loop's readers volatile (the start barrier matched them
//     before period 0; one that restarts starts where the plant is). The plant waits
//     for every live controller each period and stays within kRecorderWindow periods of the
//     recorder (loop/recorder_window.h), so no writer ever drops a sample a reader still needs.
//   real time, loop topics: the writers are reliable, volatile, keep last kRealtimeRepairDepth;
//     the loop's readers (estimator, controllers, plant) are best effort, so nothing in the loop
//     waits for a repair; the recorder's readers are reliable, so a sample it lost is repaired
//     while the writer still holds it: the recorder loses nothing unless it falls more than
//     kRealtimeRepairDepth periods behind.
//   run topics (setpoint, status, peers): reliable, transient local, so a late reader gets them.
//   select: reliable, volatile: a request, answered once; a plant that starts later must not
//     obey an old one.
#include <cstdint>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <tuple>

#include "aero/msg/aeroPubSubTypes.h"

namespace aero::dds {

enum class TimingMode { kLockstep, kRealtime };

struct LoopTiming {
  TimingMode mode = TimingMode::kLockstep;
  std::int64_t period_ns = 2'000'000;
  double deadline_periods = 2.0;  // real time: DEADLINE QoS of the loop topics
};

// The recorder reads deeper than anyone, and keeps every instance of the keyed command topic.
// A viewer (aero_watch) reads the loop topics best effort, volatile: it never holds up, nor
// adds repairs to, the loop it watches.
enum class ReaderRole { kLoop, kRecorder, kViewer };

constexpr int kLockstepDepth = 256;
constexpr int kRecorderWindow = 128;      // lockstep: periods the plant may run ahead of it
constexpr int kRecorderReportEvery = 32;  // the recorder says its progress this often
static_assert(kRecorderWindow + 2 * kRecorderReportEvery < kLockstepDepth,
              "a writer's history must hold everything the recorder may not have yet");
constexpr int kRealtimeRepairDepth = 1024;  // real time: what a writer keeps for repairs
constexpr int kRecorderDepth = 4096;
constexpr int kMaxCommandInstances = 32;  // 8 controllers, and room to see rogue ids
constexpr int kMaxPeers = 32;

enum class TopicKind { kLoop, kRun, kRequest };

// A type whose every member has a fixed size (numbers, enums, fixed_string<N>, bounded
// sequences), told so. fastddsgen 2.3 counts an enum member as unbounded, so State and Applied
// say is_bounded() == false though their size is fixed, and Fast DDS would never deliver them
// by data sharing (dds/data_sharing.h). tests/unit/bounded_types_test.cc checks that the
// largest sample of each fits the size the type announces.
template <class PubSubType>
struct BoundedType : PubSubType {
  bool is_bounded() const override { return true; }
};

#define AERO_TOPIC(Trait, MsgType, PubSubType, topic_name, topic_kind, history_depth) \
  struct Trait {                                                                      \
    using Type = msg::MsgType;                                                        \
    using PubSub = PubSubType;                                                        \
    static constexpr const char* kName = topic_name;                                  \
    static constexpr TopicKind kKind = TopicKind::topic_kind;                         \
    static constexpr int kDepth = history_depth;                                      \
  }

AERO_TOPIC(SensorsTopic, Sensors, msg::SensorsPubSubType, "aero/sensors", kLoop, kLockstepDepth);
AERO_TOPIC(StateTopic, State, BoundedType<msg::StatePubSubType>, "aero/state", kLoop,
           kLockstepDepth);
// Keyed by controller_id: Fast DDS 2.9 delivers no keyed type by data sharing (docs/DESIGN.md,
// "Data sharing on one host"), so commands go over the shared-memory transport.
AERO_TOPIC(CommandTopic, Command, msg::CommandPubSubType, "aero/command", kLoop, kLockstepDepth);
AERO_TOPIC(AppliedTopic, Applied, BoundedType<msg::AppliedPubSubType>, "aero/applied", kLoop,
           kLockstepDepth);
AERO_TOPIC(SetpointTopic, Setpoint, msg::SetpointPubSubType, "aero/setpoint", kRun,
           1024);  // steps of a schedule
AERO_TOPIC(StatusTopic, Status, msg::StatusPubSubType, "aero/status", kRun,
           256);  // events and heartbeats
AERO_TOPIC(PeersTopic, PeerReport, msg::PeerReportPubSubType, "aero/peers", kRun,
           1);  // per process
AERO_TOPIC(SelectTopic, Select, msg::SelectPubSubType, "aero/select", kRequest, 8);
#undef AERO_TOPIC

// Every topic of the system, for a tool that takes one by name (aero_topic).
using AllTopics = std::tuple<SensorsTopic, StateTopic, CommandTopic, AppliedTopic, SetpointTopic,
                             StatusTopic, PeersTopic, SelectTopic>;
// f(Topic{}) for each topic in turn until one returns true; whether one did.
template <class F>
bool any_topic(F&& f) {
  return std::apply([&](auto... topic) { return (f(topic) || ...); }, AllTopics{});
}

eprosima::fastdds::dds::DataWriterQos writer_qos(TopicKind kind, int depth,
                                                 const LoopTiming& timing);
eprosima::fastdds::dds::DataReaderQos reader_qos(TopicKind kind, int depth,
                                                 const LoopTiming& timing, ReaderRole role);

template <class Topic>
eprosima::fastdds::dds::DataWriterQos writer_qos(const LoopTiming& timing = {}) {
  return writer_qos(Topic::kKind, Topic::kDepth, timing);
}
template <class Topic>
eprosima::fastdds::dds::DataReaderQos reader_qos(const LoopTiming& timing = {},
                                                 ReaderRole role = ReaderRole::kLoop) {
  return reader_qos(Topic::kKind, Topic::kDepth, timing, role);
}

}  // namespace aero::dds
