#include "controller_node.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "aero/dds/convert.h"
#include "aero/loop/command_authority.h"
#include "aero/loop/start_barrier.h"
#include "aero/plan/topology.h"
#include "aero/service/hop_clock.h"
#include "aero/service/lifecycle.h"
#include "aero/service/notify.h"

namespace aero::controller {
namespace {
namespace fdds = eprosima::fastdds::dds;

SelfTuningController* self_tuning(Controller* c) { return dynamic_cast<SelfTuningController*>(c); }

}  // namespace

// Slot b's endpoints: what the plant's start barrier counts for a controller id (it reads the
// state, the set-points and the status, and writes commands), on our participant. Only the
// command writer is used: both slots are computed from slot a's state stream in one step, so
// its readers only match (and keep their last samples, unread).
struct ControllerNode::SecondSlot {
  SecondSlot(dds::Participant& p, const dds::LoopTiming& timing, std::string slot_id)
      : id(std::move(slot_id)),
        state(p, timing),
        setpoint(p),
        status(p),
        command(p, timing, loop::command_partition(id)),
        peers(p, loop::StartBarrier::controller_process(id), msg::ROLE_CONTROLLER) {
    peers.watch(state);
    peers.watch(setpoint);
    peers.watch(status);
    peers.watch(command);
  }
  std::string id;
  dds::Reader<dds::StateTopic> state;
  dds::Reader<dds::SetpointTopic> setpoint;
  dds::Reader<dds::StatusTopic> status;
  dds::Writer<dds::CommandTopic> command;
  service::PeerReporter peers;
};

std::vector<std::string> ControllerNode::wire_ids(const std::string& id,
                                                  const Controller& controller) {
  return loop::wire_ids(id, dynamic_cast<const SelfTuningController*>(&controller) != nullptr);
}

// Who must read a controller's commands before it answers: the plant and the recorder.
std::uint32_t ControllerNode::command_readers() {
  return plan::peers_needed(plan::Role::kController, "aero/command", true, 1);
}

// The receive thread must be done with us before any member goes.
ControllerNode::~ControllerNode() { state_.stop_listening(); }

ControllerNode::ControllerNode(std::string id, std::unique_ptr<Controller> controller,
                               const dds::LoopTiming& timing)
    : id_(wire_ids(id, *controller).front()),
      controller_(std::move(controller)),
      tuner_(self_tuning(controller_.get())),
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
  for (auto* c : {&setpoint_.condition(), &watch_.condition()}) waitset_.attach_condition(*c);
  waitset_.attach_condition(service::StopSignal::instance().condition());
  if (tuner_) {
    second_ = std::make_unique<SecondSlot>(participant_, timing, wire_ids(id, *tuner_).back());
    // Lockstep waits for a design at its due period, so the run is the same at any speed; in
    // real time a design is used when it is ready.
    tuner_->set_wait_for_background(timing.mode == dds::TimingMode::kLockstep);
  }
  // Each state is answered on the receive thread it lands on (Reader::on_data): no hand-off
  // to run()'s thread, which takes the set-points, the plant's status and the start handshake.
  // Lock order: the state reader's (Fast DDS holds it while it calls us), then ours; so run()
  // never touches the state reader while it holds ours.
  state_.on_data([this] {
    std::lock_guard<std::mutex> lock(mutex_);
    take_states();
    if (schedule_complete_) step_ready();
  });
}

void ControllerNode::stamp(msg::Command& c) const {
  const StateTimes& t = state_times_[c.k() % state_times_.size()];
  if (t.k == c.k()) {
    c.sensors_taken_ns(t.sensors_taken_ns);
    c.state_written_ns(t.written_ns);
    c.state_taken_ns(t.taken_ns);
  }
  c.written_ns(service::hop_clock_ns());
}

msg::Command ControllerNode::command_of(const std::string& id, std::uint64_t k,
                                        const ControlOutput& out, std::int64_t compute_ns) const {
  msg::Command c;
  c.controller_id(id);
  c.k(k);
  c.v0_v(out.u[kV0]);
  c.v1_v(out.u[kV1]);
  c.compute_ns(compute_ns);
  c.status(dds::to_wire(out.status));
  return c;
}

// Both slots' commands; the slot in charge carries the hand-over when the tuner promotes.
void ControllerNode::write_slots(std::uint64_t k, std::int64_t compute_ns) {
  const std::string ids[] = {id_, second_->id};
  for (int s = 0; s < SelfTuningController::kSlots; ++s) {
    msg::Command c = command_of(ids[s], k, tuner_->slot_output(s), compute_ns);
    if (tuner_->hand_over() && s == tuner_->in_charge()) c.hand_over_to(ids[*tuner_->hand_over()]);
    stamp(c);
    (s == 0 ? command_ : second_->command).write(c);
    if (s == 0) last_command_ = c;
  }
  for (const TunerEvent& e : tuner_->take_events()) {
    spdlog::info("k={}: self-tuning: {}", e.k, e.text);
  }
}

// The plant's word on who is in charge, when it changes: a hand-over it applied, one it
// refused, or an operator's select. Between changes the tuner's own view stands (it swaps
// its slots at the period after the hand-over it asked for, as the plant does in lockstep).
void ControllerNode::follow_in_charge() {
  const std::string active = watch_.last().active().to_string();
  if (active == active_) return;
  active_ = active;
  const int slot = active == id_ ? 0 : active == second_->id ? 1 : -1;
  tuner_->plant_has_in_charge(slot);
}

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
  if (tuner_) {
    write_slots(in.state.k, compute_ns);
  } else {
    msg::Command c = command_of(id_, in.state.k, out, compute_ns);
    if (inject_nan_from_k_ >= 0 && in.state.k >= static_cast<std::uint64_t>(inject_nan_from_k_)) {
      c.v0_v(std::nan(""));  // fault injection for the tests (--inject-nan-from)
    }
    stamp(c);
    command_.write(c);
    last_command_ = c;
  }
  if (commands_++ == 0) spdlog::info("k={}: answering from this period on", in.state.k);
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

// A controller answers only once the plant and the recorder both read its commands. One that
// restarts mid-run would otherwise answer periods the recorder never sees (its writer not yet
// matched), or, holding the states that came meanwhile, answer them too late. So the states
// before that are let go, and it joins at the first one after.
bool ControllerNode::heard() {
  if (!heard_) {
    const auto readers = command_readers();
    heard_ = command_.matched_readers() >= readers &&
             (!second_ || second_->command.matched_readers() >= readers);
  }
  return heard_;
}

void ControllerNode::take_states() {
  const bool lockstep = timing_.mode == dds::TimingMode::kLockstep;
  const bool heard_now = heard();
  const std::int64_t taken_ns = service::hop_clock_ns();
  const bool got_state = state_.take_all([&](const msg::State& s, const fdds::SampleInfo& info) {
    if (!heard_now || !estimator_.admit(info)) return;
    state_times_[s.k() % state_times_.size()] = {s.k(), s.sensors_taken_ns(), s.written_ns(),
                                                 taken_ns};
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

// A controller that joined a running loop and has not answered yet says what it waits for,
// every 2 s: a restarted process that never rejoins is otherwise a silent mystery.
void ControllerNode::say_why_silent() {
  if (!watch_.started()) return;
  const auto now = std::chrono::steady_clock::now();
  // The first states come a few periods after the start: said only after 2 s without them.
  if (last_said_silent_ == std::chrono::steady_clock::time_point{}) last_said_silent_ = now;
  if (now - last_said_silent_ < std::chrono::seconds(2)) return;
  last_said_silent_ = now;
  spdlog::warn(
      "the loop runs, and not answering yet: aero/state from {} writer(s), "
      "aero/command read by {} of {}, setpoint schedule {}",
      state_.matched_writers(), command_.matched_readers(), command_readers(),
      schedule_complete_ ? "whole" : "not whole");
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
    const bool over = watch_.over();
    bool answering = false, heard_now = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      take_setpoints();
      // States that came before the whole schedule wait in the pairing until now.
      if (schedule_complete_) step_ready();
      watch_state_silence(false);
      if (tuner_) follow_in_charge();
      answering = commands_ > 0;
      heard_now = heard();
    }
    if (over) break;
    if (!watch_.started()) {
      peers_.update();
      if (second_) second_->peers.update();
    }
    // systemd: ready once the run goes and the plant and the recorder read our commands (a
    // restarted controller: from then on it answers, in shadow).
    service::Notify::instance().loop(watch_.started() && heard_now,
                                     "the loop runs; the plant and the recorder read our commands");
    if (!answering) say_why_silent();
  }
  state_.stop_listening();  // from here on this thread is the only one
  command_.wait_acknowledged(5.0);
  if (second_) second_->command.wait_acknowledged(5.0);
  if (lockstep_.skipped_periods() > 0) {
    spdlog::warn("fell behind the history: skipped {} periods without their applied input",
                 lockstep_.skipped_periods());
  }
  spdlog::info("done: {} commands", commands_);
  service::log_cpu_usage();
  return 0;
}

}  // namespace aero::controller
