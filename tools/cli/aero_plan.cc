// aero_plan: what a run starts and how, from its RunConfig (common/plan/run_plan.h), as JSON
// the shell reads with jq (its schema: tool_output.proto's RunPlanOutput, PlanGrant,
// LabIdentities): the launcher takes its processes from `run`, tools/aero secure its permissions
// from `grant` and a lab's identities from `lab`. No shell reads a .pbtxt.
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/run_loader.h"
#include "aero/config/text_proto.h"
#include "aero/config/tool_output.pb.h"
#include "aero/plan/run_plan.h"
#include "aero/report/json.h"

namespace {

using namespace aero;

report::PlanGrant grant_message(const plan::Grant& g) {
  report::PlanGrant m;
  m.set_identity(g.identity);
  for (const auto& t : g.publish) m.add_publish(t);
  for (const auto& t : g.subscribe) m.add_subscribe(t);
  if (!g.command_publish.empty()) m.set_command_publish(g.command_publish);
  if (!g.command_subscribe.empty()) m.set_command_subscribe(g.command_subscribe);
  return m;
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

report::RunPlanOutput plan_message(const config::LoadedRun& run, const plan::RunPlan& p) {
  report::RunPlanOutput m;
  if (!run.path.empty()) m.set_run(run.path);
  m.set_scenario(run.run.scenario());
  m.set_plant(run.run.plant());
  if (run.run.has_design_model()) m.set_design_model(run.run.design_model());
  m.set_mode(run.run.mode() == config::REALTIME ? "realtime" : "lockstep");
  m.set_period_s(p.period_s);
  if (run.run.has_lab()) m.set_secure(run.run.lab());
  for (const auto& c : run.controllers) {
    report::PlanController* pc = m.add_controllers();
    pc->set_config(c.config);
    pc->set_id(c.id);
    pc->set_self_tuning(c.self_tuning);
    for (const auto& id : c.wire_ids) pc->add_wire_ids(id);
  }
  for (const auto& id : p.wire_ids) m.add_wire_ids(id);
  for (const auto& c : p.wire_configs) m.add_wire_configs(c);
  for (const auto& [k, v] : p.env) (*m.mutable_env())[k] = v;
  for (const auto& proc : p.processes) {
    report::PlanProcess* pp = m.add_processes();
    pp->set_name(proc.name);
    pp->set_role(plan::role_name(proc.role));
    if (!proc.id.empty()) pp->set_id(proc.id);
    pp->set_identity(proc.identity);
    for (const auto& arg : proc.argv) pp->add_argv(arg);
  }
  for (const auto& [key, peers] : p.barrier.expected()) {
    report::PlanBarrierLink* l = m.add_barrier();
    l->set_process(key.process);
    l->set_topic(key.topic);
    l->set_writes(key.is_writer);
    l->set_peers(peers);
  }
  for (const auto& g : p.grants) *m.add_grants() = grant_message(g);
  return m;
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
  std::cout << report::to_json(plan_message(run, p)) << "\n";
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
    std::cout << report::to_json(grant_message(plan::grant(a.positional("IDENTITY")))) << "\n";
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
  report::LabIdentities lab;
  for (const auto& identity : plan::lab_identities(ids)) lab.add_identities(identity);
  std::cout << report::to_json(lab) << "\n";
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
