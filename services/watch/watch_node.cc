#include "watch_node.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "aero/dds/convert.h"
#include "aero/loop/command_authority.h"
#include "aero/service/shadow_prediction.h"

namespace aero::watch {
namespace {

namespace fdds = eprosima::fastdds::dds;
constexpr double kDegPerRad = 180.0 / M_PI;

// JSON numbers: a number that cannot be computed is null, never 0 or NaN.
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
std::string num(const std::optional<double>& v) { return v ? num(*v) : "null"; }

// A JSON string of text made by the plant or by us (ids are [A-Za-z0-9_-]; describe()'s words).
std::string str(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out + "\"";
}

template <class T, class F>
std::string array(const T& items, F&& each) {
  std::string out = "[";
  for (const auto& item : items) out += (out.size() > 1 ? "," : "") + each(item);
  return out + "]";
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
      scores_.set_predictor(
          config_.controllers[i],
          service::make_shadow_predictor(config_.controller_configs[i], model,
                                         SetpointSchedule(setpoints_.steps()), config_.period_s,
                                         config_.design_model));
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
  const std::string active = status_now_ ? status_now_->active().to_string() : "";
  std::string run =
      "{\"mode\":" + str(status_now_ ? dds::to_string(status_now_->mode()) : "") +
      ",\"k\":" + std::to_string(newest_k_) + ",\"t_s\":" + num(newest_t_ns_ * 1e-9) +
      ",\"active\":" + str(active) + ",\"order\":" +
      (status_now_ ? array(status_now_->order(), [](const auto& id) { return str(id.to_string()); })
                   : "[]") +
      ",\"deadline_misses\":" + std::to_string(status_now_ ? status_now_->deadline_misses() : 0) +
      ",\"failovers\":" + std::to_string(status_now_ ? status_now_->failovers() : 0) +
      ",\"operator\":" + (config_.operator_mode ? "true" : "false") +
      ",\"predicting\":" + (predicting_ ? "true" : "false") + "}";
  const std::string board = array(config_.controllers, [&](const std::string& id) {
    const LiveControllerScore& c = scores_.controller(id);
    const bool in_charge = id == active;
    return "{\"id\":" + str(id) + ",\"in_charge\":" + (in_charge ? "true" : "false") +
           ",\"commands\":" + std::to_string(c.commands) +
           ",\"periods_in_charge\":" + std::to_string(c.periods_in_charge) +
           ",\"pi\":" + num(in_charge ? scores_.performance_index() : std::nullopt) +
           ",\"predicted_pi\":" + num(in_charge ? std::nullopt : c.predicted_pi) +
           ",\"rms_diff_v\":" + num(c.difference.rms_v()) +
           ",\"max_diff_v\":" + num(c.difference.compared() ? c.difference.max_v() : NAN) +
           ",\"deadline_misses\":" + std::to_string(misses_[id]) +
           ",\"failovers\":" + std::to_string(failovers_[id]) + "}";
  });
  const auto series = [&](auto field) {
    return array(points, [&](const Point& p) { return num(field(p)); });
  };
  std::string commands = "{";
  for (const auto& id : config_.controllers) {
    commands += (commands.size() > 1 ? "," : "") + str(id) +
                ":{\"v0\":" + series([&](const Point& p) { return p.commands_v.at(id).first; }) +
                ",\"v1\":" + series([&](const Point& p) { return p.commands_v.at(id).second; }) +
                "}";
  }
  commands += "}";
  const std::string points_json =
      "{\"t_s\":" + series([](const Point& p) { return p.t_s; }) +
      ",\"pitch_ref_deg\":" + series([](const Point& p) { return p.pitch_ref_deg; }) +
      ",\"pitch_deg\":" + series([](const Point& p) { return p.pitch_deg; }) +
      ",\"yaw_ref_deg\":" + series([](const Point& p) { return p.yaw_ref_deg; }) +
      ",\"yaw_deg\":" + series([](const Point& p) { return p.yaw_deg; }) +
      ",\"v0_v\":" + series([](const Point& p) { return p.v0_v; }) +
      ",\"v1_v\":" + series([](const Point& p) { return p.v1_v; }) + ",\"commands_v\":" + commands +
      "}";
  const std::string events_json = array(events, [](const Event& e) {
    return "{\"k\":" + std::to_string(e.k) + ",\"text\":" + str(e.text) + "}";
  });
  return std::string("{\"type\":\"") + type + "\",\"seq\":" + std::to_string(frames_++) +
         ",\"controllers\":" + array(config_.controllers, [](const auto& id) { return str(id); }) +
         ",\"run\":" + run + ",\"pi\":" + num(scores_.performance_index()) +
         ",\"pi_from_k\":" + std::to_string(scores_.first_k()) + ",\"board\":" + board +
         ",\"events\":" + events_json + ",\"points\":" + points_json + "}";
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
