#pragma once
// The plant process: owns the backend, the clock (lockstep or real time), the actuation gate
// and the failover order. Publishes sensors, applied and status; takes commands and select.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "aero/msg/aeroPubSubTypes.h"
#include "backend.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/loop/arbiter.h"
#include "aero/scenario/setpoint_schedule.h"

namespace aero::plant {

struct PlantNodeConfig {
  dds::TimingMode mode = dds::TimingMode::kLockstep;
  std::int64_t period_ns = 2'000'000;
  std::uint64_t steps = 40'000;
  std::vector<std::string> controllers;  // every controller of the run
  std::vector<std::string> order;        // failover order, first in charge
  double voltage_limit_v = 24.0;
  double step_timeout_s = 1.0;           // lockstep: wall time a silent controller is given
  double start_timeout_s = 30.0;         // wall time to wait for every process to be there
  int expected_state_readers = 2;        // estimator + recorder on aero/sensors
  std::vector<ScriptedSelect> selects;   // operator actions scripted by the scenario
  std::uint64_t deadline_periods = 2;    // real time: a command older than this fails over
  std::string latency_out;               // real time: write loop-latency percentiles here
};

class PlantNode {
 public:
  PlantNode(PlantNodeConfig config, std::unique_ptr<PlantBackend> backend);
  // Runs the whole scenario; returns the process exit code.
  int run();

 private:
  bool wait_for_peers();
  bool run_lockstep();
  bool run_realtime();
  // Publishes sensors(k), then takes commands until `until` or the handshake is complete;
  // repeats the sensors every `resend_every` when that is not zero.
  // Returns true when the deadline passed first.
  bool exchange(std::uint64_t k, std::int64_t t_ns,
                std::chrono::steady_clock::time_point until, bool wait_for_all,
                std::chrono::steady_clock::duration resend_every =
                    std::chrono::steady_clock::duration::zero());
  void apply_scripted_selects(std::int64_t t_ns);
  void write_latency_report() const;
  void take_commands(std::uint64_t k);
  void take_selects(std::uint64_t k);
  void publish_status(std::uint8_t mode, std::uint64_t k, const std::string& event);
  void apply(std::uint64_t k, std::int64_t t_ns, const Decision& d);

  PlantNodeConfig config_;
  std::unique_ptr<PlantBackend> backend_;
  Arbiter arbiter_;
  dds::Participant participant_;
  dds::Writer<msg::Sensors, msg::SensorsPubSubType> sensors_;
  dds::Writer<msg::Applied, msg::AppliedPubSubType> applied_;
  dds::Writer<msg::Status, msg::StatusPubSubType> status_;
  dds::Reader<msg::Command, msg::CommandPubSubType> commands_;
  dds::Reader<msg::Select, msg::SelectPubSubType> select_;
  eprosima::fastdds::dds::WaitSet waitset_;
  std::uint32_t rogue_commands_ = 0;
  std::uint32_t missed_steps_ = 0;
  std::size_t next_select_ = 0;
  std::vector<std::int64_t> latency_ns_;  // sensors written → command of the one in charge
  std::uint64_t overruns_ = 0;
  std::chrono::steady_clock::time_point sensors_written_{};
};

}  // namespace aero::plant
