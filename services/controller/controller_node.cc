#include "controller_node.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "aero/dds/convert.h"
#include "aero/loop/command_authority.h"
#include "aero/loop/start_barrier.h"
#include "aero/service/cli.h"

namespace aero::controller {
namespace {
namespace fdds = eprosima::fastdds::dds;
}  // namespace

ControllerNode::ControllerNode(std::string id, std::unique_ptr<Controller> controller,
                               const dds::LoopTiming& timing)
    : id_(std::move(id)),
      controller_(std::move(controller)),
      timing_(timing),
      participant_("aero_controller_" + id_),
      state_(participant_, timing),
      estimator_(participant_, "aero/state from the estimator", dds::kEstimatorParticipant),
      setpoint_(participant_),
      // Our own partition: with DDS-Security the permissions bind it to our certificate.
      command_(participant_, timing, loop::command_partition(id_)),
      watch_(participant_),
      peers_(participant_, loop::StartBarrier::controller_process(id_), msg::ROLE_CONTROLLER) {
  peers_.watch(state_);
  peers_.watch(setpoint_);
  peers_.watch(command_);
  watch_.watched_by(peers_);
  // Each state is answered on the receive thread it arrives on: no hand-off to this thread.
  state_.on_data([this] {
    std::lock_guard<std::mutex> lock(mutex_);
    take_states();
    if (schedule_complete_) step_ready();
  });
  for (auto* c : {&setpoint_.condition(), &watch_.condition()}) waitset_.attach_condition(*c);
  waitset_.attach_condition(service::StopSignal::instance().condition());
}

ControllerNode::~ControllerNode() { state_.stop_listening(); }

void ControllerNode::compute(const loop::StepInput& in) {
  ControlInput ci;
  ci.k = in.state.k;
  ci.period_s = timing_.period_ns * 1e-9;
  ci.x = in.state.x;
  ci.reference = schedule_.at(in.state.t_ns);
  ci.applied = in.applied_v;
  const auto t0 = std::chrono::steady_clock::now();
  const ControlOutput out = controller_->step(ci);
  const auto compute_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
          .count();
  msg::Command c;
  c.controller_id(id_);
  c.k(in.state.k);
  c.v0_v(out.u[kV0]);
  c.v1_v(out.u[kV1]);
  c.compute_ns(compute_ns);
  if (inject_nan_from_k_ >= 0 && in.state.k >= static_cast<std::uint64_t>(inject_nan_from_k_)) {
    c.v0_v(std::nan(""));  // fault injection for the tests (--inject-nan-from)
  }
  c.status(dds::to_wire(out.status));
  command_.write(c);
  last_command_ = c;
  ++commands_;
}

void ControllerNode::take_setpoints() {
  bool changed = false;
  setpoint_.take_all(
      [&](const msg::Setpoint& m, const fdds::SampleInfo&) { changed |= setpoints_.add(m); });
  if (!changed) return;
  try {
    schedule_ = SetpointSchedule(setpoints_.steps());
    schedule_complete_ = setpoints_.complete();
  } catch (const std::invalid_argument& e) {
    spdlog::error("bad setpoint schedule: {}", e.what());
  }
}

void ControllerNode::take_states() {
  const bool lockstep = timing_.mode == dds::TimingMode::kLockstep;
  const bool got_state = state_.take_all([&](const msg::State& s, const fdds::SampleInfo& info) {
    if (!estimator_.admit(info)) return;
    if (lockstep)
      lockstep_.add(dds::step_input(s));
    else
      realtime_.add(dds::step_input(s));
  }) > 0;
  watch_state_silence(got_state);
}

void ControllerNode::watch_state_silence(bool got_state) {
  const auto now = std::chrono::steady_clock::now();
  if (got_state) {
    last_state_ = now;
    if (state_silent_) spdlog::info("state samples are back");
    state_silent_ = false;
  } else if (commands_ > 0 && !state_silent_ && now - last_state_ > std::chrono::seconds(1)) {
    spdlog::warn("no state from the estimator for 1 s: not answering (the plant goes safe)");
    state_silent_ = true;
  }
}

void ControllerNode::step_ready() {
  if (timing_.mode == dds::TimingMode::kLockstep) {
    while (const auto in = lockstep_.next()) compute(*in);
    return;
  }
  loop::StepInput in;
  switch (realtime_.next(&in)) {
    case loop::RealtimePairing::Action::kCompute:
      compute(in);
      break;
    case loop::RealtimePairing::Action::kRepeat:
      // The plant said the period we answered again (the start handshake): our command may
      // have gone out before it matched us. The same answer again; nothing computed twice.
      command_.write(last_command_);
      break;
    case loop::RealtimePairing::Action::kNone:
      break;
  }
}

int ControllerNode::run() {
  fdds::ConditionSeq active;
  spdlog::info("controller '{}' ({}) waiting for the setpoint schedule", id_,
               controller_->algorithm());
  while (!service::StopSignal::instance().requested()) {
    waitset_.wait(active, service::wait_period(watch_.started()));
    {
      std::lock_guard<std::mutex> lock(mutex_);
      take_setpoints();
      // States that came before the whole schedule did wait in the pairing until now.
      if (schedule_complete_) step_ready();
      watch_state_silence(false);
    }
    if (watch_.over()) break;
    if (!watch_.started()) peers_.update();
  }
  state_.stop_listening();  // from here on this thread is the only one
  command_.wait_acknowledged(5.0);
  if (lockstep_.skipped_periods() > 0) {
    spdlog::warn("fell behind the history: skipped {} periods without their applied input",
                 lockstep_.skipped_periods());
  }
  spdlog::info("done: {} commands", commands_);
  service::log_cpu_usage();
  return 0;
}

}  // namespace aero::controller
