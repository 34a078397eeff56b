#include "aero/plan/run_plan.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "aero/secure/security_files.h"

namespace aero::plan {
namespace {

using Args = std::vector<std::string>;

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ",") + s;
  return out;
}

void append(Args& to, const Args& more) { to.insert(to.end(), more.begin(), more.end()); }

struct Common {
  Args timing, secure, redesign;
};

Common common_args(const config::RunConfig& run) {
  Common c;
  c.timing = {"--mode", run.mode() == config::REALTIME ? "realtime" : "lockstep"};
  if (run.has_rate_hz()) append(c.timing, {"--rate", number_text(run.rate_hz())});
  if (run.has_lab()) c.secure = {"--secure", run.lab()};
  if (run.has_design_model()) c.redesign = {"--design-model", run.design_model()};
  return c;
}

Args plant_args(const config::RunConfig& run, const std::string& order, const Common& c,
                const Places& places) {
  const bool hil = run.plant() == "hil";
  Args a;
  if (!hil) append(a, {"--plant", run.plant()});
  if (hil) {
    append(a, {"--backend", "hil", "--hil-config", run.hil_config()});
  } else {
    append(a, {"--backend", "sim"});
  }
  append(a, {"--sensors", run.sensors(), "--scenario", run.scenario(), "--controllers", order});
  append(a, c.timing);
  if (run.has_deadline_periods()) append(a, {"--deadline", std::to_string(run.deadline_periods())});
  if (run.has_hold_limit_ms()) append(a, {"--hold-limit", number_text(run.hold_limit_ms())});
  if (!run.auto_return()) a.push_back("--no-auto-return");
  if (run.has_auto_return_periods()) {
    append(a, {"--auto-return-periods", std::to_string(run.auto_return_periods())});
  }
  // The rig's board buffers only 50 periods: a lockstep answer is owed within 0.02 s.
  const double step_timeout_s = run.has_step_timeout_s() ? run.step_timeout_s() : hil ? 0.02 : 1;
  append(a, {"--latency-out", places.out_dir + "/latency.json", "--step-timeout",
             number_text(step_timeout_s), "--start-timeout", number_text(run.start_timeout_s())});
  append(a, c.secure);
  return a;
}

std::string program(const Places& places, const std::string& name) {
  return places.bin_dir.empty() ? name : places.bin_dir + "/" + name;
}

}  // namespace

std::string number_text(double value) {
  char buf[32];
  // At least the integer digits, so that 1000 is "1000", not "1e+03".
  int digits = 1;
  for (double v = std::fabs(value); v >= 10 && digits < 17; v /= 10) ++digits;
  for (; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  return buf;
}

RunPlan plan_run(const config::LoadedRun& loaded, const Places& places) {
  const config::RunConfig& run = loaded.run;
  RunPlan p;
  p.wire_ids = loaded.wire_ids();
  p.wire_configs = loaded.wire_configs();
  // The scenario's 500 Hz unless a real-time run says its rate.
  p.period_s = "0.002";
  if (run.has_rate_hz()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", 1 / run.rate_hz());
    p.period_s = buf;
  }
  const std::string order = joined(p.wire_ids);
  const Common c = common_args(run);

  Args recorder = {program(places, "aero_recorder"),
                   "--out",
                   places.out_dir,
                   "--scenario",
                   run.scenario(),
                   "--plant",
                   run.plant(),
                   "--estimator",
                   run.estimator(),
                   "--controllers",
                   order,
                   "--controller-configs",
                   joined(p.wire_configs)};
  append(recorder, c.redesign);
  append(recorder, c.timing);
  append(recorder, c.secure);
  p.processes.push_back({"recorder", Role::kRecorder, "", "recorder", recorder});

  Args setpoint = {program(places, "aero_setpoint"), "--scenario", run.scenario()};
  append(setpoint, c.secure);
  p.processes.push_back({"setpoint", Role::kSetpoint, "", "setpoint", setpoint});

  Args estimator = {program(places, "aero_estimator"),
                    "--estimator",
                    run.estimator(),
                    "--mode",
                    c.timing[1],
                    "--period",
                    p.period_s};
  append(estimator, c.secure);
  p.processes.push_back({"estimator", Role::kEstimator, "", "estimator", estimator});

  for (const auto& ctl : loaded.controllers) {
    Args a = {program(places, "aero_controller"),
              "--controller",
              ctl.config,
              "--id",
              ctl.id,
              "--mode",
              c.timing[1],
              "--period",
              p.period_s};
    append(a, c.redesign);
    append(a, c.secure);
    p.processes.push_back({"controller-" + ctl.id, Role::kController, ctl.id,
                           secure::controller_identity(ctl.id), a});
  }

  Args plant = {program(places, "aero_plant")};
  append(plant, plant_args(run, order, c, places));
  p.processes.push_back({"plant", Role::kPlant, "", "plant", plant});

  p.env = {{"AERO_DOMAIN_ID", std::to_string(run.domain())}, {"AERO_DDS_PROFILE", run.profile()}};
  p.barrier = start_barrier(p.wire_ids);
  for (const auto& proc : p.processes) p.grants.push_back(grant(proc.identity));
  return p;
}

SystemdPlan plan_systemd(const config::LoadedRun& loaded, const std::string& out_dir) {
  const config::RunConfig& run = loaded.run;
  for (const auto& c : loaded.controllers) {
    if (c.config.find('/') != std::string::npos || c.id != c.config) {
      throw std::invalid_argument("controller '" + c.config + "' (id '" + c.id +
                                  "'): aero-controller@NAME starts a config by its name, under "
                                  "its own id; name a config whose id is its name");
    }
  }
  if (run.has_rate_hz() || run.has_deadline_periods() || run.has_hold_limit_ms() ||
      !run.auto_return() || run.has_auto_return_periods() || run.has_step_timeout_s() ||
      run.has_design_model()) {
    throw std::invalid_argument(
        "the units pass no --rate, --deadline, --hold-limit, --auto-return, --step-timeout or "
        "--design-model: a run with them is for tools/aero run");
  }
  const RunPlan p = plan_run(loaded, {"", out_dir});
  const bool hil = run.plant() == "hil";
  SystemdPlan s;
  s.env = {{"AERO_DOMAIN_ID", std::to_string(run.domain())},
           {"AERO_DDS_PROFILE", run.profile()},
           {"AERO_SECURE_DIR", run.lab()},
           {"AERO_SCENARIO", run.scenario()},
           {"AERO_CONTROLLERS", joined(p.wire_ids)},
           {"AERO_MODE", run.mode() == config::REALTIME ? "realtime" : "lockstep"},
           {"AERO_PERIOD", p.period_s},
           {"AERO_BACKEND", hil ? "hil" : "sim"},
           {"AERO_PLANT", hil ? "nonlinear" : run.plant()},
           {"AERO_HIL_CONFIG", run.hil_config()},
           {"AERO_SENSORS", run.sensors()},
           {"AERO_ESTIMATOR", run.estimator()},
           {"AERO_OUT", out_dir}};
  s.units = {"aero-plant.service", "aero-estimator.service", "aero-setpoint.service",
             "aero-recorder.service"};
  for (const auto& c : loaded.controllers)
    s.units.push_back("aero-controller@" + c.config + ".service");
  return s;
}

}  // namespace aero::plan
