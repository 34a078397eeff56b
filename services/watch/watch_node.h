#pragma once
// aero_watch's DDS side: a read-only participant that follows the run (state, sensors,
// setpoint, every controller's command, applied, status) and turns it into frames for the
// page: the scoreboard (common/sim/live_scores.h) and the newest plot points; and, when given a
// Foxglove feed, every admitted sample to it (foxglove_feed.h). It reads through the loop
// observer the recorder uses (service/loop_observer.h), in the viewer's QoS. It writes nothing
// on the domain: selects go through aero_ctl (operator_select.h).
#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/service/loop_observer.h"
#include "aero/service/setpoint_collector.h"
#include "aero/sim/live_scores.h"
#include "foxglove_feed.h"

namespace aero::watch {

struct WatchConfig {
  std::vector<std::string> controllers;         // the run's ids, in the launcher's order
  std::vector<std::string> controller_configs;  // their files, for prediction; empty: none
  std::string plant_path;                       // the model to predict on; empty: none
  std::string design_model;                     // the controllers' replaced design model
  dds::LoopTiming timing;
  double period_s = 0.002;
  double plot_step_s = 0.01;   // plant time between two plot points
  double history_s = 10.0;     // plant time a page is given when it connects
  bool operator_mode = false;  // the page may select (through aero_ctl)
};

class WatchNode {
 public:
  explicit WatchNode(WatchConfig config);

  // Sends every admitted sample to `feed` from now on (before the first poll; it must outlive
  // the node's polling).
  void attach(FoxgloveFeed* feed);

  // Takes what came since the last call (never waits long: a few ms). Every public call is
  // safe from any thread: the DDS side calls poll() and frame(), the web server hello().
  void poll();
  // The frame of what is new since the last frame: scoreboard, run, new points and events.
  std::string frame();
  // What a page gets when it connects: the scoreboard and the last history_s of points.
  std::string hello();
  bool over() const { return over_; }

 private:
  struct Point {
    double t_s, pitch_ref_deg, pitch_deg, yaw_ref_deg, yaw_deg, v0_v, v1_v;
    std::map<std::string, std::pair<double, double>> commands_v;
  };
  struct Event {
    std::uint64_t k;
    std::string text;
  };
  void set_handlers();
  void take_status(const msg::Status& m);
  void take_sensors(const msg::Sensors& m, const std::string& cdr);
  void refresh_feed();
  void take_period(const LivePeriod& p);
  void start_prediction();
  std::string json(const std::deque<Point>& points, const std::vector<Event>& events,
                   const char* type);

  WatchConfig config_;
  std::mutex mutex_;  // everything below the participant's endpoints
  dds::Participant participant_;
  // The plant's and the estimator's own streams only, as the recorder takes them.
  service::LoopObserver observer_;
  service::LoopObserver::Handlers handlers_;
  eprosima::fastdds::dds::WaitSet waitset_;
  FoxgloveFeed* feed_ = nullptr;
  std::chrono::steady_clock::time_point next_refresh_{};
  std::optional<SetpointSchedule> schedule_;  // for the 3D ghost, once complete
  service::SetpointCollector setpoints_;
  LiveScores scores_;
  std::optional<msg::Status> status_now_;
  std::map<std::string, std::uint32_t> failovers_, misses_;  // per controller, from events
  std::uint64_t newest_k_ = 0;
  std::int64_t newest_t_ns_ = 0;
  std::optional<std::int64_t> next_point_ns_;
  std::deque<Point> history_, fresh_;
  std::vector<Event> events_, fresh_events_;
  std::uint64_t frames_ = 0;
  bool over_ = false;
  bool predicting_ = false;
};

}  // namespace aero::watch
