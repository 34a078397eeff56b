#include "plant_node.h"

#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <set>
#include <thread>

#include "aero/service/cli.h"
#include "aero/service/run_watch.h"
#include "aero/dds/convert.h"

namespace aero::plant {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
constexpr std::uint64_t kStatusEvery = 500;

// The modes of aero/status, one definition for the plant and `aero ctl`.
using service::kFailed;
using service::kFinished;
using service::kRunning;
using service::kSafe;
using service::kStarting;

eprosima::fastrtps::Duration_t to_duration(Clock::duration d) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
  if (ns <= 0) return eprosima::fastrtps::Duration_t(0, 0);
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(ns / 1000000000),
                                        static_cast<std::uint32_t>(ns % 1000000000));
}

}  // namespace

PlantNode::PlantNode(PlantNodeConfig config, std::unique_ptr<PlantBackend> backend)
    : config_(std::move(config)),
      backend_(std::move(backend)),
      arbiter_(config_.controllers, config_.order, config_.voltage_limit_v,
               1.5 * config_.voltage_limit_v),
      participant_("aero_plant"),
      sensors_(participant_, dds::kSensorsTopic,
               dds::loop_writer_qos(config_.mode, config_.period_ns)),
      applied_(participant_, dds::kAppliedTopic,
               dds::loop_writer_qos(config_.mode, config_.period_ns)),
      status_(participant_, dds::kStatusTopic, dds::state_writer_qos(16)),
      commands_(participant_, dds::kCommandTopic,
                dds::loop_reader_qos(config_.mode, config_.period_ns)),
      select_(participant_, dds::kSelectTopic, dds::state_reader_qos(1)) {
  waitset_.attach_condition(commands_.condition());
  waitset_.attach_condition(select_.condition());
  waitset_.attach_condition(service::StopSignal::instance().condition());
}

void PlantNode::publish_status(std::uint8_t mode, std::uint64_t k, const std::string& event) {
  msg::Status s;
  s.active(arbiter_.active());
  s.mode(mode);
  s.k(k);
  std::uint32_t misses = 0;
  for (const auto& id : config_.controllers) misses += arbiter_.deadline_misses(id);
  s.deadline_misses(misses);
  s.failovers(arbiter_.failovers());
  s.event(event.substr(0, 127));
  status_.write(s);
}

// Every process of the run is there: the estimator and the recorder read the sensors, every
// controller writes commands, the controllers and the recorder read what is applied.
bool PlantNode::wait_for_peers() {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(config_.start_timeout_s));
  const int controllers = static_cast<int>(config_.controllers.size());
  while (Clock::now() < deadline && !service::StopSignal::instance().requested()) {
    if (sensors_.matched_readers() >= config_.expected_state_readers &&
        commands_.matched_writers() >= controllers &&
        applied_.matched_readers() >= controllers + 1 && status_.matched_readers() >= 1) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  spdlog::error(
      "not every process is there after {:.0f} s: aero/sensors readers {}/{} (estimator, "
      "recorder), aero/command writers {}/{} (controllers), aero/applied readers {}/{}",
      config_.start_timeout_s, sensors_.matched_readers(), config_.expected_state_readers,
      commands_.matched_writers(), controllers, applied_.matched_readers(), controllers + 1);
  return false;
}

void PlantNode::take_commands(std::uint64_t k) {
  commands_.take_all([&](const msg::Command& c, const fdds::SampleInfo&) {
    const std::string id = c.controller_id().to_string();
    if (!arbiter_.offer(id, c.k(), dds::voltages(c))) {
      if (rogue_commands_++ == 0) {
        spdlog::warn("ignoring commands from unknown controller '{}' (reported once)", id);
        publish_status(kRunning, k, "ignored commands from unknown controller " + id);
      }
    }
  });
}

void PlantNode::take_selects(std::uint64_t k) {
  select_.take_all([&](const msg::Select& s, const fdds::SampleInfo&) {
    std::string why;
    std::vector<std::string> order;
    for (const auto& id : s.order()) order.push_back(id.to_string());
    if (arbiter_.select(order, &why)) {
      spdlog::info("select: now in charge: {}", arbiter_.active());
      publish_status(kRunning, k, "select: in charge " + arbiter_.active());
    } else {
      spdlog::warn("select refused: {}", why);
      publish_status(kRunning, k, "select refused: " + why);
    }
  });
}

void PlantNode::apply(std::uint64_t k, std::int64_t t_ns, const Decision& d) {
  backend_->write(d.u_v);
  msg::Applied a;
  a.k(k);
  a.t_ns(t_ns);
  a.controller_id(d.from);
  a.v0_v(d.u_v[kV0]);
  a.v1_v(d.u_v[kV1]);
  a.saturated(d.saturated);
  a.mode(d.from.empty() ? kSafe : kRunning);
  applied_.write(a);
  for (const auto& e : d.events) {
    spdlog::warn("t={:.3f}s {}", t_ns * 1e-9, e);
    publish_status(d.from.empty() ? kSafe : kRunning, k, e);
  }
  // A heartbeat of the run's status once per second of plant time, for `aero ctl status`.
  if (d.events.empty() && k % kStatusEvery == 0) {
    publish_status(d.from.empty() ? kSafe : kRunning, k,
                   d.from.empty() ? "safe output" : "running");
  }
}

void PlantNode::apply_scripted_selects(std::int64_t t_ns) {
  while (next_select_ < config_.selects.size() && config_.selects[next_select_].t_ns <= t_ns) {
    const auto& sel = config_.selects[next_select_++];
    std::string why;
    if (arbiter_.select(sel.order, &why)) {
      spdlog::info("t={:.3f}s scripted select: now in charge: {}", t_ns * 1e-9, arbiter_.active());
      publish_status(kRunning, t_ns / config_.period_ns,
                     "select (scripted): in charge " + arbiter_.active());
    } else {
      spdlog::warn("scripted select refused: {}", why);
    }
  }
}

bool PlantNode::exchange(std::uint64_t k, std::int64_t t_ns, Clock::time_point until,
                         bool wait_for_all, Clock::duration resend_every) {
  const msg::Sensors sample = dds::to_msg(backend_->read(k, t_ns), backend_->truth());
  sensors_.write(sample);
  sensors_written_ = Clock::now();
  const bool resend = resend_every > Clock::duration::zero();
  auto next_resend = resend ? sensors_written_ + resend_every : until;
  fdds::ConditionSeq active;
  bool measured = false;
  for (;;) {
    take_selects(k);
    take_commands(k);
    if (!measured && !arbiter_.active().empty() && arbiter_.ready_active(k)) {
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
    // Best effort (real time): the first sample can go out before the reader has matched
    // us; say it again until it is answered.
    if (resend && now >= next_resend) {
      sensors_.write(sample);
      next_resend = now + resend_every;
    }
    waitset_.wait(active, to_duration(std::min(until, next_resend) - now));
  }
}

bool PlantNode::run_lockstep() {
  for (std::uint64_t k = 0; k < config_.steps; ++k) {
    const std::int64_t t_ns = static_cast<std::int64_t>(k) * config_.period_ns;
    apply_scripted_selects(t_ns);
    // The first period also covers the processes' own start; later ones get step_timeout.
    const double timeout_s = k == 0 ? config_.start_timeout_s : config_.step_timeout_s;
    const bool passed = exchange(k, t_ns,
                                 Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                    std::chrono::duration<double>(timeout_s)),
                                 true);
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
  const auto period = std::chrono::nanoseconds(config_.period_ns);
  // The first period is a handshake, as in lockstep: every controller is up and answering.
  if (exchange(0, 0,
               Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(config_.start_timeout_s)),
               true, std::chrono::milliseconds(50))) {
    spdlog::error("the controllers did not answer the first period");
    return false;
  }
  apply(0, 0, arbiter_.decide(0, false));
  auto tick = Clock::now() + period;
  for (std::uint64_t k = 1; k < config_.steps; ++k) {
    std::this_thread::sleep_until(tick);
    const std::int64_t t_ns = static_cast<std::int64_t>(k) * config_.period_ns;
    apply_scripted_selects(t_ns);
    // A plant that woke late still gives the controllers their window: its lateness is
    // no controller's deadline miss.
    exchange(k, t_ns, std::max(tick, Clock::now()) + period * 8 / 10, false);
    if (service::StopSignal::instance().requested()) return false;
    apply(k, t_ns, arbiter_.decide_latest(k, config_.deadline_periods - 1));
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
  if (config_.latency_out.empty()) return;
  std::ofstream out(config_.latency_out);
  // `periods`: those the one in charge answered within their window, of `run_periods`.
  out << "{\"periods\":" << v.size() << ",\"run_periods\":" << config_.steps
      << ",\"p50_us\":" << pct(0.5) << ",\"p99_us\":" << pct(0.99)
      << ",\"max_us\":" << v.back() * 1e-3 << ",\"overruns\":" << overruns_
      << ",\"missed_steps\":" << missed_steps_ << "}\n";
}

int PlantNode::run() {
  publish_status(kStarting, 0, "starting " + backend_->name());
  if (!wait_for_peers()) {
    publish_status(kFailed, 0, "peers missing at start");
    return 1;
  }
  backend_->start();
  spdlog::info("running {} steps of {} ms, {} in charge, order [{}]", config_.steps,
               config_.period_ns / 1e6, arbiter_.active(), fmt::join(arbiter_.order(), ","));
  publish_status(kRunning, 0, "running");
  bool ok = false;
  try {
    ok = config_.mode == dds::TimingMode::kLockstep ? run_lockstep() : run_realtime();
  } catch (...) {
    backend_->safe();
    throw;
  }
  backend_->safe();
  publish_status(ok ? kFinished : kFailed, config_.steps,
                 ok ? "finished" : "stopped before the end");
  // Reliable samples still in flight reach the recorder before the participant goes away.
  sensors_.raw()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
  applied_.raw()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
  status_.raw()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
  if (missed_steps_ > 0) spdlog::warn("{} periods without an answer in time", missed_steps_);
  write_latency_report();
  service::log_cpu_usage();
  return ok ? 0 : 1;
}

}  // namespace aero::plant
