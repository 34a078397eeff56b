// aero_simulate: the whole loop in one process (no DDS), for quick sweeps and as the
// reference the DDS lockstep run must equal.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/config/text_proto.h"
#include "aero/config/tool_output.pb.h"
#include "aero/report/json.h"
#include "aero/sim/closed_loop.h"
#include "aero/util/csv.h"

using namespace aero;

namespace {

// Keeps what the sensors gave each period: the trace holds the true state and the estimate,
// but identification must see the encoder angles as measured (quantised, offset).
class RecordingSensors final : public SensorModel {
 public:
  explicit RecordingSensors(SensorModel& inner) : inner_(inner) {}
  SensorReading measure(std::uint64_t k, std::int64_t t_ns, const StateVector& x,
                        const InputVector& applied) override {
    SensorReading r = inner_.measure(k, t_ns, x, applied);
    if (k >= readings_.size()) readings_.resize(k + 1);
    readings_[k] = r;
    return r;
  }
  void reset() override {
    inner_.reset();
    readings_.clear();
  }
  const std::vector<SensorReading>& readings() const { return readings_; }

 private:
  SensorModel& inner_;
  std::vector<SensorReading> readings_;
};

void write_trace_csv(const std::string& path, const ClosedLoopResult& r,
                     const std::vector<SensorReading>& readings) {
  std::vector<std::vector<double>> rows;
  rows.reserve(r.trace.size());
  for (const TraceSample& s : r.trace) {
    const SensorReading& m = readings.at(s.k);
    rows.push_back({s.t_s, s.u[kV0], s.u[kV1], m.pitch_rad, m.yaw_rad, s.x_estimate[kPitchRate],
                    s.x_estimate[kYawRate]});
  }
  write_csv(path, {"t", "v0", "v1", "pitch", "yaw", "pitch_rate", "yaw_rate"}, rows);
}

}  // namespace

int main(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_simulate",
      "Runs plant, sensors, estimator and controller in one process, in the order of the lockstep "
      "DDS run, and prints the performance index (Eq. 159). Each NAME is one of the configs' "
      "(--config-dir) or a path.",
      {
          {"--scenario", "NAME", "test1", "scenarios/NAME.pbtxt"},
          {"--plant", "NAME", "nonlinear", "plant/NAME.pbtxt"},
          {"--controller", "NAME", "cascade", "controllers/NAME.pbtxt"},
          {"--sensors", "NAME", "ideal", "sensors/NAME.pbtxt"},
          {"--estimator", "NAME", "passthrough", "estimators/NAME.pbtxt"},
          {"--json", "", "",
           "print the result as JSON (common/config/tool_output.proto: pi, steps, ...)"},
          {"--design-model", "FILE", "",
           "design an lqr or mpc controller on this plant file instead of the one its tuning "
           "names (a linear model as it is, a nonlinear one, aero_sysid's DIR/model.pbtxt too, by "
           "its linear design); the rest of the tuning is kept"},
          {"--trace-csv", "FILE", "",
           "write the run as t,v0,v1,pitch,yaw,pitch_rate,yaw_rate, the CSV aero_sysid reads: per "
           "period the voltages applied over it, the encoder angles the sensor model gave at its "
           "start and the estimator's rates (what `tools/aero export` writes for a DDS run)"},
          cli::config_dir_option(),
      });
  const std::string& controller = args.get("--controller");
  const std::string& design_model = args.get("--design-model");
  const std::string& trace_csv = args.get("--trace-csv");
  try {
    const std::string dir = cli::config_dir(args.get("--config-dir"));
    const auto resolve = [&](const std::string& name, const std::string& sub) {
      return cli::resolve_config(name, sub, dir);
    };
    const Scenario s = config::load_scenario(resolve(args.get("--scenario"), "scenarios"));
    const auto p = config::load_plant(resolve(args.get("--plant"), "plant"));
    const LoadedController loaded = load_controller_config(resolve(controller, "controllers"));
    if (!design_model.empty() && loaded.algorithm != "lqr" && loaded.algorithm != "mpc" &&
        loaded.algorithm != "self_tuning") {
      throw config::ConfigError("--design-model applies to lqr and mpc; " + loaded.path +
                                " is a '" + loaded.algorithm + "' controller");
    }
    const std::unique_ptr<Controller> c = make_controller(loaded, dir, design_model);
    PlantSimulator sim(p.model, s.period_s);
    auto sensors = make_sensor_model(args.get("--sensors"), dir);
    RecordingSensors recording(*sensors);
    auto estimator = make_estimator(args.get("--estimator"), dir);
    ClosedLoopOptions options;
    options.keep_trace = !trace_csv.empty();
    SensorModel& measured = trace_csv.empty() ? *sensors : static_cast<SensorModel&>(recording);
    const ClosedLoopResult r = run_closed_loop(s, sim, measured, *estimator, *c, options);
    if (!trace_csv.empty()) write_trace_csv(trace_csv, r, recording.readings());
    if (args.flag("--json")) {
      aero::report::SimulateResult out;
      out.set_scenario(s.name);
      out.set_plant(p.name);
      out.set_controller(controller);
      out.set_pi(r.performance_index);
      out.set_steps(r.steps);
      out.set_max_abs_pitch_deg(rad_to_deg(r.max_abs_pitch_rad));
      std::puts(aero::report::to_json(out, aero::report::JsonLayout::kCompact).c_str());
    } else {
      std::printf("%s on %s with %s: PI %.6f rad^2 s over %llu periods, max |pitch| %.1f deg\n",
                  s.name.c_str(), p.name.c_str(), controller.c_str(), r.performance_index,
                  static_cast<unsigned long long>(r.steps), rad_to_deg(r.max_abs_pitch_rad));
    }
    return 0;
  } catch (const config::ConfigError& e) {
    std::cerr << "aero_simulate: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "aero_simulate: " << e.what() << "\n";
    return 1;
  }
}
