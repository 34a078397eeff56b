// aero_setpoint: publishes the command signal of a scenario on aero/setpoint (reliable,
// transient local: every step of the schedule, so a late joiner gets the whole of it).
#include <spdlog/spdlog.h>

#include <chrono>

#include "aero/config/scenario_loader.h"
#include "aero/config/text_proto.h"
#include "aero/dds/convert.h"
#include "aero/service/args.h"
#include "aero/service/config_paths.h"
#include "aero/service/lifecycle.h"
#include "aero/service/notify.h"
#include "aero/service/peer_reporter.h"
#include "aero/service/run_watch.h"
#include "aero/service/schedule_resend.h"

using namespace aero;
namespace fdds = eprosima::fastdds::dds;

int main(int argc, char** argv) {
  service::StopSignal::instance();
  service::Args args(argc, argv, "aero_setpoint",
                     "The command-signal generator: the steps of a scenario on aero/setpoint.",
                     {{"--scenario", "NAME|FILE", "test1", "deploy/config/scenarios/NAME.pbtxt"},
                      {"--log-level", "LEVEL", "info", "trace, debug, info, warn, error"},
                      service::start_timeout_option()});
  service::init_logging("setpoint", args.get("--log-level"));
  return service::run_main([&] {
    service::secure_as(args, "setpoint");
    const std::string scenario_path = service::resolve_config(args.get("--scenario"), "scenarios");
    config::ScenarioConfig proto;
    const Scenario scenario = config::load_scenario(scenario_path, &proto);
    const auto& steps = scenario.schedule.steps();
    // The setpoint topic's history holds every step of the schedule, at most its depth.
    constexpr int kMaxSteps = aero::dds::SetpointTopic::kDepth;
    if (proto.steps_size() > kMaxSteps) {
      config::TextProtoFile(scenario_path, &proto)
          .fail("steps[" + std::to_string(kMaxSteps) + "]",
                "is one step more than the " + std::to_string(kMaxSteps) +
                    " the setpoint topic keeps (a scenario has at most " +
                    std::to_string(kMaxSteps) + " steps)");
    }
    if (args.check_only()) return 0;
    service::PeerReporter::start_timeout_s() = service::start_timeout_s(args);
    aero::dds::Participant participant("aero_setpoint");
    aero::dds::Writer<aero::dds::SetpointTopic> writer(participant);
    service::RunWatch watch(participant);
    service::PeerReporter peers(participant, "setpoint", msg::ROLE_SETPOINT);
    peers.watch(writer);
    watch.watched_by(peers);
    const auto publish = [&] {
      for (std::size_t i = 0; i < steps.size(); ++i) {
        writer.write(aero::dds::to_msg(steps[i], i, steps.size()));
      }
    };
    publish();
    spdlog::info("scenario {}: {} steps published", scenario.name, steps.size());
    // Stay until the run is over, and say the schedule again to each new reader for a while:
    // Fast DDS does not always deliver the transient-local history to a reader that matches
    // late (eProsima/Fast-DDS#3822); without the schedule a controller cannot start
    // (service/schedule_resend.h).
    fdds::WaitSet waitset;
    waitset.attach_condition(watch.condition());
    waitset.attach_condition(service::StopSignal::instance().condition());
    fdds::ConditionSeq active;
    service::ScheduleResend resend;
    while (!service::StopSignal::instance().requested() && !watch.over()) {
      waitset.wait(active, service::wait_period(watch.started()));
      if (!watch.started()) peers.update();
      service::Notify::instance().loop(watch.started(), "the loop runs");
      if (resend.due(std::chrono::steady_clock::now(), writer.matches_ever())) publish();
    }
    return 0;
  });
}
