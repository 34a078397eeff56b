#include "watch_node.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>

#include "aero/config/tool_output.pb.h"
#include "aero/dds/convert.h"
#include "aero/loop/command_authority.h"
#include "aero/report/json.h"
#include "aero/service/shadow_prediction.h"

namespace aero::watch {
namespace {

namespace fdds = eprosima::fastdds::dds;
constexpr double kDegPerRad = 180.0 / M_PI;

// Six significant digits: what the page shows and plots, and a frame a third the size of one
// with every digit of a double.
double sig6(double v) {
  if (!std::isfinite(v)) return v;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return std::strtod(buf, nullptr);
}

}  // namespace

WatchNode::WatchNode(WatchConfig config)
    : config_(std::move(config)),
      participant_("aero_watch"),
      observer_(participant_, config_.timing, dds::ReaderRole::kViewer),
      scores_(config_.controllers, config_.period_s) {
  for (auto* c : {&observer_.sensors().condition(), &observer_.status().condition()}) {
    waitset_.attach_condition(*c);
  }
  set_handlers();
}

void WatchNode::attach(FoxgloveFeed* feed) {
  std::lock_guard<std::mutex> lock(mutex_);
  feed_ = feed;
}

// The shadows' predictors need the whole schedule: they start once it is in.
void WatchNode::start_prediction() {
  scores_.set_schedule(SetpointSchedule(setpoints_.steps()));
  if (config_.plant_path.empty() ||
      config_.controller_configs.size() != config_.controllers.size()) {
    return;
  }
  std::shared_ptr<const PlantModel> model;
  try {
    model = service::prediction_model(config_.plant_path);
  } catch (const std::exception& e) {
    spdlog::warn("no shadow prediction: {}", e.what());
    return;
  }
  // One controller that cannot be predicted (a self-tuning one cannot copy itself) leaves
  // the others' predictions.
  for (std::size_t i = 0; i < config_.controllers.size(); ++i) {
    try {
      scores_.set_predictor(config_.controllers[i],
                            service::make_shadow_predictor(config_.controller_configs[i], model,
                                                           SetpointSchedule(setpoints_.steps()),
                                                           config_.period_s, config_.design_model));
      predicting_ = true;
    } catch (const std::exception& e) {
      spdlog::warn("no shadow prediction for {}: {}", config_.controllers[i], e.what());
    }
  }
}

void WatchNode::take_status(const msg::Status& m) {
  status_now_ = m;
  const loop::LoopEvent e = dds::from_msg(m.event());
  if (m.mode() == msg::PLANT_FINISHED || m.mode() == msg::PLANT_FAILED) over_ = true;
  if (!loop::is_notable(e.kind)) return;
  const bool missed = e.reason == loop::EventReason::kMissedPeriod ||
                      e.reason == loop::EventReason::kMissedDeadline;
  if (e.kind == loop::EventKind::kFailover) ++failovers_[e.controller];
  if (missed) ++misses_[e.controller];
  Event ev{e.k, loop::describe(e)};
  if (feed_ != nullptr) feed_->event(e, ev.text);
  events_.push_back(ev);
  fresh_events_.push_back(ev);
  if (events_.size() > 200) events_.erase(events_.begin());
}

void WatchNode::set_handlers() {
  using Info = fdds::SampleInfo;
  const auto feed = [this](const char* topic, const std::string& writer, std::uint64_t k,
                           std::int64_t t_ns, const std::string& cdr) {
    if (feed_ != nullptr) feed_->sample(topic, writer, k, t_ns, cdr);
  };
  handlers_.setpoint = [this, feed](const msg::Setpoint& m, const std::string& cdr, const Info&) {
    // The setpoint process says its schedule again for late readers: each step goes out once.
    if (setpoints_.add(m))
      feed(dds::SetpointTopic::kName, "setpoint", m.index(), m.t_from_ns(), cdr);
  };
  handlers_.status = [this, feed](const msg::Status& m, const std::string& cdr, const Info&) {
    take_status(m);
    feed(dds::StatusTopic::kName, "plant", m.k(), 0, cdr);
  };
  handlers_.sensors = [this](const msg::Sensors& m, const std::string& cdr, const Info&) {
    take_sensors(m, cdr);
  };
  handlers_.state = [this, feed](const msg::State& m, const std::string& cdr, const Info&) {
    scores_.add_state(m.k(), dds::state_vector(m), InputVector(m.applied_v0_v(), m.applied_v1_v()));
    feed(dds::StateTopic::kName, "estimator", m.k(), m.t_ns(), cdr);
  };
  // As the plant and the recorder: a command counts only as its writer's own id.
  handlers_.command = [this, feed](const msg::Command& m, const std::string& id,
                                   const std::string& cdr, const Info&) {
    scores_.add_command(id, m.k(), dds::voltages(m));
    feed(dds::CommandTopic::kName, id, m.k(), 0, cdr);
  };
  handlers_.applied = [this, feed](const msg::Applied& m, const std::string& cdr, const Info&) {
    scores_.add_applied(m.k(), m.controller_id().to_string(), dds::voltages(m));
    feed(dds::AppliedTopic::kName, "plant", m.k(), m.t_ns(), cdr);
  };
}

void WatchNode::take_sensors(const msg::Sensors& m, const std::string& cdr) {
  scores_.add_sensors(m.k(), m.t_ns(), dds::truth_of(m));
  if (feed_ == nullptr) return;
  feed_->sample(dds::SensorsTopic::kName, "plant", m.k(), m.t_ns(), cdr);
  std::optional<foxglove::RigPose> ghost;
  if (schedule_) {
    const Reference r = schedule_->at(m.t_ns());
    ghost = foxglove::RigPose{r.pitch_rad, r.yaw_rad};
  }
  feed_->rig(m.t_ns(), {m.pitch_rad(), m.yaw_rad()}, ghost);
}

// A few times a second: the command channels of controllers that left go, the scene again.
void WatchNode::refresh_feed() {
  const auto now = std::chrono::steady_clock::now();
  if (feed_ == nullptr || now < next_refresh_) return;
  next_refresh_ = now + std::chrono::milliseconds(250);
  std::set<std::string> present;
  for (const auto& w : participant_.remote_writers()) {
    if (!w.present || w.topic != dds::CommandTopic::kName) continue;
    if (const auto id = loop::bound_controller(w.partitions)) present.insert(*id);
  }
  feed_->refresh(present);
}

void WatchNode::poll() {
  fdds::ConditionSeq active;
  waitset_.wait(active, eprosima::fastrtps::Duration_t(0, 5'000'000));
  std::lock_guard<std::mutex> lock(mutex_);
  observer_.take_all(handlers_);
  if (setpoints_.complete() && !scores_.has_schedule()) {
    schedule_ = SetpointSchedule(setpoints_.steps());
    start_prediction();
  }
  scores_.take_settled([&](const LivePeriod& p) { take_period(p); });
  refresh_feed();
}

// Plot points every plot_step_s of plant time: the page draws a few seconds of them.
void WatchNode::take_period(const LivePeriod& p) {
  newest_k_ = p.k;
  newest_t_ns_ = p.t_ns;
  if (next_point_ns_ && p.t_ns < *next_point_ns_) return;
  next_point_ns_ = p.t_ns + static_cast<std::int64_t>(config_.plot_step_s * 1e9);
  const double nan = std::nan("");
  Point pt{p.t_ns * 1e-9,
           p.reference.pitch_rad * kDegPerRad,
           p.estimate ? (*p.estimate)(0) * kDegPerRad : nan,
           p.reference.yaw_rad * kDegPerRad,
           p.estimate ? (*p.estimate)(1) * kDegPerRad : nan,
           p.applied_v ? (*p.applied_v)(0) : nan,
           p.applied_v ? (*p.applied_v)(1) : nan,
           {}};
  for (const auto& id : config_.controllers) {
    const auto c = p.commands_v.find(id);
    pt.commands_v[id] = c == p.commands_v.end() ? std::make_pair(nan, nan)
                                                : std::make_pair(c->second(0), c->second(1));
  }
  fresh_.push_back(pt);
  history_.push_back(pt);
  while (!history_.empty() && history_.front().t_s < pt.t_s - config_.history_s) {
    history_.pop_front();
  }
}

std::string WatchNode::json(const std::deque<Point>& points, const std::vector<Event>& events,
                            const char* type) {
  report::WatchFrame f;
  f.set_type(type);
  f.set_seq(frames_++);
  for (const auto& id : config_.controllers) f.add_controllers(id);
  const std::string active = status_now_ ? status_now_->active().to_string() : "";
  report::WatchRun* run = f.mutable_run();
  run->set_mode(status_now_ ? dds::to_string(status_now_->mode()) : "");
  run->set_k(newest_k_);
  run->set_t_s(sig6(newest_t_ns_ * 1e-9));
  run->set_active(active);
  if (status_now_) {
    for (const auto& id : status_now_->order()) run->add_order(id.to_string());
  }
  run->set_deadline_misses(status_now_ ? status_now_->deadline_misses() : 0);
  run->set_failovers(status_now_ ? status_now_->failovers() : 0);
  run->set_operator_(config_.operator_mode);
  run->set_predicting(predicting_);
  const auto pi = scores_.performance_index();
  if (pi) f.set_pi(sig6(*pi));
  f.set_pi_from_k(scores_.first_k());
  for (const auto& id : config_.controllers) {
    const LiveControllerScore& c = scores_.controller(id);
    const bool in_charge = id == active;
    report::WatchBoardRow* row = f.add_board();
    row->set_id(id);
    row->set_in_charge(in_charge);
    row->set_commands(c.commands);
    row->set_periods_in_charge(c.periods_in_charge);
    if (in_charge && pi) row->set_pi(sig6(*pi));
    if (!in_charge && c.predicted_pi) row->set_predicted_pi(sig6(*c.predicted_pi));
    if (const auto rms = c.difference.rms_v()) row->set_rms_diff_v(sig6(*rms));
    row->set_max_diff_v(c.difference.compared() ? sig6(c.difference.max_v()) : NAN);
    row->set_deadline_misses(misses_[id]);
    row->set_failovers(failovers_[id]);
  }
  for (const Event& e : events) {
    report::WatchEvent* event = f.add_events();
    event->set_k(e.k);
    event->set_text(e.text);
  }
  report::WatchPoints* series = f.mutable_points();
  for (const Point& p : points) {
    series->add_t_s(sig6(p.t_s));
    series->add_pitch_ref_deg(sig6(p.pitch_ref_deg));
    series->add_pitch_deg(sig6(p.pitch_deg));
    series->add_yaw_ref_deg(sig6(p.yaw_ref_deg));
    series->add_yaw_deg(sig6(p.yaw_deg));
    series->add_v0_v(sig6(p.v0_v));
    series->add_v1_v(sig6(p.v1_v));
  }
  for (const auto& id : config_.controllers) {
    report::CommandSeries& commands = (*series->mutable_commands_v())[id];
    for (const Point& p : points) {
      commands.add_v0(sig6(p.commands_v.at(id).first));
      commands.add_v1(sig6(p.commands_v.at(id).second));
    }
  }
  return report::to_json(f, report::JsonLayout::kCompact);
}

std::string WatchNode::frame() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string out = json(fresh_, fresh_events_, "frame");
  fresh_.clear();
  fresh_events_.clear();
  return out;
}

std::string WatchNode::hello() {
  std::lock_guard<std::mutex> lock(mutex_);
  return json(history_, events_, "hello");
}

}  // namespace aero::watch
