#pragma once
// The plant process: owns the backend, the clock (lockstep or real time), the actuation gate
// and the failover order. Publishes sensors, applied and status; takes commands and selects.
// The decisions are the pure classes of common/loop: the start barrier (period 0 only when
// every process has matched every peer), the arbiter (who is in charge), the recorder window
// (lockstep flow control). This is the shell that feeds them samples.
#include <chrono>
#include <exception>
#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/loop/arbiter.h"
#include "aero/loop/command_writers.h"
#include "aero/loop/common_cause.h"
#include "aero/loop/hop_budget.h"
#include "aero/loop/recorder_window.h"
#include "aero/loop/start_barrier.h"
#include "aero/model/rig.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/scenario/setpoint_schedule.h"
#include "backend.h"

namespace aero::plant {

struct PlantNodeConfig {
  dds::LoopTiming timing;
  std::uint64_t steps = 40'000;
  std::vector<std::string> controllers;  // every controller of the run
  std::vector<std::string> order;        // failover order, first in charge
  double voltage_limit_v = rig::kMotorVoltageLimit_v;
  double step_timeout_s = 1.0;             // lockstep: wall time a silent controller is given
  double start_timeout_s = 30.0;           // wall time to wait for every process to be there
  std::vector<ScriptedSelect> selects;     // operator actions scripted by the scenario
  std::uint64_t deadline_periods = 2;      // real time: answered within this of taking the state
  double hold_limit_s = 0.020;             // real time: the last applied command held at most this
  bool auto_return = true;                 // real time: the safe output hands the motors back
  std::uint64_t auto_return_periods = 50;  // ... to one answering this many periods in a row
  std::uint64_t recorder_window = dds::kRecorderWindow;  // lockstep; 0: do not wait for it
  std::string latency_out;  // real time: write loop-latency percentiles here
};

class PlantNode {
 public:
  PlantNode(PlantNodeConfig config, std::unique_ptr<PlantBackend> backend);
  // Runs the whole scenario; returns the process exit code.
  int run();

 private:
  using Clock = std::chrono::steady_clock;
  // The period the plant waits on. Whoever writes its sensors opens it; whoever sees it
  // answered closes it: Fast DDS's receive thread as the commands land (on_commands), so the
  // period's end is no hand-off to the main thread, or the main thread when its time is up.
  struct OpenPeriod {
    bool open = false;
    std::uint64_t k = 0;
    std::int64_t t_ns = 0;
    bool wait_for_all = false;     // every controller (lockstep, the real-time start)
    bool close_on_answer = false;  // the receive thread may close it
    bool measured = false;         // the latency of the one in charge is in
    Clock::time_point until{};
    Clock::time_point due{};  // real time: when its sensors were due (the tick)
  };
  using Lock = std::unique_lock<std::mutex>;

  bool wait_for_peers();
  bool wait_for_recorder(Lock& lock, std::uint64_t k);
  bool run_lockstep();
  bool run_realtime();
  // Publishes sensors(k) and opens period k.
  void open_period(std::uint64_t k, std::int64_t t_ns, bool wait_for_all, bool close_on_answer,
                   Clock::time_point until, Clock::time_point due = {});
  void open_lockstep(std::uint64_t k);
  bool period_answered();
  loop::Decision actuate_lockstep(bool passed);
  void close_realtime();
  // Waits while the period stays open, taking selects and peers; repeats the sensors every
  // `resend_every` when that is not zero. Returns true when the period's time ran out first.
  bool wait_period(Lock& lock, Clock::duration resend_every = Clock::duration::zero());
  void listen_for_commands();
  void on_commands();
  void on_commands_locked();
  void apply_scripted_selects(std::int64_t t_ns);
  void write_latency_report() const;
  void log_realtime_report() const;
  void take_peers();
  void take_commands(std::uint64_t k);
  // Of the writers bound to a controller's id, only the first (loop/command_writers.h).
  bool from_its_writer(std::uint64_t k, std::uint64_t command_k, const std::string& id,
                       const loop::WriterId& writer);
  void reject_not_its_id(std::uint64_t k, const std::string& claimed,
                         const std::optional<std::string>& bound);
  void take_selects();
  void publish_status(msg::PlantMode mode, const loop::LoopEvent& event);
  void publish(const loop::LoopEvent& event);
  void apply(std::uint64_t k, std::int64_t t_ns, const loop::Decision& d);
  void report(std::uint64_t k, std::int64_t t_ns, const loop::Decision& d);

  PlantNodeConfig config_;
  std::unique_ptr<PlantBackend> backend_;
  loop::AutoReturn auto_return_;  // the backend's, with the run's options
  loop::Arbiter arbiter_;
  loop::CommonCause ledger_;  // real time: when each period's samples went where
  loop::CommandWriters writers_;
  loop::StartBarrier barrier_;
  loop::RecorderWindow recorder_;
  dds::Participant participant_;
  dds::Writer<dds::SensorsTopic> sensors_;
  dds::Writer<dds::AppliedTopic> applied_;
  dds::Writer<dds::StatusTopic> status_;
  dds::Reader<dds::CommandTopic> commands_;
  dds::Reader<dds::SelectTopic> select_;
  dds::Reader<dds::PeersTopic> peers_;
  eprosima::fastdds::dds::GuardCondition wake_main_;  // the receive thread needs the main one
  eprosima::fastdds::dds::WaitSet waitset_;           // after wake_main_: detached first
  // The main thread's state and the receive thread's (on_commands): everything below, the
  // arbiter, the backend and the writers are used under it. The receive thread takes it
  // under Fast DDS's lock of the commands reader, so the main thread never calls into that
  // reader while holding it: only on_commands takes commands.
  std::mutex mutex_;
  OpenPeriod period_;
  msg::Sensors sensors_sample_;        // the open period's, kept for resending
  SensorReading reading_;              // the open period's (the auto-return envelope)
  std::exception_ptr listener_error_;  // thrown on the receive thread; rethrown by the main
  msg::PlantMode mode_ = msg::PLANT_STARTING;
  std::uint64_t k_ = 0;
  std::uint32_t missed_steps_ = 0;
  std::size_t next_select_ = 0;
  std::vector<std::string> rejected_;  // ids whose rejected commands were reported
  std::uint64_t not_its_id_ = 0;       // commands claiming an id not their writer's
  std::set<std::pair<std::string, std::string>> not_its_id_said_;  // (claimed, bound) reported
  std::vector<std::int64_t> latency_ns_;  // sensors written → command of the one in charge
  std::uint64_t overruns_ = 0;
  Clock::time_point sensors_written_{};
  std::int64_t sensors_written_ns_ = 0;  // the same instant, on the hop clock
  loop::HopBudget hops_;                 // the period's budget, hop by hop (hop_budget.h)
  std::uint64_t hops_k_ = ~0ull;         // the period whose hops are in
};

}  // namespace aero::plant
