#pragma once
// The recorder: every sample of every topic to the run log, once each; what every stream lost;
// its progress for the plant's lockstep window (aero/peers); and at the end the run's summary
// (common/scoring/run_summary.h) and the shadows' predicted indices. The counting, the digest
// and the summary are the pure classes of common/scoring; this is the shell that feeds them.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "aero/config/summary.pb.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/log/run_log.h"
#include "aero/loop/command_writers.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/scenario/setpoint_schedule.h"
#include "aero/scoring/run_digest.h"
#include "aero/scoring/run_scorer.h"
#include "aero/service/loop_observer.h"
#include "aero/service/peer_reporter.h"
#include "aero/service/setpoint_collector.h"

namespace aero::recorder {

struct RecorderConfig {
  std::string out_dir;
  Scenario scenario;
  std::string plant_name;
  std::string estimator_name;
  std::vector<std::string> controllers;
  // For shadow prediction: each controller's config file (same order as `controllers`) and
  // the plant model to predict on. Empty: no prediction.
  std::vector<std::string> controller_configs;
  std::string plant_path;
  std::string config_dir;
  dds::TimingMode mode = dds::TimingMode::kLockstep;
  double drain_timeout_s = 10.0;  // after the plant finished, wait this long for the rest
  bool secured = false;           // DDS-Security on (--secure), for the summary
};

class RecorderNode {
 public:
  explicit RecorderNode(RecorderConfig config);
  // Records until the plant says the run is over and every sample is in (or the drain
  // timeout passes); writes the summary; returns 0 for a complete run.
  int run();

 private:
  template <class Topic>
  void record(const std::string& writer, std::uint64_t k, std::int64_t t_ns,
              const typename Topic::Type& sample, const typename Topic::Type& for_digest);
  void take_all() { observer_.take_all(handlers_); }
  void set_handlers();
  void take_status(const msg::Status& m);
  void report_progress();
  bool complete() const;
  // predicted_pi of every controller not in charge at the end (common/sim/shadow_predictor).
  void predict_shadows(report::Summary& summary) const;

  RecorderConfig config_;
  dds::LoopTiming timing_;
  dds::Participant participant_;
  // Every topic, each stream from its own writer only (service/loop_observer.h): another's
  // samples would be logged as the plant's, and another's "finished" would end the recording.
  service::LoopObserver observer_;
  service::LoopObserver::Handlers handlers_;
  service::PeerReporter peers_;
  eprosima::fastdds::dds::WaitSet waitset_;
  std::unique_ptr<log::RunLogWriter> log_;
  RunScorer scorer_;
  RunDigest digest_;
  // The index is scored against the schedule: a run is not complete without all of it.
  service::SetpointCollector setpoints_;
  struct Measured {
    std::int64_t t_ns = 0;
    StateVector truth = StateVector::Zero(), estimate = StateVector::Zero();
    InputVector applied = InputVector::Zero();
    bool has_truth = false, has_estimate = false, has_applied = false;
  };
  std::map<std::uint64_t, Measured> measured_;
  std::vector<std::string> events_;
  std::map<std::string, std::uint64_t> refused_commands_;  // "claimed <- bound": count
  // Second writers of a controller's id (the observer ignores them): their participants' names.
  std::map<loop::WriterId, std::string> writer_names_;
  // The plant's holds and auto-returns, from its events.
  std::uint32_t holds_ = 0, auto_returns_ = 0;
  std::uint64_t longest_hold_periods_ = 0;
  std::map<std::string, std::uint32_t> hold_causes_;
  bool started_ = false, finished_ = false;
  std::uint64_t final_k_ = 0;
  std::uint32_t failovers_ = 0;
  std::string last_active_;
  std::optional<std::uint64_t> reported_k_;
  std::chrono::steady_clock::time_point first_sample_{}, finished_at_{};
  bool got_first_ = false;
  bool any_truth_ = false;
};

}  // namespace aero::recorder
