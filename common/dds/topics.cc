#include "aero/dds/topics.h"

#include <fastrtps/rtps/common/Time_t.h>

#include <cmath>

namespace aero::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;

constexpr int kLockstepDepth = 256;

eprosima::fastrtps::Duration_t duration_from_ns(double ns) {
  const auto total = static_cast<std::int64_t>(std::llround(ns));
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(total / 1000000000),
                                        static_cast<std::uint32_t>(total % 1000000000));
}

template <class Qos>
void configure_loop(Qos& qos, TimingMode mode, std::int64_t period_ns, double deadline_periods) {
  // Data sharing notifies readers through a lock in their shared segment: a reader that is
  // stopped (SIGSTOP, a debugger) could stall the plant's writes. The SHM transport does not.
  qos.data_sharing().off();
  if (mode == TimingMode::kLockstep) {
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = kLockstepDepth;
  } else {
    qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 1;
    qos.deadline().period = duration_from_ns(deadline_periods * period_ns);
  }
}

template <class Qos>
void configure_state(Qos& qos, int depth) {
  qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = depth;
}

}  // namespace

fdds::DataWriterQos loop_writer_qos(TimingMode mode, std::int64_t period_ns,
                                    double deadline_periods) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  configure_loop(qos, mode, period_ns, deadline_periods);
  if (mode == TimingMode::kLockstep) {
    qos.reliable_writer_qos().times.heartbeatPeriod = duration_from_ns(50e6);
  }
  return qos;
}

fdds::DataReaderQos loop_reader_qos(TimingMode mode, std::int64_t period_ns,
                                    double deadline_periods) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  configure_loop(qos, mode, period_ns, deadline_periods);
  // A reader that falls a few samples behind (the recorder) must not lose them in its own
  // history; controllers still answer only the newest.
  if (mode == TimingMode::kRealtime) qos.history().depth = 64;
  return qos;
}

fdds::DataReaderQos recorder_reader_qos(TimingMode mode, std::int64_t period_ns) {
  constexpr int kDepth = 4096;
  fdds::DataReaderQos qos = loop_reader_qos(mode, period_ns);
  constexpr int kInstances = 16;  // aero/command is keyed by controller id: up to 8, and rogues
  qos.history().depth = kDepth;
  qos.resource_limits().max_instances = kInstances;
  qos.resource_limits().max_samples_per_instance = kDepth;
  qos.resource_limits().max_samples = kDepth * kInstances;
  return qos;
}

fdds::DataWriterQos state_writer_qos(int depth) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  configure_state(qos, depth);
  // A reader that matches after the samples went out asks for them on the next heartbeat:
  // Fast DDS's default of 3 s would leave a late reader (the recorder) without the schedule.
  qos.reliable_writer_qos().times.heartbeatPeriod = duration_from_ns(100e6);
  return qos;
}

fdds::DataReaderQos state_reader_qos(int depth) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  configure_state(qos, depth);
  return qos;
}

}  // namespace aero::dds
