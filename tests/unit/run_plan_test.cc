// The planner (common/plan/run_plan.h) over the run's loader (common/config/run_loader.h): one
// RunConfig gives the processes and their command lines, the start barrier and the grants;
// a controller added to it shows in all three; a bad run names file, line and field.
#include "aero/plan/run_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "aero/config/text_proto.h"

namespace aero::plan {
namespace {

namespace fs = std::filesystem;
using V = std::vector<std::string>;

const std::string kConfigDir = AERO_CONFIG_DIR;

class RunPlanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("run_plan_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  config::LoadedRun load(const std::string& text, const config::RunConfig& options = {}) {
    return config::load_run(write("run.pbtxt", text), options, kConfigDir);
  }
  // The refusal of a run, its message.
  std::string refusal(const std::string& text, const config::RunConfig& options = {}) {
    try {
      load(text, options);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "(loaded)";
  }

  fs::path dir_;
};

const Process& named(const RunPlan& p, const std::string& name) {
  const auto it = std::find_if(p.processes.begin(), p.processes.end(),
                               [&](const Process& q) { return q.name == name; });
  if (it == p.processes.end()) throw std::runtime_error("no process " + name);
  return *it;
}

// The value after `option` in a command line, "" when it is not there.
std::string value_of(const Process& p, const std::string& option) {
  const auto it = std::find(p.argv.begin(), p.argv.end(), option);
  return it == p.argv.end() || it + 1 == p.argv.end() ? "" : *(it + 1);
}

V names(const RunPlan& p) {
  V out;
  for (const auto& q : p.processes) out.push_back(q.name);
  return out;
}

V identities(const RunPlan& p) {
  V out;
  for (const auto& g : p.grants) out.push_back(g.identity);
  return out;
}

std::uint32_t peers(const RunPlan& p, const std::string& process, const std::string& topic,
                    bool writes) {
  const auto& e = p.barrier.expected();
  const auto it = e.find({process, topic, writes});
  return it == e.end() ? 0 : it->second;
}

const std::string kTwo = R"(scenario: "test1"
controller { config: "cascade" }
controller { config: "lqr" }
)";

TEST_F(RunPlanTest, TheShippedTest1RunIsTheReadmesCommandLines) {
  const auto run = config::load_run(kConfigDir + "/runs/test1.pbtxt", {}, kConfigDir);
  const RunPlan p = plan_run(run, {"/b", "/o"});
  EXPECT_EQ(names(p), (V{"recorder", "setpoint", "estimator", "controller-cascade",
                         "controller-lqr", "controller-mpc", "controller-mrac", "plant"}));
  // What tools/aero run --shadow lqr,mpc,mrac started before the planner, word for word.
  EXPECT_EQ(named(p, "recorder").argv,
            (V{"/b/aero_recorder", "--out", "/o", "--scenario", "test1", "--plant", "nonlinear",
               "--estimator", "passthrough", "--controllers", "cascade,lqr,mpc,mrac",
               "--controller-configs", "cascade,lqr,mpc,mrac", "--mode", "lockstep"}));
  EXPECT_EQ(named(p, "setpoint").argv, (V{"/b/aero_setpoint", "--scenario", "test1"}));
  EXPECT_EQ(named(p, "estimator").argv, (V{"/b/aero_estimator", "--estimator", "passthrough",
                                           "--mode", "lockstep", "--period", "0.002"}));
  EXPECT_EQ(named(p, "controller-mpc").argv, (V{"/b/aero_controller", "--controller", "mpc", "--id",
                                                "mpc", "--mode", "lockstep", "--period", "0.002"}));
  EXPECT_EQ(
      named(p, "plant").argv,
      (V{"/b/aero_plant", "--plant", "nonlinear", "--backend", "sim", "--sensors", "ideal",
         "--scenario", "test1", "--controllers", "cascade,lqr,mpc,mrac", "--mode", "lockstep",
         "--latency-out", "/o/latency.json", "--step-timeout", "1", "--start-timeout", "30"}));
}

TEST_F(RunPlanTest, TheBarrierIsEveryAwaitedLinkWithItsPeers) {
  const RunPlan p = plan_run(load(kTwo), {});
  // Four followers of the status besides the two controllers: estimator, setpoint, recorder.
  EXPECT_EQ(peers(p, "plant", "aero/status", true), 5u);
  EXPECT_EQ(peers(p, "plant", "aero/sensors", true), 2u);
  EXPECT_EQ(peers(p, "plant", "aero/applied", true), 1u);
  EXPECT_EQ(peers(p, "plant", "aero/command", false), 2u);
  EXPECT_EQ(peers(p, "estimator", "aero/state", true), 3u);
  EXPECT_EQ(peers(p, "setpoint", "aero/setpoint", true), 3u);
  EXPECT_EQ(peers(p, "recorder", "aero/command", false), 2u);
  EXPECT_EQ(peers(p, "controller/lqr", "aero/command", true), 2u);
  EXPECT_EQ(peers(p, "controller/lqr", "aero/state", false), 1u);
  // Not waited for: the barrier's own reports, the operator's selects.
  EXPECT_EQ(peers(p, "plant", "aero/peers", true), 0u);
  EXPECT_EQ(peers(p, "plant", "aero/select", false), 0u);
  // 4 of the plant, 3 of the estimator, 2 of the setpoint, 6 of the recorder, 4 a controller.
  EXPECT_EQ(p.barrier.expected().size(), 4u + 3 + 2 + 6 + 2 * 4);
}

TEST_F(RunPlanTest, AControllerAddedToTheRunIsStartedAwaitedAndGranted) {
  const RunPlan before = plan_run(load(kTwo), {"/b", "/o"});
  const RunPlan after =
      plan_run(load(kTwo + "controller { config: \"mrac\" id: \"extra\" }\n"), {"/b", "/o"});
  // Started, under its id, before the plant; in the plant's and the recorder's order.
  ASSERT_EQ(after.processes.size(), before.processes.size() + 1);
  EXPECT_EQ(after.processes[5].name, "controller-extra");
  EXPECT_EQ(value_of(after.processes[5], "--controller"), "mrac");
  EXPECT_EQ(value_of(after.processes[5], "--id"), "extra");
  EXPECT_EQ(value_of(named(after, "plant"), "--controllers"), "cascade,lqr,extra");
  EXPECT_EQ(value_of(named(after, "recorder"), "--controllers"), "cascade,lqr,extra");
  EXPECT_EQ(value_of(named(after, "recorder"), "--controller-configs"), "cascade,lqr,mrac");
  // Awaited: its own links, and one more peer on every link at the other end.
  EXPECT_EQ(peers(before, "controller/extra", "aero/command", true), 0u);
  EXPECT_EQ(peers(after, "controller/extra", "aero/command", true), 2u);
  EXPECT_EQ(peers(after, "controller/extra", "aero/status", false), 1u);
  EXPECT_EQ(peers(after, "plant", "aero/command", false),
            peers(before, "plant", "aero/command", false) + 1);
  EXPECT_EQ(peers(after, "plant", "aero/status", true),
            peers(before, "plant", "aero/status", true) + 1);
  EXPECT_EQ(peers(after, "estimator", "aero/state", true),
            peers(before, "estimator", "aero/state", true) + 1);
  EXPECT_EQ(after.barrier.expected().size(), before.barrier.expected().size() + 4);
  // Granted: an identity of its own that commands in its own partition only.
  V want = identities(before);
  want.insert(want.end() - 1, "controller.extra");
  EXPECT_EQ(identities(after), want);
  const Grant g = grant("controller.extra");
  EXPECT_EQ(g.command_publish, "aero.controller.extra");
  EXPECT_EQ(g.command_subscribe, "");
}

std::string env_of(const SystemdPlan& s, const std::string& key) {
  for (const auto& [k, v] : s.env) {
    if (k == key) return v;
  }
  return "(none)";
}

TEST_F(RunPlanTest, UnderSystemdAnAddedControllerIsAUnitAndInTheOrder) {
  const SystemdPlan before = plan_systemd(load(kTwo), "/var/lib/aero/run");
  const SystemdPlan after = plan_systemd(load(kTwo + "controller { config: \"mrac\" }\n"), "/r");
  EXPECT_EQ(env_of(before, "AERO_CONTROLLERS"), "cascade,lqr");
  EXPECT_EQ(env_of(after, "AERO_CONTROLLERS"), "cascade,lqr,mrac");
  EXPECT_EQ(env_of(after, "AERO_OUT"), "/r");
  EXPECT_EQ(env_of(after, "AERO_PERIOD"), "0.002");
  EXPECT_EQ(env_of(after, "AERO_BACKEND"), "sim");
  V want = before.units;
  want.push_back("aero-controller@mrac.service");
  EXPECT_EQ(after.units, want);
  // What a unit cannot say is refused, not dropped: an id that is not the config's name.
  EXPECT_THROW(plan_systemd(load(kTwo + "controller { config: \"mrac\" id: \"x\" }\n"), "/r"),
               std::invalid_argument);
  EXPECT_THROW(plan_systemd(load("controller { config: \"lqr_self_tuning\" }\n"), "/r"),
               std::invalid_argument);
  EXPECT_THROW(plan_systemd(load(kTwo + "deadline_periods: 3\nmode: REALTIME\n"), "/r"),
               std::invalid_argument);
}

TEST_F(RunPlanTest, ASelfTuningControllerIsOneProcessAndTwoIds) {
  const RunPlan p = plan_run(load("controller { config: \"lqr_self_tuning\" }\n"
                                  "controller { config: \"cascade\" }\n"),
                             {});
  EXPECT_EQ(p.wire_ids, (V{"stlqr-a", "stlqr-b", "cascade"}));
  EXPECT_EQ(p.wire_configs, (V{"lqr_self_tuning", "lqr_self_tuning", "cascade"}));
  EXPECT_EQ(names(p), (V{"recorder", "setpoint", "estimator", "controller-stlqr",
                         "controller-cascade", "plant"}));
  EXPECT_EQ(value_of(named(p, "controller-stlqr"), "--id"), "stlqr");
  EXPECT_EQ(value_of(named(p, "plant"), "--controllers"), "stlqr-a,stlqr-b,cascade");
  EXPECT_EQ(peers(p, "controller/stlqr-b", "aero/command", true), 2u);
  EXPECT_EQ(peers(p, "plant", "aero/command", false), 3u);
}

TEST_F(RunPlanTest, OptionsOverTheFile) {
  config::RunConfig o;
  o.set_mode(config::REALTIME);
  o.set_rate_hz(1000);
  o.set_plant("hil");
  o.add_controller()->set_config("mpc");
  o.set_lab(kConfigDir);  // not a lab: refused below; the rest first
  o.clear_lab();
  const RunPlan p = plan_run(load(kTwo, o), {"", "/o"});
  EXPECT_EQ(p.wire_ids, V{"mpc"});
  EXPECT_EQ(p.period_s, "0.001");
  const Process& plant = named(p, "plant");
  EXPECT_EQ(plant.argv[0], "aero_plant");
  EXPECT_EQ(value_of(plant, "--plant"), "");  // the rig is no model
  EXPECT_EQ(value_of(plant, "--backend"), "hil");
  EXPECT_EQ(value_of(plant, "--hil-config"), "aero");
  EXPECT_EQ(value_of(plant, "--rate"), "1000");
  EXPECT_EQ(value_of(plant, "--mode"), "realtime");
  EXPECT_EQ(value_of(plant, "--step-timeout"), "0.02");  // the board's 50 periods
}

TEST_F(RunPlanTest, GrantsAreTheTopologysLinks) {
  const Grant plant = grant("plant");
  EXPECT_EQ(plant.publish, (V{"aero/sensors", "aero/applied", "aero/status", "aero/peers"}));
  EXPECT_EQ(plant.subscribe, (V{"aero/select", "aero/peers"}));
  EXPECT_EQ(plant.command_subscribe, "aero.controller.*");
  const Grant recorder = grant("recorder");
  EXPECT_EQ(recorder.publish, V{"aero/peers"});
  EXPECT_EQ(recorder.subscribe,
            (V{"aero/sensors", "aero/state", "aero/applied", "aero/setpoint", "aero/status"}));
  const Grant op = grant("operator");
  EXPECT_EQ(op.publish, V{"aero/select"});
  EXPECT_EQ(op.subscribe, V{"aero/status"});
  EXPECT_EQ(op.command_publish + op.command_subscribe, "");
  EXPECT_THROW(grant("rogue"), std::invalid_argument);
  EXPECT_EQ(lab_identities({"a"}),
            (V{"plant", "estimator", "setpoint", "recorder", "operator", "controller.a"}));
}

TEST_F(RunPlanTest, ABadRunNamesFileLineAndField) {
  const std::string file = (dir_ / "run.pbtxt").string();
  EXPECT_NE(refusal("scenario: \"test1\"\nrate_hz: 1000\n").find(file + ":2: field 'rate_hz'"),
            std::string::npos);
  const std::string unknown = refusal(kTwo + "controller { config: \"nope\" }\n");
  EXPECT_NE(unknown.find(file + ":4: field 'controller[2].config'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("unknown controllers 'nope'; valid: cascade"), std::string::npos);
  EXPECT_NE(refusal("scenario: \"nope\"\n").find("unknown scenarios 'nope'"), std::string::npos);
  EXPECT_NE(refusal("domain: 400\n").find(file + ":1: field 'domain'"), std::string::npos);
  EXPECT_NE(refusal(kTwo + "controller { config: \"lqr\" }\n").find("gives the id 'lqr' again"),
            std::string::npos);
  std::string nine;
  for (const char* c :
       {"cascade", "lqr", "mpc", "mrac", "mrac_mit", "mrac_fixed", "lqr_tuned", "mpc_tuned"}) {
    nine += std::string("controller { config: \"") + c + "\" }\n";
  }
  EXPECT_EQ(refusal(nine), "(loaded)");
  EXPECT_NE(refusal(nine + "controller { config: \"mrac_tuned\" }\n").find("at most 8"),
            std::string::npos);
  // The options are named as the command line.
  config::RunConfig o;
  o.set_rate_hz(5);
  o.set_mode(config::REALTIME);
  EXPECT_NE(refusal(kTwo, o).find("the command line:"), std::string::npos);
  EXPECT_NE(refusal(kTwo, o).find("field 'rate_hz'"), std::string::npos);
}

TEST_F(RunPlanTest, ASelfTuningControllerIsNotSecured) {
  fs::create_directories(dir_ / "lab/ca");
  write("lab/ca/identity_ca.pem", "x");
  write("lab/governance.p7s", "x");
  config::RunConfig o;
  o.set_lab((dir_ / "lab").string());
  EXPECT_EQ(refusal(kTwo, o), "(loaded)");
  EXPECT_NE(refusal("controller { config: \"mpc_self_tuning\" }\n", o)
                .find("field 'controller[0].config' is a self-tuning controller"),
            std::string::npos);
  o.set_lab((dir_ / "nolab").string());
  EXPECT_NE(refusal(kTwo, o).find("is not a lab"), std::string::npos);
}

}  // namespace
}  // namespace aero::plan
