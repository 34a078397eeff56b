#include "recorder_node.h"

#include <spdlog/spdlog.h>

#include <fstream>

#include "aero/dds/convert.h"
#include "aero/report/json.h"
#include "aero/scoring/run_summary.h"
#include "aero/service/lifecycle.h"
#include "aero/service/notify.h"
#include "aero/service/shadow_prediction.h"

namespace aero::recorder {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

template <class Topic>
std::string cdr_of(const typename Topic::Type& sample) {
  typename Topic::PubSub type;
  auto copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  type.serialize(&copy, &payload);
  return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}

// The writer's identity as 16 raw bytes (its GUID): cheap per sample, unique per writer.
std::string writer_key(const loop::WriterId& w) {
  return std::string(reinterpret_cast<const char*>(w.data()), w.size());
}
std::string writer_guid(const fdds::SampleInfo& info) { return writer_key(dds::writer_of(info)); }

std::uint64_t sequence_of(const fdds::SampleInfo& info) {
  return static_cast<std::uint64_t>(info.sample_identity.sequence_number().to64long());
}

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// How long the samples wait in the readers' history between two batches. Lockstep: the plant
// may run kRecorderWindow periods ahead, and at 8000 periods/s 2 ms is 16 of them. Real time:
// 5 ms is 5 periods at 1 kHz against a history of kRecorderDepth.
eprosima::fastrtps::Duration_t poll_period(dds::TimingMode m) {
  return eprosima::fastrtps::Duration_t(0,
                                        m == dds::TimingMode::kLockstep ? 2'000'000u : 5'000'000u);
}

const char* mode_name(dds::TimingMode m) {
  return m == dds::TimingMode::kLockstep ? "lockstep" : "realtime";
}

}  // namespace

RecorderNode::RecorderNode(RecorderConfig config)
    : config_(std::move(config)),
      timing_{config_.mode, config_.scenario.period_ns()},
      participant_("aero_recorder"),
      observer_(participant_, timing_, dds::ReaderRole::kRecorder, config_.scenario.steps()),
      peers_(participant_, "recorder", msg::ROLE_RECORDER),
      scorer_(config_.scenario.steps(), config_.controllers) {
  peers_.watch(observer_.sensors());
  peers_.watch(observer_.state());
  peers_.watch(observer_.command());
  peers_.watch(observer_.applied());
  peers_.watch(observer_.setpoint());
  peers_.watch(observer_.status());
  set_handlers();
  // The loop's streams are not waited on: the recorder takes them in batches every poll
  // period (a wake-up per sample, seven a period, was most of its cost). The run's status
  // still wakes it, so it sees the end at once.
  waitset_.attach_condition(observer_.status().condition());
  waitset_.attach_condition(service::StopSignal::instance().condition());
  log::RunHeader header;
  header.set_scenario(config_.scenario.name);
  header.set_plant(config_.plant_name);
  header.set_mode(mode_name(config_.mode));
  header.set_period_s(config_.scenario.period_s);
  header.set_duration_s(config_.scenario.duration_s);
  for (const auto& c : config_.controllers) header.add_controllers(c);
  log_ = std::make_unique<log::RunLogWriter>(config_.out_dir + "/run.log", header);
}

template <class Topic>
void RecorderNode::record(const std::string& writer, std::uint64_t k, std::int64_t t_ns,
                          const typename Topic::Type& sample,
                          const typename Topic::Type& for_digest) {
  log::Sample s;
  s.set_topic(Topic::kName);
  s.set_writer(writer);
  s.set_k(k);
  s.set_t_ns(t_ns);
  s.set_receive_wall_ns(wall_ns());
  s.set_cdr(cdr_of<Topic>(sample));
  log_->write(s);
  // Most samples are digested as they are: serialise once (this runs for every sample).
  digest_.add(Topic::kName, writer, k,
              &for_digest == &sample ? s.cdr() : cdr_of<Topic>(for_digest));
}

void RecorderNode::take_status(const msg::Status& m) {
  record<dds::StatusTopic>("plant", m.k(), 0, m, m);
  const loop::LoopEvent e = dds::from_msg(m.event());
  if (loop::is_notable(e.kind) && e.kind != loop::EventKind::kFinished) {
    events_.push_back(loop::describe(e));
  }
  if (e.kind == loop::EventKind::kHold) {
    ++holds_;
    longest_hold_periods_ = std::max(longest_hold_periods_, e.newest_k + 1 - e.k);
    ++hold_causes_[e.reason == loop::EventReason::kNone ? "cause not known"
                                                        : loop::to_string(e.reason)];
  }
  if (e.kind == loop::EventKind::kAutoReturn) ++auto_returns_;
  if (e.kind == loop::EventKind::kSecondWriter) {
    const auto ignored = observer_.ignored_by_plant(e.controller, e.next);
    if (ignored && !ignored->second.empty()) writer_names_[ignored->first] = ignored->second;
  }
  // The plant no longer waits for a silent controller: neither does our progress.
  const bool silent =
      e.kind == loop::EventKind::kStoppedAnswering ||
      (e.kind == loop::EventKind::kFailover && (e.reason == loop::EventReason::kMissedPeriod ||
                                                e.reason == loop::EventReason::kMissedDeadline ||
                                                e.reason == loop::EventReason::kHoldLimit));
  if (silent) scorer_.mark_silent(e.controller, e.k);
  failovers_ = m.failovers();
  last_active_ = m.active().to_string();
  if (m.mode() != msg::PLANT_STARTING) started_ = true;
  if (m.mode() == msg::PLANT_FINISHED || m.mode() == msg::PLANT_FAILED) {
    if (!finished_) finished_at_ = Clock::now();
    finished_ = true;
    final_k_ = m.k();
  }
}

void RecorderNode::set_handlers() {
  const auto sent = [this](const char* topic, const std::string& writer,
                           const fdds::SampleInfo& info) {
    scorer_.sent(topic, writer, writer_guid(info), sequence_of(info));
  };
  using Info = fdds::SampleInfo;
  handlers_.sensors = [this, sent](const msg::Sensors& m, const std::string&, const Info& info) {
    sent(dds::SensorsTopic::kName, "plant", info);
    if (!got_first_) {
      got_first_ = true;
      first_sample_ = Clock::now();
    }
    if (!scorer_.add_sensors(m.k())) return;
    record<dds::SensorsTopic>("plant", m.k(), m.t_ns(), m, dds::for_digest(m));
    if (m.has_truth()) {
      any_truth_ = true;
      scorer_.add_truth(m.k(), m.t_ns(), m.true_pitch_rad(), m.true_yaw_rad());
      Measured& ms = measured_[m.k()];
      ms.t_ns = m.t_ns();
      ms.truth = *dds::truth_of(m);
      ms.has_truth = true;
    }
  };
  handlers_.state = [this, sent](const msg::State& m, const std::string&, const Info& info) {
    sent(dds::StateTopic::kName, "estimator", info);
    if (!scorer_.add_state(m.k())) return;
    record<dds::StateTopic>("estimator", m.k(), m.t_ns(), m, dds::for_digest(m));
    measured_[m.k()].estimate = dds::state_vector(m);
    measured_[m.k()].has_estimate = true;
  };
  // As the plant: a command counts only as its writer's own (loop/command_authority.h), and
  // from the first writer bound to that id (loop/command_writers.h).
  handlers_.refused_command = [this](const std::string& claimed, const std::string& bound) {
    ++refused_commands_[claimed + " <- " + bound];
  };
  handlers_.second_writer = [this](const std::string& id, const loop::WriterId& writer,
                                   const std::string& participant) {
    writer_names_[writer] = participant;
    spdlog::warn("commands for '{}' from a second writer ({}, participant '{}'): ignored", id,
                 loop::writer_hex(writer), participant);
  };
  // The plant took the other writer of `id`: what was taken from this one is not id's stream
  // (it stays in the log, as received; the id's own commands follow it there).
  handlers_.retracted = [this](const std::string& id, const loop::WriterId& writer) {
    const std::uint64_t n = scorer_.retract_commands(id, writer_key(writer));
    spdlog::warn("the plant ignores {} as '{}': its {} command(s) taken here are not scored",
                 loop::writer_hex(writer), id, n);
  };
  handlers_.command = [this, sent](const msg::Command& m, const std::string& id, const std::string&,
                                   const Info& info) {
    // A writer's samples outside the run (k = 2^62 from a second writer with a controller's
    // key) say nothing of what the run's stream lost on the way.
    if (m.k() < config_.scenario.steps()) sent(dds::CommandTopic::kName, id, info);
    if (!scorer_.add_command(id, m.k(), dds::voltages(m), writer_guid(info))) return;
    record<dds::CommandTopic>(id, m.k(), 0, m, dds::for_digest(m));
  };
  handlers_.applied = [this, sent](const msg::Applied& m, const std::string&, const Info& info) {
    sent(dds::AppliedTopic::kName, "plant", info);
    if (!scorer_.add_applied(m.k(), m.controller_id().to_string(), dds::voltages(m))) return;
    record<dds::AppliedTopic>("plant", m.k(), m.t_ns(), m, m);
    measured_[m.k()].applied = dds::voltages(m);
    measured_[m.k()].has_applied = true;
  };
  handlers_.setpoint = [this](const msg::Setpoint& m, const std::string&, const Info&) {
    if (!setpoints_.add(m)) return;  // a repeat, for late readers: logged once
    record<dds::SetpointTopic>("setpoint", m.index(), m.t_from_ns(), m, m);
  };
  handlers_.status = [this](const msg::Status& m, const std::string&, const Info&) {
    take_status(m);
  };
}

// Lockstep flow control: the plant runs at most kRecorderWindow periods ahead of what we have.
void RecorderNode::report_progress() {
  if (!started_) {
    peers_.update();
    return;
  }
  const auto through = scorer_.recorded_through();
  if (!through) return;
  if (!reported_k_ || *through >= *reported_k_ + dds::kRecorderReportEvery) {
    peers_.recorded(*through);
    reported_k_ = through;
  }
}

// Everything is in; a controller that went silent gets a short grace for what it sent last.
bool RecorderNode::complete() const {
  if (!setpoints_.complete()) return false;
  if (scorer_.complete(true)) return true;
  return scorer_.complete(false) && Clock::now() - finished_at_ > std::chrono::milliseconds(500);
}

void RecorderNode::predict_shadows(report::Summary& summary) const {
  if (config_.controller_configs.size() != config_.controllers.size() ||
      config_.plant_path.empty()) {
    return;
  }
  std::shared_ptr<const PlantModel> model;
  try {
    model = service::prediction_model(config_.plant_path);
  } catch (const std::exception& e) {
    spdlog::warn("no shadow prediction: {}", e.what());
    return;
  }
  // A prediction over part of the run is not comparable with a whole run's index: the
  // active controller's PI is not computed then either.
  std::uint64_t estimated = 0;
  for (const auto& [k, m] : measured_) estimated += m.has_estimate ? 1 : 0;
  if (estimated != config_.scenario.steps()) {
    spdlog::warn("no shadow prediction: the state of {} of {} periods is in", estimated,
                 config_.scenario.steps());
    return;
  }
  const SetpointSchedule schedule(setpoints_.steps());
  for (std::size_t i = 0; i < config_.controllers.size(); ++i) {
    auto& cs = (*summary.mutable_controllers())[config_.controllers[i]];
    if (cs.role() != "shadow") continue;
    try {
      auto predictor =
          service::make_shadow_predictor(config_.controller_configs[i], model, schedule,
                                         config_.scenario.period_s, config_.design_model);
      InputVector applied_prev = InputVector::Zero();
      for (const auto& [k, m] : measured_) {
        if (!m.has_estimate) continue;  // the shadow had no state that period either
        predictor->observe(k, m.t_ns, m.estimate, m.has_truth ? m.truth : m.estimate, applied_prev);
        if (m.has_applied) applied_prev = m.applied;
      }
      cs.set_predicted_pi(predictor->predicted_pi());
    } catch (const std::exception& e) {
      spdlog::warn("no shadow prediction for {}: {}", config_.controllers[i], e.what());
    }
  }
}

int RecorderNode::run() {
  fdds::ConditionSeq active;
  while (!service::StopSignal::instance().requested()) {
    waitset_.wait(active, started_ ? poll_period(config_.mode) : service::wait_period(false));
    take_all();
    report_progress();
    service::Notify::instance().loop(started_, "the loop runs; recording");
    if (!finished_) continue;
    if (complete()) break;
    if (Clock::now() - finished_at_ > std::chrono::duration<double>(config_.drain_timeout_s)) {
      spdlog::warn("samples still missing {:.0f} s after the end of the run",
                   config_.drain_timeout_s);
      break;
    }
  }
  take_all();
  log_->flush();
  const bool interrupted = service::StopSignal::instance().requested() && !finished_;
  RunFacts facts;
  facts.scenario = config_.scenario.name;
  facts.plant = config_.plant_name;
  facts.mode = mode_name(config_.mode);
  facts.estimator = config_.estimator_name;
  facts.log_path = config_.out_dir + "/run.log";
  facts.duration_s = config_.scenario.duration_s;
  facts.period_s = config_.scenario.period_s;
  facts.controllers = config_.controllers;
  // The plant's own count when it said the run ended; else how far its applied inputs got.
  facts.steps_applied = finished_ ? final_k_ : scorer_.periods_applied();
  facts.plant_finished = finished_ && final_k_ == config_.scenario.steps();
  facts.schedule_complete = setpoints_.complete();
  facts.has_truth = any_truth_;
  facts.last_active = last_active_;
  facts.failovers = failovers_;
  facts.events = events_;
  if (interrupted) facts.events.push_back("recorder: interrupted before the plant finished");
  facts.digest = digest_.hex();
  facts.secured = config_.secured;
  facts.refused_commands = refused_commands_;
  facts.holds = holds_;
  facts.longest_hold_periods = longest_hold_periods_;
  facts.hold_causes = hold_causes_;
  facts.auto_returns = auto_returns_;
  for (const auto& [who, n] : observer_.command_writers().ignored()) {
    facts.second_writers[who.first + " <- " + loop::writer_hex(who.second) + " (" +
                         writer_names_[who.second] + ")"] = n;
  }
  for (const dds::OneWriter* w : observer_.guards()) {
    if (w->ignored_samples() > 0) facts.ignored_samples[w->stream()] = w->ignored_samples();
  }
  facts.wall_s =
      got_first_
          ? std::chrono::duration<double>((finished_ ? finished_at_ : Clock::now()) - first_sample_)
                .count()
          : 0.0;
  const RunScore score =
      scorer_.score(SetpointSchedule(setpoints_.steps()), config_.scenario.period_s);
  report::Summary summary = summarize(score, facts);
  predict_shadows(summary);
  try {
    report::write_json(config_.out_dir + "/summary.json", summary);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
  for (const auto& p : summary.problems()) spdlog::error("{}", p);
  if (score.repeats > 0) spdlog::info("{} repeated samples, logged once", score.repeats);
  std::fputs(summary_table(summary, config_.controllers).c_str(), stdout);
  std::fflush(stdout);
  service::log_cpu_usage();
  return summary.ok() ? 0 : 1;
}

}  // namespace aero::recorder
