// aero_estimator: aero/sensors → aero/state. The algorithm is chosen by config.
#include <spdlog/spdlog.h>

#include "aero/config/estimator_loader.h"
#include "aero/config/text_proto.h"
#include "aero/dds/convert.h"
#include "aero/dds/one_writer.h"
#include "aero/estimation/estimator.h"
#include "aero/service/args.h"
#include "aero/service/config_paths.h"
#include "aero/service/hop_clock.h"
#include "aero/service/lifecycle.h"
#include "aero/service/notify.h"
#include "aero/service/peer_reporter.h"
#include "aero/service/run_watch.h"

using namespace aero;
namespace fdds = eprosima::fastdds::dds;

namespace {

class EstimatorNode {
 public:
  EstimatorNode(std::unique_ptr<StateEstimator> estimator, const aero::dds::LoopTiming& timing)
      : estimator_(std::move(estimator)),
        participant_(aero::dds::kEstimatorParticipant),
        sensors_(participant_, timing),
        state_(participant_, timing),
        plant_(participant_, "aero/sensors from the plant", aero::dds::kPlantParticipant),
        watch_(participant_),
        peers_(participant_, "estimator", msg::ROLE_ESTIMATOR) {
    peers_.watch(sensors_);
    peers_.watch(state_);
    watch_.watched_by(peers_);
    // Each sensors sample is answered on the receive thread it lands on (Reader::on_data);
    // the estimate is that thread's alone until run() stops listening.
    sensors_.on_data([this] { take_sensors(); });
    waitset_.attach_condition(watch_.condition());
    waitset_.attach_condition(service::StopSignal::instance().condition());
  }

  // The receive thread must be done with us before any member goes.
  ~EstimatorNode() { sensors_.stop_listening(); }

  int run() {
    fdds::ConditionSeq active;
    while (!service::StopSignal::instance().requested()) {
      waitset_.wait(active, service::wait_period(watch_.started()));
      if (watch_.over()) break;
      if (!watch_.started()) peers_.update();
      // systemd: ready once the run goes (the plant began it: every link of ours matched).
      service::Notify::instance().loop(watch_.started(), "the loop runs");
    }
    sensors_.stop_listening();  // from here on this thread is the only one
    state_.wait_acknowledged(5.0);
    if (invalid_ > 0) spdlog::warn("{} sensor samples gave no valid state", invalid_);
    if (plant_.ignored_samples() > 0) {
      spdlog::warn("ignored {} aero/sensors samples of {} writers other than the plant",
                   plant_.ignored_samples(), plant_.ignored_writers());
    }
    const EstimatorCounters c = estimator_->counters();
    if (c.duplicates + c.out_of_order + c.non_finite > 0) {
      spdlog::warn(
          "skipped {} duplicate and {} out-of-order samples; {} non-finite ({} "
          "covariance resets)",
          c.duplicates, c.out_of_order, c.non_finite, c.covariance_resets);
    }
    spdlog::info("done: {} states published", published_);
    service::log_cpu_usage();
    return 0;
  }

 private:
  void take_sensors() {
    sensors_.take_all([&](const msg::Sensors& m, const fdds::SampleInfo& info) {
      if (plant_.admit(info)) on_sensors(m);  // the plant's only (dds/one_writer.h)
    });
  }

  void on_sensors(const msg::Sensors& m) {
    // The plant says the first sample again until it is answered (best effort: our state may
    // have gone out before a controller matched). The same sample gets the same answer; it is
    // not integrated twice.
    if (published_ > 0 && m.k() == last_state_.k()) {
      state_.write(last_state_);
      return;
    }
    const std::int64_t taken_ns = service::hop_clock_ns();
    const SensorReading reading = aero::dds::from_msg(m);
    const Estimate e = estimator_->update(reading);
    if (e.mode != last_mode_) {
      spdlog::info("k={}: estimator mode {}", m.k(), mode_name(e.mode));
      last_mode_ = e.mode;
    }
    if (!e.valid) {
      if (invalid_++ == 0) spdlog::warn("k={}: no valid estimate (non-finite sensors?)", m.k());
      return;
    }
    last_state_ = aero::dds::to_msg(e, reading.applied);
    last_state_.sensors_taken_ns(taken_ns);
    last_state_.written_ns(service::hop_clock_ns());
    state_.write(last_state_);
    ++published_;
  }

  std::unique_ptr<StateEstimator> estimator_;
  aero::dds::Participant participant_;
  aero::dds::Reader<aero::dds::SensorsTopic> sensors_;
  aero::dds::Writer<aero::dds::StateTopic> state_;
  aero::dds::OneWriter plant_;
  service::RunWatch watch_;
  service::PeerReporter peers_;
  fdds::WaitSet waitset_;
  std::uint64_t published_ = 0, invalid_ = 0;
  msg::State last_state_;
  EstimatorMode last_mode_ = EstimatorMode::kPassthrough;

  static const char* mode_name(EstimatorMode m) {
    switch (m) {
      case EstimatorMode::kPassthrough:
        return "passthrough";
      case EstimatorMode::kKalman:
        return "kalman";
      case EstimatorMode::kEncoderOnly:
        return "kalman, encoder only (no gyro)";
      default:
        return "invalid (no state published)";
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  service::StopSignal::instance();
  service::Args args(argc, argv, "aero_estimator",
                     "The state estimator: aero/sensors -> aero/state (angles, rates, quality).",
                     {{"--estimator", "NAME|FILE", "passthrough",
                       "deploy/config/estimators/NAME.pbtxt (passthrough, kalman, ...)"},
                      {"--mode", "MODE", "lockstep", "lockstep or realtime"},
                      {"--period", "S", "0.002", "control period (for deadlines)"},
                      {"--log-level", "LEVEL", "info", "trace, debug, info, warn, error"},
                      service::start_timeout_option()});
  service::init_logging("estimator", args.get("--log-level"));
  return service::run_main([&] {
    service::secure_as(args, "estimator");
    auto estimator = make_estimator(args.get("--estimator"), service::config_dir());
    // The command line is checked with the files (--check).
    const auto timing = service::loop_timing(args);
    const double start_timeout_s = service::start_timeout_s(args);
    if (args.check_only()) return 0;
    service::PeerReporter::start_timeout_s() = start_timeout_s;
    EstimatorNode node(std::move(estimator), timing);
    return service::bounded_teardown(node.run());
  });
}
