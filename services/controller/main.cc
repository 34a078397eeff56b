// aero_controller: one controller instance as its own process; the algorithm comes from its
// config file (deploy/config/controllers/NAME.pbtxt).
#include <spdlog/spdlog.h>

#include "aero/config/controller_loader.h"
#include "aero/config/text_proto.h"
#include "aero/loop/command_authority.h"
#include "aero/secure/security_files.h"
#include "aero/service/args.h"
#include "aero/service/config_paths.h"
#include "aero/service/lifecycle.h"
#include "aero/service/peer_reporter.h"
#include "controller_node.h"

using namespace aero;

int main(int argc, char** argv) {
  service::StopSignal::instance();
  service::Args args(
      argc, argv, "aero_controller",
      "One controller: aero/state + aero/setpoint + aero/applied -> aero/command (keyed by id).",
      {{"--controller", "NAME|FILE", "cascade", "deploy/config/controllers/NAME.pbtxt"},
       {"--id", "ID", "", "controller id on the wire (default: the file's id)"},
       {"--mode", "MODE", "lockstep", "lockstep or realtime"},
       {"--period", "S", "0.002", "control period"},
       {"--design-model", "FILE", "",
        "lqr, mpc: design against this plant file instead of the tuning's design model (a "
        "nonlinear or identified one by its linear design); other algorithms have none"},
       {"--inject-nan-from", "K", "-1", "fault injection for tests: NaN commands from period K"},
       {"--log-level", "LEVEL", "info", "trace, debug, info, warn, error"},
       service::start_timeout_option()});
  service::init_logging("controller", args.get("--log-level"));
  return service::run_main([&] {
    auto loaded =
        load_controller_config(service::resolve_config(args.get("--controller"), "controllers"));
    if (!args.get("--id").empty()) loaded.id = args.get("--id");
    // The id names the controller's DDS partition and its permissions (command_authority.h).
    if (!loop::valid_controller_id(loaded.id)) {
      throw config::ConfigError("controller id '" + loaded.id +
                                "' must be 1 to 32 characters of A-Z a-z 0-9 _ -");
    }
    const std::string& design_model = args.get("--design-model");
    if (!design_model.empty() && loaded.algorithm != "lqr" && loaded.algorithm != "mpc" &&
        loaded.algorithm != "self_tuning") {
      spdlog::info("{} has no design model: --design-model does not apply to it", loaded.id);
    }
    auto controller = make_controller(loaded, service::config_dir(), design_model);
    const auto ids = controller::ControllerNode::wire_ids(loaded.id, *controller);
    for (const auto& id : ids) {
      if (!loop::valid_controller_id(id)) {
        throw config::ConfigError(loaded.path + ": id '" + id + "' (of id '" + loaded.id +
                                  "') must be 1 to 32 characters of A-Z a-z 0-9 _ -");
      }
    }
    // DDS-Security binds one controller id to one identity; a self-tuning controller answers
    // under two from one participant.
    if (service::secure_as(args, secure::controller_identity(loaded.id)) && ids.size() > 1) {
      throw config::ConfigError(loaded.path +
                                ": a self-tuning controller answers as two ids from one "
                                "process, which DDS-Security's one identity per id does not "
                                "allow: run it without --secure");
    }
    // The command line is checked with the files (--check).
    const auto timing = service::loop_timing(args);
    const double start_timeout_s = service::start_timeout_s(args);
    const auto nan_from = args.integer("--inject-nan-from", -1);
    if (args.check_only()) return 0;
    service::PeerReporter::start_timeout_s() = start_timeout_s;
    controller::ControllerNode node(loaded.id, std::move(controller), timing);
    node.inject_nan_from(nan_from);
    return service::bounded_teardown(node.run());
  });
}
