#pragma once
// The recorder: every sample of every topic to the run log, the run digest, the performance
// index of the run and the scores of every controller, DIR/summary.json at the end.
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include "aero/service/run_watch.h"
#include "aero/service/setpoint_collector.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/log/run_log.h"
#include "aero/scenario/setpoint_schedule.h"
#include "aero/scoring/run_scorer.h"
#include "aero/config/summary.pb.h"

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
};

class RecorderNode {
 public:
  explicit RecorderNode(RecorderConfig config);
  // Records until the plant says the run is over and every sample is in (or the drain
  // timeout passes); writes the summary; returns 0 for a complete run.
  int run();

 private:
  template <class T, class PST>
  void record(const std::string& topic, const std::string& writer, std::uint64_t k,
              std::int64_t t_ns, const T& sample, const T& for_digest);
  void take_all();
  bool complete() const;
  report::Summary summarize(const RunScore& score, double wall_s) const;
  // predicted_pi of every controller not in charge at the end (common/scoring/shadow_predictor).
  void predict_shadows(report::Summary& summary) const;

  RecorderConfig config_;
  dds::Participant participant_;
  dds::Reader<msg::Sensors, msg::SensorsPubSubType> sensors_;
  dds::Reader<msg::State, msg::StatePubSubType> state_;
  dds::Reader<msg::Command, msg::CommandPubSubType> command_;
  dds::Reader<msg::Applied, msg::AppliedPubSubType> applied_;
  dds::Reader<msg::Setpoint, msg::SetpointPubSubType> setpoint_;
  dds::Reader<msg::Status, msg::StatusPubSubType> status_;
  dds::Reader<msg::Select, msg::SelectPubSubType> select_;
  eprosima::fastdds::dds::WaitSet waitset_;
  std::unique_ptr<log::RunLogWriter> log_;
  RunScorer scorer_;
  // (topic, writer, k, hash of the sample): sorted at the end into the order-free digest.
  struct DigestEntry {
    std::string topic, writer;
    std::uint64_t k;
    std::uint64_t hash;
  };
  std::vector<DigestEntry> digest_entries_;
  bool first_time(const std::string& topic, const std::string& writer, std::uint64_t k);
  std::map<std::string, std::unordered_set<std::uint64_t>> seen_;  // by "topic/writer": k
  std::uint64_t duplicates_ = 0;
  report::SampleCounts counts_;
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
  bool finished_ = false;
  std::uint64_t final_k_ = 0;
  std::uint64_t failovers_ = 0;
  std::string last_active_;
  std::chrono::steady_clock::time_point first_sample_{}, finished_at_{};
  bool got_first_ = false;
  bool any_truth_ = false;
};

}  // namespace aero::recorder
