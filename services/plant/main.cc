// aero_plant: the AERO plant process (simulated backend; HIL in its own issue).
#include <spdlog/spdlog.h>

#include <cmath>
#include <iostream>

#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/config/text_proto.h"
#include "aero/model/rig.h"
#include "aero/service/args.h"
#include "aero/service/config_paths.h"
#include "aero/service/lifecycle.h"
#include "hil/hil_backend.h"
#include "hil/hil_config.h"
#include "plant_node.h"
#include "realtime_options.h"
#include "sim_backend.h"

using namespace aero;

int main(int argc, char** argv) {
  service::StopSignal::instance();
  service::Args args(
      argc, argv, "aero_plant",
      "The AERO plant: publishes aero/sensors and aero/applied, applies the command of the\n"
      "controller in charge (aero/command), fails over along --controllers.",
      {{"--plant", "NAME|FILE", "nonlinear", "plant model: deploy/config/plant/NAME.pbtxt"},
       {"--scenario", "NAME|FILE", "test1", "scenario (its duration and period are used)"},
       {"--backend", "sim|hil", "sim",
        "sim: the model of --plant; hil: the real AERO (Quanser HIL SDK)"},
       {"--hil-config", "NAME|FILE", "aero", "HIL backend config: deploy/config/hil/NAME.pbtxt"},
       {"--sensors", "NAME|FILE", "ideal", "sensor model: deploy/config/sensors/NAME.pbtxt"},
       {"--controllers", "ID,ID,...", "cascade", "controllers of the run, in failover order"},
       {"--mode", "MODE", "lockstep", "lockstep (deterministic) or realtime"},
       {"--rate", "HZ", "", "loop rate (default: the scenario's period, 500 Hz)"},
       {"--deadline", "PERIODS", "2", "real time: answered within this of taking the state"},
       {"--hold-limit", "MS", "20", "real time: nobody to blame, the last command held this long"},
       {"--no-auto-return", "", "", "real time: the safe output stays until a select"},
       {"--auto-return-periods", "N", "50", "real time: answers in a row that end the safe output"},
       {"--latency-out", "FILE", "", "real time: write loop-latency percentiles (JSON)"},
       {"--voltage-limit", "V", "24", "motor voltage limit"},
       {"--step-timeout", "S", "1.0", "lockstep: wall time given to the controller in charge"},
       {"--start-timeout", "S", "30", "wall time to wait for every process at start"},
       {"--recorder-window", "PERIODS", "128",
        "lockstep, simulated plant: run at most this far ahead of the recorder (0: off)"},
       {"--log-level", "LEVEL", "info", "trace, debug, info, warn, error"}});
  service::init_logging("plant", args.get("--log-level"));
  return service::run_main([&] {
    const bool secured = service::secure_as(args, "plant");
    const auto plant = config::load_plant(service::resolve_config(args.get("--plant"), "plant"));
    Scenario scenario =
        config::load_scenario(service::resolve_config(args.get("--scenario"), "scenarios"));
    if (!args.get("--rate").empty()) {
      scenario = at_rate(scenario, args.number("--rate", 10.0, 2000.0));
    }
    plant::PlantNodeConfig cfg;
    const std::string mode = args.get("--mode");
    if (mode != "lockstep" && mode != "realtime") {
      std::cerr << "aero_plant: unknown --mode '" << mode << "'; valid: lockstep, realtime\n";
      return 2;
    }
    cfg.timing.mode =
        mode == "lockstep" ? aero::dds::TimingMode::kLockstep : aero::dds::TimingMode::kRealtime;
    const double period_s = scenario.period_s;
    cfg.timing.period_ns = scenario.period_ns();
    cfg.steps = scenario.steps();
    cfg.selects = scenario.selects;
    cfg.deadline_periods = static_cast<std::uint64_t>(args.integer("--deadline", 1, 1000000));
    if (const std::string e = plant::read_realtime_options(args, cfg); !e.empty()) {
      return (std::cerr << "aero_plant: " << e << "\n", 2);
    }
    // No more than the writers' history holds.
    const auto window =
        static_cast<int>(args.integer("--recorder-window", 0, aero::dds::kRecorderWindow));
    cfg.recorder_window = static_cast<std::uint64_t>(window);
    cfg.latency_out = args.get("--latency-out");
    cfg.controllers = args.list("--controllers");
    cfg.order = cfg.controllers;
    // At most what the AERO's amplifier gives.
    cfg.voltage_limit_v = args.number("--voltage-limit", 0.1, rig::kMotorVoltageLimit_v);
    cfg.step_timeout_s = args.number("--step-timeout", 1e-3, 3600.0);
    cfg.start_timeout_s = args.number("--start-timeout", 0.0, 86400.0);
    if (cfg.controllers.empty() || cfg.controllers.size() > 8) {
      std::cerr << "aero_plant: --controllers needs 1 to 8 ids\n";
      return 2;
    }
    std::unique_ptr<plant::PlantBackend> backend;
    const std::string backend_name = args.get("--backend");
    if (backend_name == "hil") {
      if (!secured) {
        // The real rig without DDS-Security: anyone who reaches the domain drives the motors.
        // One line, so that it never pushes the real errors out of a summary of the log.
        spdlog::warn(
            "UNSECURED: the real AERO runs without DDS-Security: anyone who can reach DDS domain "
            "{} can command its motors, select who is in charge or stop the run; make a lab "
            "(tools/aero secure init --out DIR) and run with --secure DIR (README, \"Security\")",
            aero::dds::domain_id_from_env());
      }
      const std::string hil_config = service::resolve_config(args.get("--hil-config"), "hil");
      // Checking reads the board's config and loads its library, never opens the board.
      hil::check_hil_library(hil::load_hil_config(hil_config));
      if (args.check_only()) return 0;
      backend = plant::make_hil_backend(hil_config, period_s);
    } else if (backend_name == "sim") {
      try {
        backend = std::make_unique<plant::SimBackend>(
            plant.model, make_sensor_model(args.get("--sensors"), service::config_dir()), period_s);
      } catch (const std::invalid_argument& e) {
        // A part the model has but cannot fly at this rate (a delay past its line) is the
        // model file's error: refused before anything runs.
        throw config::ConfigError(plant.path + ": " + e.what());
      }
    } else {
      std::cerr << "aero_plant: --backend '" << backend_name << "' is unknown; valid: sim, hil\n";
      return 2;
    }
    if (args.check_only()) return 0;
    plant::PlantNode node(cfg, std::move(backend));
    return service::bounded_teardown(node.run());
  });
}
