#include "recorder_node.h"

#include <fmt/ranges.h>
#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "aero/service/cli.h"
#include "aero/config/plant_loader.h"
#include "aero/config/controller_loader.h"
#include "aero/dds/convert.h"
#include "aero/sim/shadow_predictor.h"

namespace aero::recorder {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using Duration = eprosima::fastrtps::Duration_t;

template <class T, class PST>
std::string cdr_of(const T& sample) {
  PST type;
  T copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  type.serialize(&copy, &payload);
  return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

RecorderNode::RecorderNode(RecorderConfig config)
    : config_(std::move(config)),
      participant_("aero_recorder"),
      sensors_(participant_, dds::kSensorsTopic,
               dds::recorder_reader_qos(config_.mode, config_.scenario.period_ns())),
      state_(participant_, dds::kStateTopic,
             dds::recorder_reader_qos(config_.mode, config_.scenario.period_ns())),
      command_(participant_, dds::kCommandTopic,
               dds::recorder_reader_qos(config_.mode, config_.scenario.period_ns())),
      applied_(participant_, dds::kAppliedTopic,
               dds::recorder_reader_qos(config_.mode, config_.scenario.period_ns())),
      setpoint_(participant_, dds::kSetpointTopic, dds::state_reader_qos(256)),
      status_(participant_, dds::kStatusTopic, dds::state_reader_qos(16)),
      select_(participant_, dds::kSelectTopic, dds::state_reader_qos(1)),
      scorer_(config_.scenario.steps(), config_.controllers) {
  for (auto* c :
       {&sensors_.condition(), &state_.condition(), &command_.condition(), &applied_.condition(),
        &setpoint_.condition(), &status_.condition(), &select_.condition()}) {
    waitset_.attach_condition(*c);
  }
  waitset_.attach_condition(service::StopSignal::instance().condition());
  log::RunHeader header;
  header.set_scenario(config_.scenario.name);
  header.set_plant(config_.plant_name);
  header.set_mode(config_.mode == dds::TimingMode::kLockstep ? "lockstep" : "realtime");
  header.set_period_s(config_.scenario.period_s);
  header.set_duration_s(config_.scenario.duration_s);
  for (const auto& c : config_.controllers) header.add_controllers(c);
  log_ = std::make_unique<log::RunLogWriter>(config_.out_dir + "/run.log", header);
}

template <class T, class PST>
void RecorderNode::record(const std::string& topic, const std::string& writer, std::uint64_t k,
                          std::int64_t t_ns, const T& sample, const T& for_digest) {
  log::Sample s;
  s.set_topic(topic);
  s.set_writer(writer);
  s.set_k(k);
  s.set_t_ns(t_ns);
  s.set_receive_wall_ns(wall_ns());
  s.set_cdr(cdr_of<T, PST>(sample));
  log_->write(s);
  log::Fnv1a64 h;
  h.add(cdr_of<T, PST>(for_digest));
  digest_entries_.push_back({topic, writer, k, h.value()});
}

// A loop sample is logged and counted once: a resend (the real-time start handshake) or a
// reader that matched its writer again, and got its history anew, must not count twice.
bool RecorderNode::first_time(const std::string& topic, const std::string& writer,
                              std::uint64_t k) {
  if (seen_[topic + '/' + writer].insert(k).second) return true;
  ++duplicates_;
  return false;
}

void RecorderNode::take_all() {
  sensors_.take_all([&](const msg::Sensors& m, const fdds::SampleInfo&) {
    if (!got_first_) {
      got_first_ = true;
      first_sample_ = Clock::now();
    }
    if (!first_time(dds::kSensorsTopic, "plant", m.k())) return;
    record<msg::Sensors, msg::SensorsPubSubType>(dds::kSensorsTopic, "plant", m.k(), m.t_ns(), m,
                                                 m);
    counts_.set_sensors(counts_.sensors() + 1);
    scorer_.add_sensors(m.k());
    if (m.has_truth()) {
      any_truth_ = true;
      scorer_.add_truth(m.k(), m.t_ns(), m.true_pitch_rad(), m.true_yaw_rad());
      Measured& ms = measured_[m.k()];
      ms.t_ns = m.t_ns();
      ms.truth = *dds::truth_of(m);
      ms.has_truth = true;
    }
  });
  state_.take_all([&](const msg::State& m, const fdds::SampleInfo&) {
    if (!first_time(dds::kStateTopic, "estimator", m.k())) return;
    record<msg::State, msg::StatePubSubType>(dds::kStateTopic, "estimator", m.k(), m.t_ns(), m, m);
    counts_.set_state(counts_.state() + 1);
    scorer_.add_state(m.k());
    measured_[m.k()].estimate = dds::state_vector(m);
    measured_[m.k()].has_estimate = true;
  });
  command_.take_all([&](const msg::Command& m, const fdds::SampleInfo&) {
    // compute_ns is a wall-clock measurement: it is logged, never part of the digest.
    msg::Command normalized = m;
    normalized.compute_ns(0);
    const std::string id = m.controller_id().to_string();
    if (!first_time(dds::kCommandTopic, id, m.k())) return;
    record<msg::Command, msg::CommandPubSubType>(dds::kCommandTopic, id, m.k(), 0, m, normalized);
    counts_.set_command(counts_.command() + 1);
    scorer_.add_command(id, m.k(), dds::voltages(m));
  });
  applied_.take_all([&](const msg::Applied& m, const fdds::SampleInfo&) {
    if (!first_time(dds::kAppliedTopic, "plant", m.k())) return;
    record<msg::Applied, msg::AppliedPubSubType>(dds::kAppliedTopic, "plant", m.k(), m.t_ns(), m,
                                                 m);
    counts_.set_applied(counts_.applied() + 1);
    scorer_.add_applied(m.k(), m.controller_id().to_string(), dds::voltages(m));
    measured_[m.k()].applied = dds::voltages(m);
    measured_[m.k()].has_applied = true;
  });
  setpoint_.take_all([&](const msg::Setpoint& m, const fdds::SampleInfo&) {
    if (!setpoints_.add(m)) return;  // a repeat, for late readers: logged once
    record<msg::Setpoint, msg::SetpointPubSubType>(dds::kSetpointTopic, "setpoint", m.index(),
                                                   m.t_from_ns(), m, m);
    counts_.set_setpoint(counts_.setpoint() + 1);
  });
  select_.take_all([&](const msg::Select& m, const fdds::SampleInfo&) {
    record<msg::Select, msg::SelectPubSubType>(dds::kSelectTopic, "operator", 0, 0, m, m);
  });
  status_.take_all([&](const msg::Status& m, const fdds::SampleInfo&) {
    record<msg::Status, msg::StatusPubSubType>(dds::kStatusTopic, "plant", m.k(), 0, m, m);
    const std::string event = m.event().to_string();
    if (event.rfind("failover", 0) == 0 || event.rfind("select", 0) == 0 ||
        event.rfind("ignored", 0) == 0) {
      events_.push_back("k=" + std::to_string(m.k()) + ": " + event);
    }
    failovers_ = m.failovers();
    last_active_ = m.active().to_string();
    if (m.mode() == service::kFinished || m.mode() == service::kFailed) {
      if (!finished_) finished_at_ = Clock::now();
      finished_ = true;
      final_k_ = m.k();
      if (m.mode() == service::kFailed) events_.push_back("plant: " + event);
    }
  });
}

bool RecorderNode::complete() const {
  const std::uint64_t steps = config_.scenario.steps();
  return counts_.sensors() >= steps && counts_.applied() >= steps && counts_.state() >= steps &&
         counts_.command() >= steps * config_.controllers.size() && setpoints_.complete();
}

report::Summary RecorderNode::summarize(const RunScore& score, double wall_s) const {
  report::Summary s;
  s.set_scenario(config_.scenario.name);
  s.set_plant(config_.plant_name);
  s.set_mode(config_.mode == dds::TimingMode::kLockstep ? "lockstep" : "realtime");
  s.set_duration_s(config_.scenario.duration_s);
  s.set_period_s(config_.scenario.period_s);
  s.set_estimator(config_.estimator_name);
  s.set_steps(final_k_);
  *s.mutable_samples() = counts_;
  s.set_lost_samples(static_cast<std::uint32_t>(score.lost()));
  s.set_wall_s(wall_s);
  s.set_log(config_.out_dir + "/run.log");
  s.set_failovers(static_cast<std::uint32_t>(failovers_));
  s.set_max_abs_pitch_deg(rad_to_deg(score.max_abs_pitch_rad));
  if (score.performance_index) s.set_pi(*score.performance_index);
  for (const auto& e : events_) s.add_events(e);
  for (const auto& [id, c] : score.controllers) {
    report::ControllerSummary& cs = (*s.mutable_controllers())[id];
    const bool active = id == last_active_;
    cs.set_role(active ? "active" : "shadow");
    if (active && score.performance_index) cs.set_pi(*score.performance_index);
    if (!active) {
      cs.set_cmd_rms_diff(c.cmd_rms_diff_v);
      cs.set_cmd_max_diff(c.cmd_max_diff_v);
    }
    cs.set_commands(static_cast<std::uint32_t>(c.commands));
    cs.set_periods_in_charge(static_cast<std::uint32_t>(c.periods_in_charge));
  }
  // Order-free digest: what the samples say, sorted by (topic, writer, k).
  auto entries = digest_entries_;
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    return std::tie(a.topic, a.writer, a.k, a.hash) < std::tie(b.topic, b.writer, b.k, b.hash);
  });
  log::Fnv1a64 digest;
  for (const auto& e : entries) {
    digest.add(e.topic);
    digest.add(e.writer);
    digest.add_u64(e.k);
    digest.add_u64(e.hash);
  }
  s.set_digest(digest.hex());
  // On a real rig there is no true state to score: complete is enough.
  const bool ok = setpoints_.complete() && score.lost() == 0 && finished_ &&
                  final_k_ == config_.scenario.steps() && score.safe_periods == 0 &&
                  (score.performance_index.has_value() || !any_truth_);
  s.set_ok(ok);
  return s;
}

void RecorderNode::predict_shadows(report::Summary& summary) const {
  if (config_.controller_configs.size() != config_.controllers.size() ||
      config_.plant_path.empty()) {
    return;
  }
  std::shared_ptr<const PlantModel> model;
  try {
    model = config::load_plant(config_.plant_path).model;
  } catch (const std::exception& e) {
    spdlog::warn("no shadow prediction: {}", e.what());
    return;
  }
  const SetpointSchedule schedule(setpoints_.steps());
  for (std::size_t i = 0; i < config_.controllers.size(); ++i) {
    auto& cs = (*summary.mutable_controllers())[config_.controllers[i]];
    if (cs.role() != "shadow") continue;
    try {
      auto controller = make_controller(load_controller_config(config_.controller_configs[i]),
                                        config_.config_dir);
      ShadowPredictorConfig pc;
      pc.period_s = config_.scenario.period_s;
      ShadowPredictor predictor(std::move(controller), model, schedule, pc);
      InputVector applied_prev = InputVector::Zero();
      for (const auto& [k, m] : measured_) {
        if (!m.has_estimate) continue;  // the shadow had no state that period either
        predictor.observe(k, m.t_ns, m.estimate, m.has_truth ? m.truth : m.estimate, applied_prev);
        if (m.has_applied) applied_prev = m.applied;
      }
      cs.set_predicted_pi(predictor.predicted_pi());
    } catch (const std::exception& e) {
      spdlog::warn("no shadow prediction for {}: {}", config_.controllers[i], e.what());
    }
  }
}

int RecorderNode::run() {
  fdds::ConditionSeq active;
  while (!service::StopSignal::instance().requested()) {
    waitset_.wait(active, Duration(0, 100000000));
    take_all();
    if (finished_ && complete()) break;
    if (finished_ &&
        Clock::now() - finished_at_ > std::chrono::duration<double>(config_.drain_timeout_s)) {
      spdlog::warn("samples still missing {:.0f} s after the end of the run",
                   config_.drain_timeout_s);
      break;
    }
  }
  take_all();
  log_->flush();
  const double wall_s =
      got_first_
          ? std::chrono::duration<double>((finished_ ? finished_at_ : Clock::now()) - first_sample_)
                .count()
          : 0.0;
  const RunScore score =
      scorer_.score(SetpointSchedule(setpoints_.steps()), config_.scenario.period_s);
  report::Summary summary = summarize(score, wall_s);
  predict_shadows(summary);
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  google::protobuf::util::MessageToJsonString(summary, &json, options);
  std::ofstream(config_.out_dir + "/summary.json") << json;
  if (score.lost() > 0) {
    std::vector<std::string> by_controller;  // whose commands: a killed writer's last ones
    for (const auto& [id, n] : score.missing_commands) {  // can never be repaired
      if (n > 0) by_controller.push_back(fmt::format("{} {}", id, n));
    }
    spdlog::error(
        "lost samples: sensors {}, state {}, applied {}, commands {} ({})", score.missing_sensors,
        score.missing_state, score.missing_applied,
        score.lost() - score.missing_sensors - score.missing_state - score.missing_applied,
        fmt::join(by_controller, ", "));
  }
  if (duplicates_ > 0) spdlog::warn("{} repeated loop samples, logged once", duplicates_);
  if (!setpoints_.complete()) {
    spdlog::error(
        "the setpoint schedule did not come ({} of {} steps): the index has nothing "
        "to be scored against",
        setpoints_.size(), setpoints_.expected());
  }
  if (score.safe_periods > 0) {
    spdlog::warn("{} periods ran on the safe output (no controller in charge)", score.safe_periods);
  }
  // The short table.
  std::printf("\n%-12s %-8s %-12s %12s %10s %10s\n", "controller", "role", "in charge",
              "PI [rad^2 s]", "rms diff V", "commands");
  // A shadow's PI in parentheses is predicted (closed loop on the model from the measured state).
  for (const auto& id : config_.controllers) {  // in the order the run was given
    const auto found = summary.controllers().find(id);
    if (found == summary.controllers().end()) continue;
    const auto& c = found->second;
    std::printf(
        "%-12s %-8s %-12u %12s %10s %10u\n", id.c_str(), c.role().c_str(), c.periods_in_charge(),
        c.has_pi()             ? fmt::format("{:.4f}", c.pi()).c_str()
        : c.has_predicted_pi() ? fmt::format("({:.4f})", c.predicted_pi()).c_str()
                               : "-",
        c.has_cmd_rms_diff() ? fmt::format("{:.3f}", c.cmd_rms_diff()).c_str() : "-", c.commands());
  }
  if (config_.controllers.size() > 1) {
    std::printf("(PI): predicted for a shadow, on the model from the measured state\n");
  }
  std::printf(
      "\nscenario %s, plant %s, %s, %.1f s at %.0f Hz: %llu periods, lost %u, failovers %u, "
      "max |pitch| %.1f deg, wall %.2f s (%.1fx real time)\ndigest %s  %s\n",
      summary.scenario().c_str(), summary.plant().c_str(), summary.mode().c_str(),
      summary.duration_s(), 1.0 / summary.period_s(),
      static_cast<unsigned long long>(summary.steps()), summary.lost_samples(), summary.failovers(),
      summary.max_abs_pitch_deg(), wall_s, wall_s > 0 ? summary.duration_s() / wall_s : 0.0,
      summary.digest().c_str(), summary.ok() ? "OK" : "INCOMPLETE");
  std::fflush(stdout);
  service::log_cpu_usage();
  return summary.ok() ? 0 : 1;
}

}  // namespace aero::recorder
