#include "aero/dds/topics.h"

#include <fastrtps/rtps/common/Time_t.h>

#include <cmath>

#include "aero/dds/data_sharing.h"

namespace aero::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;

eprosima::fastrtps::Duration_t duration_from_ns(double ns) {
  const auto total = static_cast<std::int64_t>(std::llround(ns));
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(total / 1000000000),
                                        static_cast<std::uint32_t>(total % 1000000000));
}

// A writer writes one instance (its own controller id, or a keyless topic); a few to spare.
constexpr int kMaxWriterInstances = 4;

template <class Qos>
void set(Qos& qos, fdds::ReliabilityQosPolicyKind reliability,
         fdds::DurabilityQosPolicyKind durability, int depth) {
  // The run topics and requests go over the transports; the loop topics take data sharing
  // where it can serve (dds/data_sharing.h, set_delivery below).
  qos.data_sharing().off();
  qos.reliability().kind = reliability;
  qos.durability().kind = durability;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = depth;
  // Fast DDS quietly uses max_samples_per_instance (default 400) as the depth when it is
  // smaller: the real-time writers kept 400 samples, not the 1024 they said.
  qos.resource_limits().max_instances = kMaxWriterInstances;
  qos.resource_limits().max_samples_per_instance = depth;
  qos.resource_limits().max_samples = depth * kMaxWriterInstances;
}

}  // namespace

fdds::DataWriterQos writer_qos(TopicKind kind, int depth, const LoopTiming& timing) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  // A reader that lost a sample asks for it on the next heartbeat (Fast DDS's default, 3 s,
  // would leave a late reader without the schedule and the recorder without its repairs).
  const double heartbeat_ns = kind == TopicKind::kLoop ? 50e6 : 100e6;
  qos.reliable_writer_qos().times.heartbeatPeriod = duration_from_ns(heartbeat_ns);
  if (kind == TopicKind::kRequest) {
    set(qos, fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, depth);
  } else if (kind == TopicKind::kRun) {
    set(qos, fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, depth);
  } else if (timing.mode == TimingMode::kLockstep) {
    set(qos, fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, depth);
  } else {
    set(qos, fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, kRealtimeRepairDepth);
    qos.deadline().period = duration_from_ns(timing.deadline_periods * timing.period_ns);
  }
  if (kind == TopicKind::kLoop) set_delivery(qos.data_sharing());
  return qos;
}

fdds::DataReaderQos reader_qos(TopicKind kind, int depth, const LoopTiming& timing,
                               ReaderRole role) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  if (kind == TopicKind::kRequest) {
    set(qos, fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, depth);
    return qos;
  }
  if (kind == TopicKind::kRun) {
    set(qos, fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, depth);
    qos.resource_limits().max_instances = kMaxPeers;
    qos.resource_limits().max_samples_per_instance = depth;
    qos.resource_limits().max_samples = depth * kMaxPeers;
    return qos;
  }
  const bool lockstep = timing.mode == TimingMode::kLockstep;
  if (role == ReaderRole::kViewer) {
    // A viewer must cost the loop nothing: no acknowledgements, no repairs, no history
    // resent. What it misses it misses.
    set(qos, fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, depth);
  } else if (lockstep && role == ReaderRole::kRecorder) {
    set(qos, fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, depth);
  } else if (lockstep) {
    // Volatile: the start barrier has matched every reader of the loop before period 0, so
    // the writers' history is of no use to it; a controller that restarts mid-run must start
    // at the period the plant is in, not work through a backlog of periods long gone (it
    // would answer them too late, and they would look answered).
    set(qos, fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, depth);
  } else if (role == ReaderRole::kRecorder) {
    set(qos, fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, depth);
  } else {
    // Controllers answer only the newest; a few samples of slack for a reader held up.
    set(qos, fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, 64);
  }
  if (!lockstep && role != ReaderRole::kViewer)
    qos.deadline().period = duration_from_ns(timing.deadline_periods * timing.period_ns);
  if (role == ReaderRole::kRecorder) {
    // The DDS receive thread keeps taking and acknowledging samples while the recorder's own
    // thread is held up (its vCPU taken away); every instance of aero/command is kept.
    qos.history().depth = kRecorderDepth;
    qos.resource_limits().max_instances = kMaxCommandInstances;
    qos.resource_limits().max_samples_per_instance = kRecorderDepth;
    qos.resource_limits().max_samples = kRecorderDepth * kMaxCommandInstances;
  } else {
    // Fast DDS rejects limits where max_samples < max_instances * max_samples_per_instance.
    const int depth_now = qos.history().depth;
    qos.resource_limits().max_instances = kMaxCommandInstances;
    qos.resource_limits().max_samples_per_instance = depth_now;
    qos.resource_limits().max_samples = depth_now * kMaxCommandInstances;
  }
  // Data sharing for the readers that do not acknowledge: the real-time loop's and the
  // viewers. A reliable reader served by data sharing acknowledges every sample it takes with
  // a message of its own back through the transport (Fast DDS 2.9: StatefulReader::
  // change_read_by_user), each walking the reader's history: lockstep gained nothing by it,
  // and the real-time recorder, its history deep, fell behind for good (docs/DESIGN.md, "Data
  // sharing on one host").
  if (qos.reliability().kind == fdds::BEST_EFFORT_RELIABILITY_QOS) set_delivery(qos.data_sharing());
  return qos;
}

}  // namespace aero::dds
