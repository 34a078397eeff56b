#pragma once
// The generic controller process: hosts any Controller (chosen by config) on the loop.
// Every controller computes every period, in charge or not (shadow mode). Which period to
// compute, and with what, is the pure pairing of common/loop/step_pairing.h.
//
// A self-tuning controller (common/tuning/self_tuning_controller.h) is two controllers on
// the loop, "<id>-a" and "<id>-b", one per slot: both are computed in one step from the
// first id's state stream, each slot's command goes out under its id, and a promotion is the
// hand-over the slot in charge asks for in its command (the plant's select path).
#include <array>
#include <chrono>
#include <memory>
#include <mutex>

#include "aero/control/controller.h"
#include "aero/dds/one_writer.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/loop/step_pairing.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/scenario/setpoint_schedule.h"
#include "aero/service/peer_reporter.h"
#include "aero/service/run_watch.h"
#include "aero/service/setpoint_collector.h"
#include "aero/tuning/self_tuning_controller.h"

namespace aero::controller {

class ControllerNode {
 public:
  ControllerNode(std::string id, std::unique_ptr<Controller> controller,
                 const dds::LoopTiming& timing);
  ~ControllerNode();
  // The ids a controller of this config answers under on the loop: its own, or its two
  // slots' for a self-tuning controller.
  static std::vector<std::string> wire_ids(const std::string& id, const Controller& controller);
  static std::uint32_t command_readers();
  int run();
  // Fault injection (tests only): publish a non-finite command from period k on.
  void inject_nan_from(std::int64_t k) { inject_nan_from_k_ = k; }

 private:
  void take_setpoints();
  void take_states();
  bool heard();
  void say_why_silent();
  void step_ready();
  void compute(const loop::StepInput& in);
  void watch_state_silence(bool got_state);
  msg::Command command_of(const std::string& id, std::uint64_t k, const ControlOutput& out,
                          std::int64_t compute_ns) const;
  void write_slots(std::uint64_t k, std::int64_t compute_ns);
  void follow_in_charge();

  struct SecondSlot;
  // The diagnostic times of the states taken lately (service/hop_clock.h), by k mod the size:
  // each command carries those of the state it answers, for the plant's per-hop budget.
  struct StateTimes {
    std::uint64_t k = ~0ull;
    std::int64_t sensors_taken_ns = 0, written_ns = 0, taken_ns = 0;
  };
  void stamp(msg::Command& c) const;
  std::array<StateTimes, 64> state_times_{};

  std::string id_;  // the first (or only) id on the wire
  std::unique_ptr<Controller> controller_;
  SelfTuningController* tuner_ = nullptr;  // controller_, when it is a self-tuning one
  dds::LoopTiming timing_;
  dds::Participant participant_;
  dds::Reader<dds::StateTopic> state_;
  dds::OneWriter estimator_;  // state from the estimator only (dds/one_writer.h)
  dds::Reader<dds::SetpointTopic> setpoint_;
  dds::Writer<dds::CommandTopic> command_;
  service::RunWatch watch_;
  service::PeerReporter peers_;
  std::unique_ptr<SecondSlot> second_;  // a self-tuning controller's slot b
  std::string active_;                  // who the plant last said is in charge
  eprosima::fastdds::dds::WaitSet waitset_;
  std::mutex mutex_;  // all of the below: the receive thread's (states) and run()'s

  service::SetpointCollector setpoints_;
  SetpointSchedule schedule_;
  bool schedule_complete_ = false;
  loop::LockstepPairing lockstep_;
  loop::RealtimePairing realtime_;
  std::uint64_t commands_ = 0;
  msg::Command last_command_;  // real time: said again when its state is
  std::int64_t inject_nan_from_k_ = -1;
  std::chrono::steady_clock::time_point last_state_ = std::chrono::steady_clock::now();
  bool state_silent_ = false;
  bool heard_ = false;  // the plant and the recorder both read our commands
  std::chrono::steady_clock::time_point last_said_silent_{};
};

}  // namespace aero::controller
