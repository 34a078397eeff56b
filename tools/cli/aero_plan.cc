// aero_plan: what a run starts and how, from its RunConfig (common/plan/run_plan.h), as JSON
// the shell reads with jq: the launcher takes its processes from `run`, tools/aero secure its
// permissions from `grant` and a lab's identities from `lab`. No shell reads a .pbtxt.
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/run_loader.h"
#include "aero/config/text_proto.h"
#include "aero/plan/run_plan.h"

namespace {

using namespace aero;
using nlohmann::json;

json grant_json(const plan::Grant& g) {
  const auto or_null = [](const std::string& s) { return s.empty() ? json(nullptr) : json(s); };
  return {{"identity", g.identity},
          {"publish", g.publish},
          {"subscribe", g.subscribe},
          {"command_publish", or_null(g.command_publish)},
          {"command_subscribe", or_null(g.command_subscribe)}};
}

// The options over the run file, as the RunConfig fields they set.
config::RunConfig options_of(const cli::Args& a) {
  config::RunConfig o;
  const auto text = [&](const char* name, void (config::RunConfig::*set)(const std::string&)) {
    if (a.given(name)) (o.*set)(a.get(name));
  };
  text("--scenario", &config::RunConfig::set_scenario);
  text("--plant", &config::RunConfig::set_plant);
  text("--hil-config", &config::RunConfig::set_hil_config);
  text("--design-model", &config::RunConfig::set_design_model);
  text("--estimator", &config::RunConfig::set_estimator);
  text("--sensors", &config::RunConfig::set_sensors);
  text("--secure", &config::RunConfig::set_lab);
  text("--profile", &config::RunConfig::set_profile);
  // The controller in charge and its shadows replace the file's list.
  if (a.given("--controller") || a.given("--shadow")) {
    o.add_controller()->set_config(a.get("--controller"));
    for (const auto& s : a.list("--shadow")) o.add_controller()->set_config(s);
  }
  if (a.flag("--realtime")) o.set_mode(config::REALTIME);
  if (a.given("--rate")) o.set_rate_hz(a.number("--rate"));
  if (a.given("--deadline")) o.set_deadline_periods(a.integer("--deadline", 0, 4294967295));
  if (a.given("--hold-limit")) o.set_hold_limit_ms(a.number("--hold-limit"));
  if (a.flag("--no-auto-return")) o.set_auto_return(false);
  if (a.given("--auto-return-periods")) {
    o.set_auto_return_periods(a.integer("--auto-return-periods", 0, 4294967295));
  }
  if (a.given("--step-timeout")) o.set_step_timeout_s(a.number("--step-timeout"));
  if (a.given("--start-timeout")) o.set_start_timeout_s(a.number("--start-timeout"));
  if (a.given("--domain")) o.set_domain(a.integer("--domain", 0, 4294967295));
  return o;
}

json plan_json(const config::LoadedRun& run, const plan::RunPlan& p) {
  json j;
  j["run"] = run.path.empty() ? json(nullptr) : json(run.path);
  j["scenario"] = run.run.scenario();
  j["plant"] = run.run.plant();
  j["design_model"] = run.run.has_design_model() ? json(run.run.design_model()) : json(nullptr);
  j["mode"] = run.run.mode() == config::REALTIME ? "realtime" : "lockstep";
  j["period_s"] = p.period_s;
  j["secure"] = run.run.has_lab() ? json(run.run.lab()) : json(nullptr);
  j["controllers"] = json::array();
  for (const auto& c : run.controllers) {
    j["controllers"].push_back({{"config", c.config},
                                {"id", c.id},
                                {"self_tuning", c.self_tuning},
                                {"wire_ids", c.wire_ids}});
  }
  j["wire_ids"] = p.wire_ids;
  j["wire_configs"] = p.wire_configs;
  j["env"] = p.env;
  j["processes"] = json::array();
  for (const auto& proc : p.processes) {
    j["processes"].push_back({{"name", proc.name},
                              {"role", plan::role_name(proc.role)},
                              {"id", proc.id.empty() ? json(nullptr) : json(proc.id)},
                              {"identity", proc.identity},
                              {"argv", proc.argv}});
  }
  j["barrier"] = json::array();
  for (const auto& [key, peers] : p.barrier.expected()) {
    j["barrier"].push_back({{"process", key.process},
                            {"topic", key.topic},
                            {"writes", key.is_writer},
                            {"peers", peers}});
  }
  j["grants"] = json::array();
  for (const auto& g : p.grants) j["grants"].push_back(grant_json(g));
  return j;
}

std::vector<cli::Option> run_options() {
  return {{"--run", "NAME", "", "runs/NAME (deploy/config/runs) or a RunConfig file"},
          {"--scenario", "NAME", "test1", "scenarios/NAME or a path"},
          {"--plant", "NAME", "nonlinear", "plant/NAME, a path, or hil"},
          {"--hil-config", "NAME", "aero", "hil/NAME or a path"},
          {"--design-model", "FILE", "", "LQR and MPC designed against this plant file"},
          {"--controller", "NAME", "cascade", "the controller in charge"},
          {"--shadow", "A,B", "", "more controllers, the failover order"},
          {"--realtime", "", "", "on the wall clock instead of lockstep"},
          {"--rate", "HZ", "", "real time: the loop's rate"},
          {"--deadline", "N", "", "real time: periods to answer"},
          {"--hold-limit", "MS", "", "real time: the last command held this long"},
          {"--no-auto-return", "", "", "real time: the safe output stays until a select"},
          {"--auto-return-periods", "N", "", "real time: answers that end the safe output"},
          {"--estimator", "NAME", "passthrough", "estimators/NAME or a path"},
          {"--sensors", "NAME", "ideal", "sensors/NAME or a path"},
          {"--step-timeout", "S", "", "lockstep: wall time per period"},
          {"--start-timeout", "S", "", "wall time to wait for every process"},
          {"--secure", "DIR", "", "the lab (DDS-Security)"},
          {"--domain", "N", "", "the DDS domain"},
          {"--profile", "NAME", "", "the DDS profile: loopback or an XML file"},
          {"--bin", "DIR", "", "where the programs are (default: their bare names)"},
          {"--out", "DIR", "", "the run's directory"},
          cli::config_dir_option()};
}

// The run file (--run) with the options over it.
config::LoadedRun load(const cli::Args& a) {
  const std::string dir = cli::config_dir(a);
  const std::string run_file =
      a.get("--run").empty() ? "" : cli::resolve_config(a.get("--run"), "runs", dir);
  return config::load_run(run_file, options_of(a), dir);
}

int cmd_run(int argc, char** argv) {
  cli::Args a("aero_plan run",
              "The plan of one run: its processes in start order with their command lines, the "
              "controllers' ids (a self-tuning one's two), the start barrier's expectations and "
              "the grants of every identity, as JSON. The options are fields of the RunConfig "
              "(common/config/run.proto) over those of --run FILE.",
              run_options(), {}, "Exit status: 0; 2 for a bad run (file, line and field said).");
  a.parse(argc, argv, 2);
  const config::LoadedRun run = load(a);
  const plan::RunPlan p = plan::plan_run(run, {a.get("--bin"), a.get("--out")});
  std::cout << plan_json(run, p).dump(2) << "\n";
  return 0;
}

int cmd_systemd(int argc, char** argv) {
  cli::Args a("aero_plan systemd",
              "The run under systemd: the environment file every aero-* unit reads "
              "(<prefix>/etc/aero/aero.env), KEY=VALUE, and in its first lines the units to "
              "enable. The options are those of `aero_plan run`.",
              run_options(), {}, "Exit status: 0; 2 for a run the units cannot start.");
  a.parse(argc, argv, 2);
  const config::LoadedRun run = load(a);
  plan::SystemdPlan s;
  try {
    s = plan::plan_systemd(run, a.given("--out") ? a.get("--out") : "/var/lib/aero/run");
  } catch (const std::invalid_argument& e) {
    a.fail(e.what());
  }
  std::cout << "# The run " << (run.path.empty() ? "of the options" : run.path)
            << " under systemd, by aero_plan systemd (common/plan/run_plan.h). Enable:\n#  ";
  for (const auto& u : s.units) std::cout << " " << u;
  std::cout << "\n";
  for (const auto& [k, v] : s.env) {
    if (v.find_first_of(" \t\n\"'\\") != std::string::npos) {
      a.fail(k + " '" + v + "' has a space or a quote, which an environment file would split");
    }
    std::cout << k << "=" << v << "\n";
  }
  return 0;
}

int cmd_grant(int argc, char** argv) {
  cli::Args a("aero_plan grant",
              "What one identity of a lab may publish and subscribe to, as JSON (aero/command "
              "with its partitions apart).",
              {},
              {{"IDENTITY", "plant, estimator, setpoint, recorder, operator or controller.ID"}});
  a.parse(argc, argv, 2);
  try {
    std::cout << grant_json(plan::grant(a.positional("IDENTITY"))).dump(2) << "\n";
  } catch (const std::invalid_argument& e) {
    a.fail(e.what());
  }
  return 0;
}

int cmd_lab(int argc, char** argv) {
  cli::Args a(
      "aero_plan lab",
      "The identities a lab holds: every role, a controller.ID for each controller file "
      "of the configs (not the self-tuning ones: two ids from one process, which one "
      "identity per id cannot secure) and for each --controller ID.",
      {{"--controller", "ID", "", "one more controller id", true}, cli::config_dir_option()});
  a.parse(argc, argv, 2);
  const std::string dir = cli::config_dir(a);
  std::vector<std::string> ids;
  std::set<std::string> seen;
  for (const auto& name : config::config_names(dir, "controllers")) {
    const auto facts = config::controller_facts(name, "", dir);
    if (!facts.self_tuning && seen.insert(facts.id).second) ids.push_back(facts.id);
  }
  if (a.given("--controller")) {
    for (const auto& id : a.values("--controller")) {
      if (seen.insert(id).second) ids.push_back(id);
    }
  }
  std::cout << json{{"identities", plan::lab_identities(ids)}}.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  static const std::vector<cli::Command> kCommands = {
      {"run", "[--run NAME] [OPTIONS]", "the plan of one run"},
      {"systemd", "[--run NAME] [OPTIONS]", "the run's environment file for the units"},
      {"grant", "IDENTITY", "one identity's permissions"},
      {"lab", "[--controller ID]...", "the identities of a lab"}};
  const auto& c = cli::command(argc, argv, "aero_plan", kCommands,
                               "The loop's topology and a run's processes, from one planner.");
  try {
    if (c.name == "run") return cmd_run(argc, argv);
    if (c.name == "systemd") return cmd_systemd(argc, argv);
    if (c.name == "grant") return cmd_grant(argc, argv);
    return cmd_lab(argc, argv);
  } catch (const config::ConfigError& e) {
    std::cerr << "aero_plan: " << e.what() << "\n";
    return 2;
  }
}
