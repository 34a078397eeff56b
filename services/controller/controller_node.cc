#include "controller_node.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "aero/service/cli.h"
#include "aero/dds/convert.h"

namespace aero::controller {
namespace {
namespace fdds = eprosima::fastdds::dds;
using Duration = eprosima::fastrtps::Duration_t;
}  // namespace

ControllerNode::ControllerNode(std::string id, std::unique_ptr<Controller> controller,
                               dds::TimingMode mode, std::int64_t period_ns)
    : id_(std::move(id)),
      controller_(std::move(controller)),
      mode_(mode),
      period_s_(period_ns * 1e-9),
      participant_("aero_controller_" + id_),
      state_(participant_, dds::kStateTopic, dds::loop_reader_qos(mode, period_ns)),
      applied_(participant_, dds::kAppliedTopic, dds::loop_reader_qos(mode, period_ns)),
      setpoint_(participant_, dds::kSetpointTopic, dds::state_reader_qos(256)),
      command_(participant_, dds::kCommandTopic, dds::loop_writer_qos(mode, period_ns)),
      watch_(participant_) {
  for (auto* c :
       {&state_.condition(), &applied_.condition(), &setpoint_.condition(), &watch_.condition()}) {
    waitset_.attach_condition(*c);
  }
  waitset_.attach_condition(service::StopSignal::instance().condition());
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

void ControllerNode::compute(const msg::State& s, const InputVector& applied) {
  ControlInput in;
  in.k = s.k();
  in.period_s = period_s_;
  in.x = dds::state_vector(s);
  in.reference = schedule_.at(s.t_ns());
  in.applied = applied;
  const auto t0 = std::chrono::steady_clock::now();
  const ControlOutput out = controller_->step(in);
  const auto compute_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
          .count();
  msg::Command c;
  c.controller_id(id_);
  c.k(s.k());
  c.v0_v(out.u[kV0]);
  c.v1_v(out.u[kV1]);
  c.compute_ns(compute_ns);
  if (inject_nan_from_k_ >= 0 && s.k() >= static_cast<std::uint64_t>(inject_nan_from_k_)) {
    c.v0_v(std::nan(""));  // fault injection for the tests (--inject-nan-from)
  }
  c.status(static_cast<std::uint8_t>(out.status));
  command_.write(c);
  last_command_ = c;
  ++commands_;
}

// Joining a run that is going (a restart), the history holds the last periods: start at the
// newest one whose applied input is here too. Working through the old ones first would leave
// us behind the plant, which does not wait for a shadow that is not answering the current
// period: handed the motors, we would miss at once.
void ControllerNode::join_at_newest() {
  for (auto it = pending_states_.rbegin(); it != pending_states_.rend(); ++it) {
    const std::uint64_t k = it->first;
    if (k == 0 || applied_by_k_.count(k - 1)) {
      pending_states_.erase(pending_states_.begin(), pending_states_.find(k));
      return;
    }
  }
}

// In lockstep, period k is computed once its state and the input applied in period k-1 are
// both here (they come on different topics, in any order), and never twice.
void ControllerNode::step_ready_states() {
  if (mode_ == dds::TimingMode::kRealtime) {
    // Real time: answer the newest state with the newest applied input; never look back.
    if (pending_states_.empty()) return;
    const auto newest = std::prev(pending_states_.end());
    if (!started_ || newest->first >= next_k_) {
      const InputVector applied =
          applied_by_k_.empty() ? InputVector::Zero() : applied_by_k_.rbegin()->second;
      compute(newest->second, applied);
      started_ = true;
      next_k_ = newest->first + 1;
    } else if (newest->first + 1 == next_k_) {
      // The period we answered, said again (the start handshake): our command may have gone
      // out before the plant matched us. The same answer again; nothing is computed twice.
      command_.write(last_command_);
    }
    pending_states_.clear();
    if (applied_by_k_.size() > 1)
      applied_by_k_.erase(applied_by_k_.begin(), std::prev(applied_by_k_.end()));
    return;
  }
  if (!started_) join_at_newest();
  while (!pending_states_.empty()) {
    auto it = pending_states_.begin();
    const std::uint64_t k = it->first;
    if (started_ && k < next_k_) {
      pending_states_.erase(it);
      continue;
    }
    InputVector applied = InputVector::Zero();
    if (k > 0) {
      const auto a = applied_by_k_.find(k - 1);
      if (a == applied_by_k_.end()) {
        // Not started and the applied inputs not here yet (join_at_newest found none): keep
        // only the newest state. A shadow that fell further behind than the history loses
        // applied inputs for good (a later one is here, and the stream is in order): skip
        // those periods, do not wait.
        const bool applied_lost = !applied_by_k_.empty() && applied_by_k_.rbegin()->first >= k;
        if ((!started_ && pending_states_.size() > 1) || applied_lost) {
          if (started_) ++skipped_periods_;
          pending_states_.erase(it);
          continue;
        }
        return;
      }
      applied = a->second;
    }
    compute(it->second, applied);
    started_ = true;
    next_k_ = k + 1;
    pending_states_.erase(it);
    applied_by_k_.erase(applied_by_k_.begin(), applied_by_k_.lower_bound(k));
  }
}

int ControllerNode::run() {
  fdds::ConditionSeq active;
  spdlog::info("controller '{}' ({}) waiting for the setpoint schedule", id_,
               controller_->algorithm());
  while (!service::StopSignal::instance().requested()) {
    waitset_.wait(active, Duration(0, 200000000));
    take_setpoints();
    applied_.take_all([&](const msg::Applied& a, const fdds::SampleInfo&) {
      applied_by_k_[a.k()] = dds::voltages(a);
    });
    const bool got_state = state_.take_all([&](const msg::State& s, const fdds::SampleInfo&) {
      pending_states_[s.k()] = s;
    }) > 0;
    const auto now = std::chrono::steady_clock::now();
    if (got_state) {
      last_state_ = now;
      if (state_silent_) spdlog::info("state samples are back");
      state_silent_ = false;
    } else if (started_ && !state_silent_ && now - last_state_ > std::chrono::seconds(1)) {
      spdlog::warn("no state from the estimator for 1 s: not answering (the plant goes safe)");
      state_silent_ = true;
    }
    if (schedule_complete_) step_ready_states();
    if (watch_.over()) break;
  }
  command_.raw()->wait_for_acknowledgments(Duration(5, 0));
  if (skipped_periods_ > 0) {
    spdlog::warn("fell behind the history: skipped {} periods without their applied input",
                 skipped_periods_);
  }
  spdlog::info("done: {} commands", commands_);
  service::log_cpu_usage();
  return 0;
}

}  // namespace aero::controller
