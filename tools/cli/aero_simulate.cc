// aero_simulate: the whole loop in one process (no DDS), for quick sweeps and as the
// reference the DDS lockstep run must equal.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/config/text_proto.h"
#include "aero/sim/closed_loop.h"
#include "aero/util/csv.h"

using namespace aero;

namespace {

const char* kUsage =
    "usage: aero_simulate [--scenario NAME] [--plant NAME] [--controller NAME]\n"
    "                     [--sensors NAME] [--estimator NAME] [--json]\n"
    "                     [--design-model FILE] [--trace-csv FILE]\n\n"
    "Runs plant, sensors, estimator and controller in one process, in the order of the\n"
    "lockstep DDS run, and prints the performance index (Eq. 159).\n\n"
    "  --scenario NAME    deploy/config/scenarios/NAME.pbtxt or a path (default test1)\n"
    "  --plant NAME       deploy/config/plant/NAME.pbtxt or a path (default nonlinear)\n"
    "  --controller NAME  deploy/config/controllers/NAME.pbtxt or a path (default cascade)\n"
    "  --sensors NAME     deploy/config/sensors/NAME.pbtxt (default ideal)\n"
    "  --estimator NAME   deploy/config/estimators/NAME.pbtxt (default passthrough)\n"
    "  --json             print {\"pi\":...,\"steps\":...} with 17 significant digits\n"
    "  --design-model FILE  design an lqr or mpc controller on this plant file instead of\n"
    "                     the one its tuning names (a linear model as it is, a nonlinear one,\n"
    "                     aero_sysid's DIR/model.pbtxt too, by its linear design); the rest\n"
    "                     of the tuning is kept\n"
    "  --trace-csv FILE   write the run as t,v0,v1,pitch,yaw,pitch_rate,yaw_rate, the CSV\n"
    "                     aero_sysid reads: per period the voltages applied over it, the\n"
    "                     encoder angles the sensor model gave at its start and the\n"
    "                     estimator's rates (what `tools/aero export` writes for a DDS run)\n";

std::string resolve(const std::string& dir, const std::string& name, const std::string& sub) {
  if (name.find('/') != std::string::npos || name.find(".pbtxt") != std::string::npos) {
    return name;
  }
  return dir + "/" + sub + "/" + name + ".pbtxt";
}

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
  std::string scenario = "test1", plant = "nonlinear", controller = "cascade";
  std::string sensors_name = "ideal", estimator_name = "passthrough";
  std::string design_model, trace_csv;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "aero_simulate: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--scenario") {
      scenario = value();
    } else if (a == "--plant") {
      plant = value();
    } else if (a == "--controller") {
      controller = value();
    } else if (a == "--sensors") {
      sensors_name = value();
    } else if (a == "--estimator") {
      estimator_name = value();
    } else if (a == "--design-model") {
      design_model = value();
    } else if (a == "--trace-csv") {
      trace_csv = value();
    } else if (a == "--json") {
      json = true;
    } else {
      std::cerr << "aero_simulate: unknown option '" << a << "'\n" << kUsage;
      return 2;
    }
  }
  const char* env = std::getenv("AERO_CONFIG_DIR");
  const std::string dir = env && *env ? env : AERO_CONFIG_DIR;
  try {
    const Scenario s = config::load_scenario(resolve(dir, scenario, "scenarios"));
    const auto p = config::load_plant(resolve(dir, plant, "plant"));
    const LoadedController loaded = load_controller_config(resolve(dir, controller, "controllers"));
    if (!design_model.empty() && loaded.algorithm != "lqr" && loaded.algorithm != "mpc" &&
        loaded.algorithm != "self_tuning") {
      throw config::ConfigError("--design-model applies to lqr and mpc; " + loaded.path +
                                " is a '" + loaded.algorithm + "' controller");
    }
    const std::unique_ptr<Controller> c = make_controller(loaded, dir, design_model);
    PlantSimulator sim(p.model, s.period_s);
    auto sensors = make_sensor_model(sensors_name, dir);
    RecordingSensors recording(*sensors);
    auto estimator = make_estimator(estimator_name, dir);
    ClosedLoopOptions options;
    options.keep_trace = !trace_csv.empty();
    SensorModel& measured = trace_csv.empty() ? *sensors : static_cast<SensorModel&>(recording);
    const ClosedLoopResult r = run_closed_loop(s, sim, measured, *estimator, *c, options);
    if (!trace_csv.empty()) write_trace_csv(trace_csv, r, recording.readings());
    if (json) {
      std::printf(
          "{\"scenario\":\"%s\",\"plant\":\"%s\",\"controller\":\"%s\",\"pi\":%.17g,"
          "\"steps\":%llu,\"max_abs_pitch_deg\":%.6g}\n",
          s.name.c_str(), p.name.c_str(), controller.c_str(), r.performance_index,
          static_cast<unsigned long long>(r.steps), rad_to_deg(r.max_abs_pitch_rad));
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
