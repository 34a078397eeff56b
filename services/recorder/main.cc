// aero_recorder: the log of everything, the scores, DIR/summary.json.
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "aero/config/scenario_loader.h"
#include "aero/config/text_proto.h"
#include "aero/log/run_log.h"
#include "aero/service/args.h"
#include "aero/service/config_paths.h"
#include "aero/service/lifecycle.h"
#include "aero/service/peer_reporter.h"
#include "recorder_node.h"

using namespace aero;

namespace {

// A run whose log cannot fit on the disk it goes to is refused before anything starts,
// naming the scenario's duration: its periods times the least a period writes.
void check_log_fits(const std::string& scenario_path, const Scenario& s,
                    const std::string& out_dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path dir = fs::absolute(out_dir, ec);
  while (!ec && !fs::exists(dir, ec) && dir.has_parent_path() && dir != dir.parent_path()) {
    dir = dir.parent_path();
  }
  const fs::space_info space = fs::space(dir, ec);
  if (ec) return;  // free space unknown: a full disk still fails the run, naming the file
  const double need_b =
      std::ceil(s.duration_s / s.period_s) * static_cast<double>(log::kMinLogBytesPerPeriod);
  if (need_b <= static_cast<double>(space.available)) return;
  char what[256];
  std::snprintf(what, sizeof what,
                "is %g s at %g Hz: its log takes at least %.1f MB, and %s has %.1f MB free",
                s.duration_s, 1.0 / s.period_s, need_b / 1e6, dir.c_str(),
                static_cast<double>(space.available) / 1e6);
  config::ScenarioConfig proto;
  config::TextProtoFile(scenario_path, &proto).fail("duration_s", what);
}

}  // namespace

int main(int argc, char** argv) {
  service::StopSignal::instance();
  service::Args args(
      argc, argv, "aero_recorder",
      "Records every sample of every topic to DIR/run.log, scores the run, writes\n"
      "DIR/summary.json and prints a short table. Exits 1 when samples were lost.",
      {{"--out", "DIR", "out/run", "output directory"},
       {"--scenario", "NAME|FILE", "test1", "scenario of the run"},
       {"--plant", "NAME", "nonlinear", "plant name, for the summary"},
       {"--model", "NAME|FILE", "",
        "model for shadow prediction (default: --plant's; nonlinear on hil)"},
       {"--estimator", "NAME", "passthrough", "estimator name, for the summary"},
       {"--controllers", "ID,ID,...", "cascade", "controllers of the run"},
       {"--controller-configs", "NAME,NAME,...", "", "their config files, for shadow prediction"},
       {"--design-model", "FILE", "", "the controllers' replaced design model (aero_controller)"},
       {"--mode", "MODE", "lockstep", "lockstep or realtime"},
       {"--rate", "HZ", "", "loop rate when not the scenario's"},
       {"--drain-timeout", "S", "",
        "wait this long after the end for missing samples (default: 10 s lockstep, 1 s real "
        "time, where a lost sample never comes)"},
       {"--log-level", "LEVEL", "info", "trace, debug, info, warn, error"},
       service::start_timeout_option()});
  service::init_logging("recorder", args.get("--log-level"));
  return service::run_main([&] {
    recorder::RecorderConfig cfg;
    cfg.secured = service::secure_as(args, "recorder");
    cfg.out_dir = args.get("--out");
    const std::string scenario_path = service::resolve_config(args.get("--scenario"), "scenarios");
    cfg.scenario = config::load_scenario(scenario_path);
    if (!args.get("--rate").empty())
      cfg.scenario = at_rate(cfg.scenario, args.number("--rate", 10.0, 2000.0));
    check_log_fits(scenario_path, cfg.scenario, cfg.out_dir);
    if (args.check_only()) return 0;
    service::PeerReporter::start_timeout_s() = service::start_timeout_s(args);
    std::filesystem::create_directories(cfg.out_dir);
    cfg.mode = args.get("--mode") == "realtime" ? aero::dds::TimingMode::kRealtime
                                                : aero::dds::TimingMode::kLockstep;
    cfg.plant_name = args.get("--plant");
    cfg.estimator_name = args.get("--estimator");
    cfg.controllers = args.list("--controllers");
    for (const auto& c : args.list("--controller-configs")) {
      cfg.controller_configs.push_back(service::resolve_config(c, "controllers"));
    }
    // The real rig has no model file of its own: its shadows are predicted on the nonlinear one.
    std::string model = args.get("--model");
    if (model.empty()) model = cfg.plant_name == "hil" ? "nonlinear" : cfg.plant_name;
    cfg.plant_path = service::resolve_config(model, "plant");
    cfg.config_dir = service::config_dir();
    cfg.design_model = args.get("--design-model");
    cfg.drain_timeout_s = !args.get("--drain-timeout").empty()
                              ? args.number("--drain-timeout", 0.0, 3600.0)
                          : cfg.mode == aero::dds::TimingMode::kRealtime ? 1.0
                                                                         : 10.0;
    recorder::RecorderNode node(cfg);
    return service::bounded_teardown(node.run());
  });
}
