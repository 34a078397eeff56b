#pragma once
// The generic controller process: hosts any Controller (chosen by config) on the loop.
// Every controller computes every period, in charge or not (shadow mode).
#include <chrono>
#include <map>
#include <memory>

#include "aero/service/run_watch.h"
#include "aero/service/setpoint_collector.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/control/controller.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/scenario/setpoint_schedule.h"

namespace aero::controller {

class ControllerNode {
 public:
  ControllerNode(std::string id, std::unique_ptr<Controller> controller, dds::TimingMode mode,
                 std::int64_t period_ns);
  int run();
  // Fault injection (tests only): publish a non-finite command from period k on.
  void inject_nan_from(std::int64_t k) { inject_nan_from_k_ = k; }

 private:
  void take_setpoints();
  void step_ready_states();
  void join_at_newest();
  void compute(const msg::State& s, const InputVector& applied);

  std::string id_;
  std::unique_ptr<Controller> controller_;
  dds::TimingMode mode_;
  double period_s_;
  dds::Participant participant_;
  dds::Reader<msg::State, msg::StatePubSubType> state_;
  dds::Reader<msg::Applied, msg::AppliedPubSubType> applied_;
  dds::Reader<msg::Setpoint, msg::SetpointPubSubType> setpoint_;
  dds::Writer<msg::Command, msg::CommandPubSubType> command_;
  service::RunWatch watch_;
  eprosima::fastdds::dds::WaitSet waitset_;

  service::SetpointCollector setpoints_;
  SetpointSchedule schedule_;
  bool schedule_complete_ = false;
  std::map<std::uint64_t, msg::State> pending_states_;
  std::map<std::uint64_t, InputVector> applied_by_k_;
  bool started_ = false;
  std::uint64_t next_k_ = 0;
  std::uint64_t commands_ = 0;
  msg::Command last_command_;          // real time: said again when its state is
  std::uint64_t skipped_periods_ = 0;  // lost to a full history while running
  std::int64_t inject_nan_from_k_ = -1;
  std::chrono::steady_clock::time_point last_state_ = std::chrono::steady_clock::now();
  bool state_silent_ = false;
};

}  // namespace aero::controller
