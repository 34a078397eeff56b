#include "plant_node.h"

#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <fstream>
#include <thread>

#include "aero/dds/convert.h"
#include "aero/loop/command_authority.h"
#include "aero/service/cli.h"
#include "aero/service/hop_clock.h"
#include "aero/service/notify.h"

namespace aero::plant {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
constexpr std::uint64_t kHeartbeatEvery = 500;  // periods between status heartbeats
constexpr Clock::duration kLongestWait = std::chrono::milliseconds(200);  // see exchange()

eprosima::fastrtps::Duration_t to_duration(Clock::duration d) {
  return dds::to_duration(std::chrono::duration<double>(d).count());
}

Clock::time_point after_s(double seconds) {
  return Clock::now() +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

loop::ArbiterConfig arbiter_config(const PlantNodeConfig& c) {
  loop::ArbiterConfig a;
  a.known = c.controllers;
  a.order = c.order;
  a.limit_v = c.voltage_limit_v;
  a.out_of_range_v = 1.5 * c.voltage_limit_v;
  a.window_periods = c.timing.mode == dds::TimingMode::kRealtime
                         ? std::max<std::uint64_t>(c.deadline_periods, 1) - 1
                         : 0;
  return a;
}

loop::LoopEvent event_of(loop::EventKind kind, std::uint64_t k,
                         loop::EventReason reason = loop::EventReason::kNone) {
  loop::LoopEvent e;
  e.kind = kind;
  e.k = k;
  e.reason = reason;
  return e;
}

}  // namespace

PlantNode::PlantNode(PlantNodeConfig config, std::unique_ptr<PlantBackend> backend)
    : config_(std::move(config)),
      backend_(std::move(backend)),
      arbiter_(arbiter_config(config_)),
      barrier_(loop::StartBarrier::for_loop(config_.controllers)),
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
  waitset_.attach_condition(commands_.condition());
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
                     event.kind == loop::EventKind::kStoppedAnswering;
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
bool PlantNode::wait_for_recorder(std::uint64_t k) {
  take_peers();
  if (recorder_.may_begin(k)) return true;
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
    waitset_.wait(active, dds::to_duration(0.05));
    take_peers();
  }
  return true;
}

// A command claiming an id its writer is not bound to: dropped before the arbiter sees it,
// counted, and said once per (claimed id, writer's id).
void PlantNode::reject_not_its_id(std::uint64_t k, const std::string& claimed,
                                  const std::optional<std::string>& bound) {
  ++not_its_id_;
  if (!not_its_id_said_.insert({claimed, bound.value_or("")}).second) return;
  loop::LoopEvent e = event_of(loop::EventKind::kCommandRejected, k, loop::EventReason::kNotItsId);
  e.controller = claimed;
  e.next = bound.value_or("");
  publish(e);
}

void PlantNode::take_commands(std::uint64_t k) {
  commands_.take_all([&](const msg::Command& c, const fdds::SampleInfo& info) {
    const std::string id = c.controller_id().to_string();
    const auto writer = participant_.remote_writer(dds::writer_of(info));
    const auto bound = writer ? loop::bound_controller(writer->partitions) : std::nullopt;
    if (loop::authority(bound, id) != loop::Authority::kOwn) {
      reject_not_its_id(k, id, bound);
      return;
    }
    const loop::Offer offer =
        arbiter_.offer(id, c.k(), dds::voltages(c), c.hand_over_to().to_string());
    if (offer == loop::Offer::kAccepted && c.k() == k && id == arbiter_.active() && hops_k_ != k) {
      hops_.add({sensors_written_ns_, c.sensors_taken_ns(), c.state_written_ns(),
                 c.state_taken_ns(), c.written_ns(), service::hop_clock_ns()});
      hops_k_ = k;
    }
    if (offer != loop::Offer::kUnknown && offer != loop::Offer::kFuture) return;
    // Said once per writer id; every one is counted (Arbiter::unknown_commands, future_commands).
    if (std::find(rejected_.begin(), rejected_.end(), id) != rejected_.end()) return;
    rejected_.push_back(id);
    loop::LoopEvent e =
        event_of(loop::EventKind::kCommandRejected, k,
                 offer == loop::Offer::kUnknown ? loop::EventReason::kUnknownController
                                                : loop::EventReason::kFuturePeriod);
    e.controller = id;
    e.newest_k = c.k();
    publish(e);
  });
}

void PlantNode::take_selects() {
  select_.take_all([&](const msg::Select& s, const fdds::SampleInfo&) {
    std::vector<std::string> order;
    for (const auto& id : s.order()) order.push_back(id.to_string());
    publish(arbiter_.select(order, s.request_id()));
  });
}

void PlantNode::apply(std::uint64_t k, std::int64_t t_ns, const loop::Decision& d) {
  backend_->write(d.u_v);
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
    publish(event_of(loop::EventKind::kHeartbeat, k));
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

bool PlantNode::exchange(std::uint64_t k, std::int64_t t_ns, Clock::time_point until,
                         bool wait_for_all, Clock::duration resend_every) {
  msg::Sensors sample = dds::to_msg(backend_->read(k, t_ns), backend_->truth());
  sensors_written_ns_ = service::hop_clock_ns();
  sample.written_ns(sensors_written_ns_);
  sensors_.write(sample);
  sensors_written_ = Clock::now();
  const bool resend = resend_every > Clock::duration::zero();
  auto next_resend = resend ? sensors_written_ + resend_every : until;
  fdds::ConditionSeq active;
  bool measured = false;
  for (;;) {
    // Every condition on the waitset is taken here: one left triggered (the recorder's
    // progress reports, say) would turn the wait below into a busy loop.
    service::Notify::instance().loop(true, "");
    take_peers();
    take_selects();
    take_commands(k);
    if (!measured && arbiter_.ready_active(k)) {
      latency_ns_.push_back(
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - sensors_written_)
              .count());
      measured = true;
    }
    if (wait_for_all ? arbiter_.ready(k) : measured) return false;
    // With no controller left there is nobody to wait for: the safe output holds.
    if (arbiter_.order().empty()) return false;
    if (service::StopSignal::instance().requested()) return true;
    const auto now = Clock::now();
    if (until <= now) return true;
    // Best effort (real time): a controller's reader may have lost the first sample; say it
    // again until it is answered.
    if (resend && now >= next_resend) {
      sensors_.write(sample);
      next_resend = now + resend_every;
    }
    // At least every 200 ms a turn, so the watchdog hears from us while the first period
    // waits for the controllers' start (up to --start-timeout).
    waitset_.wait(active, to_duration(std::min({until, next_resend, now + kLongestWait}) - now));
  }
}

bool PlantNode::run_lockstep() {
  for (std::uint64_t k = 0; k < config_.steps; ++k) {
    k_ = k;
    arbiter_.begin_period(k);
    if (!wait_for_recorder(k)) {
      publish_status(msg::PLANT_FAILED,
                     event_of(loop::EventKind::kStopped, k, loop::EventReason::kRecorderSilent));
      return false;
    }
    const std::int64_t t_ns = static_cast<std::int64_t>(k) * config_.timing.period_ns;
    apply_scripted_selects(t_ns);
    // The first period also covers the controllers' own start; later ones get step_timeout.
    const double timeout_s = k == 0 ? config_.start_timeout_s : config_.step_timeout_s;
    const bool passed = exchange(k, t_ns, after_s(timeout_s), true);
    if (service::StopSignal::instance().requested()) return false;
    if (passed) ++missed_steps_;
    apply(k, t_ns, arbiter_.decide(k, passed));
  }
  return true;
}

// Real time: the plant ticks on its own clock. Each period it publishes the sensors, gives the
// controller in charge until 80% of the period to answer, and applies the newest command of
// the one in charge; a command older than deadline_periods fails it over.
bool PlantNode::run_realtime() {
  const auto period = std::chrono::nanoseconds(config_.timing.period_ns);
  // The first period is a handshake, as in lockstep: every controller is up and answering.
  arbiter_.begin_period(0);
  const bool passed =
      exchange(0, 0, after_s(config_.start_timeout_s), true, std::chrono::milliseconds(50));
  if (service::StopSignal::instance().requested()) return false;
  if (passed && !arbiter_.ready_active(0)) {
    spdlog::error("the controller in charge did not answer the first period");
    return false;
  }
  // A shadow that never answered is said and no longer waited for, as in lockstep.
  apply(0, 0, arbiter_.decide(0, passed));
  auto tick = Clock::now() + period;
  for (std::uint64_t k = 1; k < config_.steps; ++k) {
    k_ = k;
    std::this_thread::sleep_until(tick);
    arbiter_.begin_period(k);
    const std::int64_t t_ns = static_cast<std::int64_t>(k) * config_.timing.period_ns;
    apply_scripted_selects(t_ns);
    // A plant that woke late still gives the controllers their window: its lateness is
    // no controller's deadline miss.
    exchange(k, t_ns, std::max(tick, Clock::now()) + period * 8 / 10, false);
    if (service::StopSignal::instance().requested()) return false;
    apply(k, t_ns, arbiter_.decide_latest(k));
    tick += period;
    if (Clock::now() > tick + period) {
      ++overruns_;
      tick = Clock::now() + period;  // we fell behind: drop the lost time, keep the rate
    }
  }
  return true;
}

void PlantNode::write_latency_report() const {
  if (latency_ns_.empty()) return;
  std::vector<std::int64_t> v = latency_ns_;
  std::sort(v.begin(), v.end());
  const auto pct = [&](double p) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))] * 1e-3;
  };
  spdlog::info(
      "loop latency sensors->command: p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us over "
      "{} periods; {} overruns",
      pct(0.5), pct(0.99), v.back() * 1e-3, v.size(), overruns_);
  if (hops_.periods() > 0) spdlog::info("per hop (p50 / p99): {}", hops_.line());
  if (config_.latency_out.empty()) return;
  std::ofstream out(config_.latency_out);
  // `periods`: those the one in charge answered within their window, of `run_periods`.
  out << "{\"periods\":" << v.size() << ",\"run_periods\":" << config_.steps
      << ",\"p50_us\":" << pct(0.5) << ",\"p99_us\":" << pct(0.99)
      << ",\"max_us\":" << v.back() * 1e-3 << ",\"overruns\":" << overruns_
      << ",\"missed_steps\":" << missed_steps_ << ",\"hops_us\":" << hops_.json() << "}\n";
}

int PlantNode::run() {
  publish_status(msg::PLANT_STARTING, event_of(loop::EventKind::kHeartbeat, 0));
  const auto started_waiting = Clock::now();
  if (!wait_for_peers()) {
    publish_status(msg::PLANT_FAILED, event_of(loop::EventKind::kStopped, 0,
                                               service::StopSignal::instance().requested()
                                                   ? loop::EventReason::kSignal
                                                   : loop::EventReason::kPeersMissing));
    return 1;
  }
  backend_->start();
  spdlog::info(
      "every process matched in {:.0f} ms; running {} steps of {} ms, {} in charge, "
      "order [{}]",
      std::chrono::duration<double, std::milli>(Clock::now() - started_waiting).count(),
      config_.steps, config_.timing.period_ns / 1e6, arbiter_.active(),
      fmt::join(arbiter_.order(), ","));
  publish_status(msg::PLANT_RUNNING, event_of(loop::EventKind::kStarted, 0));
  bool ok = false;
  try {
    ok = config_.timing.mode == dds::TimingMode::kLockstep ? run_lockstep() : run_realtime();
  } catch (...) {
    backend_->safe();
    // Every process ends with the run, and the recorder says how far it got.
    publish_status(msg::PLANT_FAILED, event_of(loop::EventKind::kStopped, k_));
    status_.wait_acknowledged(1.0);
    throw;
  }
  backend_->safe();
  if (ok) {
    k_ = config_.steps;
    publish_status(msg::PLANT_FINISHED, event_of(loop::EventKind::kFinished, config_.steps));
  } else if (mode_ != msg::PLANT_FAILED) {
    publish_status(msg::PLANT_FAILED, event_of(loop::EventKind::kStopped, k_,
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
  service::log_cpu_usage();
  return ok ? 0 : 1;
}

}  // namespace aero::plant
