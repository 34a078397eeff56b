#include "plant_node.h"

#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <fstream>
#include <thread>

#include "aero/dds/convert.h"
#include "aero/dds/data_sharing.h"
#include "aero/loop/command_authority.h"
#include "aero/plan/topology.h"
#include "aero/service/args.h"
#include "aero/service/hop_clock.h"
#include "aero/service/lifecycle.h"
#include "aero/service/notify.h"

namespace aero::plant {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
constexpr std::uint64_t kHeartbeatEvery = 500;  // periods between status heartbeats
constexpr double kSayHeldAfter_s = 0.5;         // a recorder's hold the plant's log says
constexpr Clock::duration kLongestWait = std::chrono::milliseconds(200);  // see wait_period()

eprosima::fastrtps::Duration_t to_duration(Clock::duration d) {
  return dds::to_duration(std::chrono::duration<double>(d).count());
}

Clock::time_point after_s(double seconds) {
  return Clock::now() +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

loop::ArbiterConfig arbiter_config(const PlantNodeConfig& c, const loop::AutoReturn& back) {
  loop::ArbiterConfig a;
  a.known = c.controllers;
  a.order = c.order;
  a.limit_v = c.voltage_limit_v;
  a.out_of_range_v = 1.5 * c.voltage_limit_v;
  if (c.timing.mode != dds::TimingMode::kRealtime) return a;
  const std::uint64_t deadline = std::max<std::uint64_t>(c.deadline_periods, 1);
  a.window_periods = deadline - 1;
  a.deadline_ns = static_cast<std::int64_t>(deadline) * c.timing.period_ns;
  // Whole periods: a hold of 20 ms at 500 Hz is 10 periods of the previous command.
  a.hold_limit_periods = static_cast<std::uint64_t>(
      std::floor(c.hold_limit_s * 1e9 / static_cast<double>(c.timing.period_ns) + 1e-9));
  a.auto_return_periods = back.enabled ? back.periods : 0;
  return a;
}

// The backend's way back from the safe output, unless the run turned it off.
loop::AutoReturn auto_return_of(const PlantNodeConfig& c, const PlantBackend& b) {
  loop::AutoReturn r = b.auto_return();
  r.enabled = r.enabled && c.auto_return;
  r.periods = c.auto_return_periods;
  return r;
}

std::int64_t hop_ns(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

}  // namespace

PlantNode::PlantNode(PlantNodeConfig config, std::unique_ptr<PlantBackend> backend)
    : config_(std::move(config)),
      backend_(std::move(backend)),
      auto_return_(auto_return_of(config_, *backend_)),
      arbiter_(arbiter_config(config_, auto_return_)),
      ledger_(config_.timing.period_ns),
      barrier_(plan::start_barrier(config_.controllers)),
      recorder_(config_.timing.mode == dds::TimingMode::kLockstep && backend_->can_pause()
                    ? config_.recorder_window
                    : 0),
      participant_(dds::kPlantParticipant),
      sensors_(participant_, config_.timing),
      applied_(participant_, config_.timing),
      status_(participant_),
      // Every controller's partition; whose a command is, is its writer's (command_authority.h).
      commands_(participant_, config_.timing, dds::ReaderRole::kLoop,
                loop::kCommandPartitionPattern),
      select_(participant_),
      peers_(participant_) {
  // The commands are taken where they land (on_commands), not on the waitset: a command
  // waking the main thread as well would put back the hand-off the listener takes out.
  waitset_.attach_condition(wake_main_);
  waitset_.attach_condition(select_.condition());
  waitset_.attach_condition(peers_.condition());
  waitset_.attach_condition(service::StopSignal::instance().condition());
}

void PlantNode::publish_status(msg::PlantMode mode, const loop::LoopEvent& event) {
  mode_ = mode;
  msg::Status s;
  s.active(arbiter_.active());
  s.mode(mode);
  s.k(k_);
  std::uint32_t misses = 0;
  for (const auto& id : config_.controllers) misses += arbiter_.deadline_misses(id);
  s.deadline_misses(misses);
  s.failovers(arbiter_.failovers());
  for (const auto& id : arbiter_.order()) s.order().push_back(id);
  s.event(dds::to_msg(event));
  status_.write(s);
}

// An event in the current mode (safe once nobody is in charge), logged once, here.
void PlantNode::publish(const loop::LoopEvent& event) {
  const bool quiet = event.kind == loop::EventKind::kHeartbeat;
  if (!quiet) {
    const bool bad = event.kind == loop::EventKind::kFailover ||
                     event.kind == loop::EventKind::kSelectRefused ||
                     event.kind == loop::EventKind::kCommandRejected ||
                     event.kind == loop::EventKind::kStoppedAnswering ||
                     event.kind == loop::EventKind::kSecondWriter ||
                     (event.kind == loop::EventKind::kHold && event.next.empty());
    if (bad)
      spdlog::warn("{}", loop::describe(event));
    else
      spdlog::info("{}", loop::describe(event));
  }
  const bool running = mode_ == msg::PLANT_RUNNING || mode_ == msg::PLANT_SAFE;
  publish_status(
      running ? (arbiter_.active().empty() ? msg::PLANT_SAFE : msg::PLANT_RUNNING) : mode_, event);
}

void PlantNode::take_peers() {
  peers_.take_all([&](const msg::PeerReport& r, const fdds::SampleInfo&) {
    const std::string process = r.process().to_string();
    std::map<loop::EndpointKey, std::uint32_t> matched;
    for (const auto& e : r.endpoints()) {
      matched[{process, e.topic().to_string(), e.is_writer()}] = e.matched();
    }
    barrier_.report(process, matched);
    if (r.role() == msg::ROLE_RECORDER && r.recording()) recorder_.report(r.recorded_k());
  });
}

// Period 0 begins only when every process has matched every peer it needs, both ends of every
// link (loop/start_barrier.h): a sample written before could reach its reader only by repair.
bool PlantNode::wait_for_peers() {
  const auto deadline = after_s(config_.start_timeout_s);
  fdds::ConditionSeq active;
  while (!service::StopSignal::instance().requested()) {
    service::restart_if_handshake_stuck(participant_);
    take_peers();
    barrier_.report_one({"plant", dds::SensorsTopic::kName, true}, sensors_.matched_readers());
    barrier_.report_one({"plant", dds::AppliedTopic::kName, true}, applied_.matched_readers());
    barrier_.report_one({"plant", dds::StatusTopic::kName, true}, status_.matched_readers());
    barrier_.report_one({"plant", dds::CommandTopic::kName, false}, commands_.matched_writers());
    // systemd: ready once every process of the run has matched every peer it needs.
    service::Notify::instance().loop(barrier_.ready(), "every process matched: running");
    if (barrier_.ready()) return true;
    if (Clock::now() >= deadline) break;
    waitset_.wait(active, dds::to_duration(0.02));
  }
  if (service::StopSignal::instance().requested()) return false;
  spdlog::error("not every process matched its peers within {:.0f} s:", config_.start_timeout_s);
  for (const auto& m : barrier_.missing()) spdlog::error("  {}", m);
  if (dds::security()) {
    spdlog::error(
        "  with DDS-Security: a peer refused for its certificate or permissions is said in its "
        "log; a handshake with no verdict starts its process again (at most 3 times, said in "
        "its log)");
  }
  return false;
}

// Lockstep flow control: the recorder must have every stream up to k - window.
bool PlantNode::wait_for_recorder(Lock& lock, std::uint64_t k) {
  take_peers();
  if (recorder_.may_begin(k)) return true;
  const auto began = Clock::now();
  const auto deadline = after_s(config_.start_timeout_s);
  fdds::ConditionSeq active;
  while (!recorder_.may_begin(k)) {
    service::Notify::instance().loop(true, "");
    if (service::StopSignal::instance().requested()) return false;
    if (Clock::now() >= deadline) {
      spdlog::error("the recorder has not recorded period {} after {:.0f} s",
                    k - recorder_.window(), config_.start_timeout_s);
      return false;
    }
    lock.unlock();
    waitset_.wait(active, dds::to_duration(0.05));
    lock.lock();
    wake_main_.set_trigger_value(false);
    take_peers();
  }
  // A recorder that holds the run for long is worth a line: the run is slower than it can be.
  const double held_s = std::chrono::duration<double>(Clock::now() - began).count();
  if (held_s >= kSayHeldAfter_s) {
    spdlog::info("the recorder held the run {:.1f} s at period {} (window {} periods)", held_s, k,
                 recorder_.window());
  }
  return true;
}

void PlantNode::take_selects() {
  select_.take_all([&](const msg::Select& s, const fdds::SampleInfo&) {
    std::vector<std::string> order;
    for (const auto& id : s.order()) order.push_back(id.to_string());
    publish(arbiter_.select(order, s.request_id()));
  });
}

void PlantNode::apply(std::uint64_t k, std::int64_t t_ns, const loop::Decision& d) {
  // What the ledger said of a hold or an auto-return, in detail, for the log.
  if (d.stall && d.stall->reason != loop::EventReason::kNone) {
    spdlog::info("k={}: {} took {:.1f} ms (period {})", k, d.stall->part, d.stall->late_ns * 1e-6,
                 d.stall->k);
  }
  if (d.held)
    backend_->hold(d.u_v);
  else
    backend_->write(d.u_v);
  report(k, t_ns, d);
}

// What period k applied, for the recorder (and the watch): its reader sorts by period.
void PlantNode::report(std::uint64_t k, std::int64_t t_ns, const loop::Decision& d) {
  msg::Applied a;
  a.k(k);
  a.t_ns(t_ns);
  a.controller_id(d.from);
  a.v0_v(d.u_v[kV0]);
  a.v1_v(d.u_v[kV1]);
  a.saturated(d.saturated);
  a.mode(d.from.empty() ? msg::PLANT_SAFE : msg::PLANT_RUNNING);
  applied_.write(a);
  for (const auto& e : d.events) publish(e);
  // A heartbeat of the run's status once per second of plant time, for `aero ctl status`.
  if (d.events.empty() && k % kHeartbeatEvery == 0) {
    publish(loop::LoopEvent::at(loop::EventKind::kHeartbeat, k));
  }
  // Progress in tenths of the run, for the log and the launcher's progress line.
  if (config_.steps >= 10 && k > 0 && (k * 10) % config_.steps < 10) {
    spdlog::info("progress: {} of {} periods ({}%)", k, config_.steps, k * 100 / config_.steps);
  }
}

void PlantNode::apply_scripted_selects(std::int64_t t_ns) {
  while (next_select_ < config_.selects.size() && config_.selects[next_select_].t_ns <= t_ns) {
    publish(arbiter_.select(config_.selects[next_select_++].order, 0));
  }
}

void PlantNode::open_period(std::uint64_t k, std::int64_t t_ns, bool wait_for_all,
                            bool close_on_answer, Clock::time_point until, Clock::time_point due) {
  k_ = k;
  period_ = {true, k, t_ns, wait_for_all, close_on_answer, false, until, due};
  reading_ = backend_->read(k, t_ns);
  sensors_sample_ = dds::to_msg(reading_, backend_->truth());
  sensors_written_ns_ = service::hop_clock_ns();
  sensors_sample_.written_ns(sensors_written_ns_);
  sensors_.write(sensors_sample_);
  sensors_written_ = Clock::now();
  writers_.opened(k, sensors_written_ns_);
  if (due != Clock::time_point{}) ledger_.opened(k, hop_ns(due), sensors_written_ns_);
}

void PlantNode::open_lockstep(std::uint64_t k) {
  arbiter_.begin_period(k);
  const std::int64_t t_ns = static_cast<std::int64_t>(k) * config_.timing.period_ns;
  apply_scripted_selects(t_ns);
  // The first period also covers the controllers' own start; later ones get step_timeout.
  const double timeout_s = k == 0 ? config_.start_timeout_s : config_.step_timeout_s;
  open_period(k, t_ns, true, true, after_s(timeout_s));
}

// Whether the open period has what it waits for. The first answer of the one in charge ends
// the loop's latency, measured here, where it is taken.
bool PlantNode::period_answered() {
  if (!period_.measured && arbiter_.ready_active(period_.k)) {
    latency_ns_.push_back(
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - sensors_written_)
            .count());
    period_.measured = true;
  }
  if (period_.wait_for_all ? arbiter_.ready(period_.k) : period_.measured) return true;
  // With no controller left there is nobody to wait for: the safe output holds.
  return arbiter_.order().empty();
}

// Ends the open period: its decision reaches the motors; reporting it is the caller's.
loop::Decision PlantNode::actuate_lockstep(bool passed) {
  period_.open = false;
  if (passed) ++missed_steps_;
  loop::Decision d = arbiter_.decide(period_.k, passed);
  backend_->write(d.u_v);
  k_ = period_.k + 1;
  return d;
}

// The open period's decision (loop/arbiter.h, "Real time"): when the plant checked it, against
// when the check was due, goes into the ledger first, so a check the plant made late blames
// nobody.
void PlantNode::close_realtime() {
  period_.open = false;
  const std::int64_t now_ns = service::hop_clock_ns();
  ledger_.checked(period_.k, hop_ns(period_.until), now_ns);
  const SensorReading& r = reading_;
  const bool may_return = auto_return_.allows(
      r.pitch_rad, r.has_gyro ? r.gyro_rad_s.y() : std::nan(""),
      r.has_gyro ? yaw_rate_from_gyro_rad_s(r.gyro_rad_s, r.pitch_rad) : std::nan(""));
  apply(period_.k, period_.t_ns, arbiter_.decide_realtime(period_.k, now_ns, ledger_, may_return));
}

bool PlantNode::wait_period(Lock& lock, Clock::duration resend_every) {
  const bool resend = resend_every > Clock::duration::zero();
  auto next_resend = sensors_written_ + resend_every;
  fdds::ConditionSeq active;
  for (;;) {
    if (listener_error_) std::rethrow_exception(listener_error_);
    // Every condition on the waitset is taken here: one left triggered (the recorder's
    // progress reports, say) would turn the wait below into a busy loop.
    service::Notify::instance().loop(true, "");
    wake_main_.set_trigger_value(false);
    take_peers();
    take_selects();
    if (!period_.open || period_answered()) return false;
    if (service::StopSignal::instance().requested()) return true;
    const auto now = Clock::now();
    if (period_.until <= now) return true;
    // Best effort (real time): a controller's reader may have lost the first sample; say it
    // again until it is answered.
    if (resend && now >= next_resend) {
      sensors_.write(sensors_sample_);
      next_resend = now + resend_every;
    }
    // At least every 200 ms a turn, so the watchdog hears from us while the first period
    // waits for the controllers' start (up to --start-timeout).
    const auto wake =
        std::min({period_.until, resend ? next_resend : period_.until, now + kLongestWait});
    lock.unlock();
    waitset_.wait(active, to_duration(wake - now));
    lock.lock();
  }
}

// Before the main thread takes mutex_: the listener may run at once (a command from a stranger
// can come any time), and it takes mutex_ under Fast DDS's own locks.
void PlantNode::listen_for_commands() {
  commands_.on_data([this] { on_commands(); });
}

// Fast DDS's receive thread, as commands land (Reader::on_data). A period answered is closed
// here and, in lockstep, the next one opened when nothing needs waiting for, so a period
// costs one wake-up of this process, not two. What must wait (the recorder, the end, a stop)
// is handed to the main thread.
void PlantNode::on_commands() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (listener_error_) return;
  try {
    on_commands_locked();
  } catch (...) {
    // The main thread rethrows it: the backend goes safe on its way out (run()).
    listener_error_ = std::current_exception();
    wake_main_.set_trigger_value(true);
  }
}

void PlantNode::on_commands_locked() {
  take_commands(k_);
  if (!period_.open || !period_answered()) return;
  if (!period_.close_on_answer) {
    wake_main_.set_trigger_value(true);
    return;
  }
  if (config_.timing.mode != dds::TimingMode::kLockstep) {
    close_realtime();  // the main thread opens the next period on its clock
    return;
  }
  const std::uint64_t k = period_.k;
  const std::int64_t t_ns = period_.t_ns;
  const loop::Decision d = actuate_lockstep(false);
  take_peers();
  const bool go_on =
      k_ < config_.steps && recorder_.may_begin(k_) && !service::StopSignal::instance().requested();
  // The next sensors go out before this period's report, which only the recorder and the
  // watch read: the report is off the loop's path. A period with events reports first, so
  // the events keep their order.
  if (go_on && d.events.empty()) {
    open_lockstep(k_);
    report(k, t_ns, d);
    return;
  }
  report(k, t_ns, d);
  if (go_on)
    open_lockstep(k_);
  else
    wake_main_.set_trigger_value(true);
}

bool PlantNode::run_lockstep() {
  listen_for_commands();
  Lock lock(mutex_);
  while (k_ < config_.steps) {
    if (!period_.open) {
      if (!wait_for_recorder(lock, k_)) {
        publish_status(msg::PLANT_FAILED, loop::LoopEvent::at(loop::EventKind::kStopped, k_,
                                                              loop::EventReason::kRecorderSilent));
        return false;
      }
      open_lockstep(k_);
    }
    const bool passed = wait_period(lock);
    if (service::StopSignal::instance().requested()) return false;
    if (period_.open) report(period_.k, period_.t_ns, actuate_lockstep(passed));
  }
  return true;
}

// Real time: the plant ticks on its own clock. Each period it publishes the sensors, gives the
// controller in charge until 80% of the period to answer, and applies the newest command of
// the one in charge; a command older than deadline_periods fails it over.
bool PlantNode::run_realtime() {
  const auto period = std::chrono::nanoseconds(config_.timing.period_ns);
  listen_for_commands();
  Lock lock(mutex_);
  // The first period is a handshake, as in lockstep: every controller is up and answering.
  arbiter_.begin_period(0);
  open_period(0, 0, true, false, after_s(config_.start_timeout_s));
  const bool passed = wait_period(lock, std::chrono::milliseconds(50));
  if (service::StopSignal::instance().requested()) return false;
  if (passed && !arbiter_.ready_active(0)) {
    spdlog::error("the controller in charge did not answer the first period");
    return false;
  }
  // A shadow that never answered is said and no longer waited for, as in lockstep.
  period_.open = false;
  apply(0, 0, arbiter_.decide(0, passed));
  auto tick = Clock::now() + period;
  for (std::uint64_t k = 1; k < config_.steps; ++k) {
    lock.unlock();
    std::this_thread::sleep_until(tick);
    lock.lock();
    arbiter_.begin_period(k);
    const std::int64_t t_ns = static_cast<std::int64_t>(k) * config_.timing.period_ns;
    apply_scripted_selects(t_ns);
    // A plant that woke late still gives the controllers their window: its lateness is
    // no controller's deadline miss.
    open_period(k, t_ns, false, true, std::max(tick, Clock::now()) + period * 8 / 10, tick);
    wait_period(lock);
    if (service::StopSignal::instance().requested()) return false;
    if (period_.open) close_realtime();
    tick += period;
    if (Clock::now() > tick + period) {
      ++overruns_;
      tick = Clock::now() + period;  // we fell behind: drop the lost time, keep the rate
    }
  }
  return true;
}

int PlantNode::run() {
  publish_status(msg::PLANT_STARTING, loop::LoopEvent::at(loop::EventKind::kHeartbeat, 0));
  const auto started_waiting = Clock::now();
  if (!wait_for_peers()) {
    publish_status(msg::PLANT_FAILED,
                   loop::LoopEvent::at(loop::EventKind::kStopped, 0,
                                       service::StopSignal::instance().requested()
                                           ? loop::EventReason::kSignal
                                           : loop::EventReason::kPeersMissing));
    return 1;
  }
  if (config_.timing.mode == dds::TimingMode::kRealtime) {
    backend_->set_hold_limit(config_.hold_limit_s);
  }
  backend_->start();
  {
    const dds::DataSharingUse use = dds::data_sharing_use();
    spdlog::info("data sharing: reads {} writers, serves {} readers", use.writers_read,
                 use.readers_served);
  }
  spdlog::info(
      "every process matched in {:.0f} ms; running {} steps of {} ms, {} in charge, "
      "order [{}]",
      std::chrono::duration<double, std::milli>(Clock::now() - started_waiting).count(),
      config_.steps, config_.timing.period_ns / 1e6, arbiter_.active(),
      fmt::join(arbiter_.order(), ","));
  publish_status(msg::PLANT_RUNNING, loop::LoopEvent::at(loop::EventKind::kStarted, 0));
  bool ok = false;
  try {
    ok = config_.timing.mode == dds::TimingMode::kLockstep ? run_lockstep() : run_realtime();
  } catch (...) {
    commands_.stop_listening();
    backend_->safe();
    // Every process ends with the run, and the recorder says how far it got.
    publish_status(msg::PLANT_FAILED, loop::LoopEvent::at(loop::EventKind::kStopped, k_));
    status_.wait_acknowledged(1.0);
    throw;
  }
  // From here on only this thread: no command reaches the backend after it is made safe.
  commands_.stop_listening();
  backend_->safe();
  if (ok) {
    k_ = config_.steps;
    publish_status(msg::PLANT_FINISHED,
                   loop::LoopEvent::at(loop::EventKind::kFinished, config_.steps));
  } else if (mode_ != msg::PLANT_FAILED) {
    publish_status(msg::PLANT_FAILED,
                   loop::LoopEvent::at(loop::EventKind::kStopped, k_,
                                       service::StopSignal::instance().requested()
                                           ? loop::EventReason::kSignal
                                           : loop::EventReason::kNone));
  }
  // Reliable samples still in flight reach the recorder before the participant goes away.
  sensors_.wait_acknowledged(5.0);
  applied_.wait_acknowledged(5.0);
  status_.wait_acknowledged(5.0);
  if (missed_steps_ > 0) spdlog::warn("{} periods without an answer in time", missed_steps_);
  if (not_its_id_ > 0) {
    spdlog::warn("{} commands rejected: their id was not their writer's", not_its_id_);
  }
  write_latency_report();
  if (config_.timing.mode == dds::TimingMode::kRealtime) log_realtime_report();
  service::log_cpu_usage();
  return ok ? 0 : 1;
}

}  // namespace aero::plant
