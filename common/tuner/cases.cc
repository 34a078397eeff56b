#include "aero/tuner/cases.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "aero/config/estimator_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"

namespace aero::tuner {
namespace {

std::string stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

bool is_path(const std::string& name) {
  return name.find('/') != std::string::npos ||
         (name.size() > 6 && name.compare(name.size() - 6, 6, ".pbtxt") == 0);
}

}  // namespace

std::string config_path(const std::string& config_dir, const std::string& kind,
                        const std::string& name) {
  if (is_path(name) && std::filesystem::is_regular_file(name)) return name;
  const std::string path = config_dir + "/" + kind + "/" + name + ".pbtxt";
  if (!name.empty() && !is_path(name) && std::filesystem::is_regular_file(path)) return path;
  std::vector<std::string> known;
  if (std::filesystem::is_directory(config_dir + "/" + kind)) {
    for (const auto& e : std::filesystem::directory_iterator(config_dir + "/" + kind)) {
      if (e.path().extension() == ".pbtxt") known.push_back(e.path().stem().string());
    }
  }
  std::sort(known.begin(), known.end());
  std::string list;
  for (const std::string& k : known) list += " " + k;
  throw std::invalid_argument("'" + name + "' is not a file nor one of " + config_dir + "/" + kind +
                              ":" + list);
}

std::vector<CaseSpec> table_cases(const std::string& config_dir, const std::string& identified) {
  std::vector<CaseSpec> out;
  const std::string plants = config_dir + "/plant/", scenarios = config_dir + "/scenarios/";
  for (const std::string plant : {"linear", "nonlinear"}) {
    out.push_back({plant + "_test1", plants + plant + ".pbtxt", scenarios + "test1.pbtxt"});
    out.push_back({plant + "_test2", plants + plant + "_damaged.pbtxt", scenarios + "test1.pbtxt"});
    out.push_back(
        {plant + "_test1_edited", plants + plant + ".pbtxt", scenarios + "test1_edited.pbtxt"});
  }
  if (!identified.empty()) {
    out.push_back({"identified_test1", identified, scenarios + "test1.pbtxt"});
    out.push_back({"identified_test1_edited", identified, scenarios + "test1_edited.pbtxt"});
  }
  return out;
}

std::vector<CaseSpec> cases_by_name(const std::string& config_dir,
                                    const std::vector<std::string>& names,
                                    const std::string& identified) {
  const std::vector<CaseSpec> table = table_cases(config_dir, identified);
  std::vector<CaseSpec> out;
  for (const std::string& n : names) {
    const auto it =
        std::find_if(table.begin(), table.end(), [&](const CaseSpec& c) { return c.name == n; });
    if (it != table.end()) {
      out.push_back(*it);
      continue;
    }
    const auto colon = n.find(':');
    if (colon == std::string::npos) {
      std::string list;
      for (const CaseSpec& c : table) list += " " + c.name;
      throw std::invalid_argument("case '" + n + "' is not PLANT:SCENARIO nor one of:" + list);
    }
    const std::string plant = config_path(config_dir, "plant", n.substr(0, colon));
    const std::string scenario = config_path(config_dir, "scenarios", n.substr(colon + 1));
    out.push_back({stem(plant) + "_" + stem(scenario), plant, scenario});
  }
  return out;
}

std::vector<CaseSpec> case_product(const std::string& config_dir,
                                   const std::vector<std::string>& plants,
                                   const std::vector<std::string>& scenarios) {
  std::vector<CaseSpec> out;
  for (const std::string& p : plants) {
    const std::string plant = config_path(config_dir, "plant", p);
    for (const std::string& s : scenarios) {
      const std::string scenario = config_path(config_dir, "scenarios", s);
      out.push_back({stem(plant) + "_" + stem(scenario), plant, scenario});
    }
  }
  return out;
}

LoadedCase load_case(const CaseSpec& spec) {
  LoadedCase c{spec, config::load_plant(spec.plant_file), config::load_scenario(spec.scenario_file),
               nullptr};
  c.sim = std::make_shared<PlantSimulator>(c.plant.model, c.scenario.period_s);
  return c;
}

ClosedLoopResult run_case(const LoadedCase& c, const LoadedController& controller,
                          const RunSetup& setup, bool keep_trace, const std::string& design_model) {
  auto ctrl = make_controller(controller, setup.config_dir, design_model);
  auto sensors = make_sensor_model(setup.sensors, setup.config_dir, setup.noise_seed);
  auto estimator = make_estimator(setup.estimator, setup.config_dir);
  ClosedLoopOptions options;
  options.keep_trace = keep_trace;
  return run_closed_loop(c.scenario, *c.sim, *sensors, *estimator, *ctrl, options);
}

BoundAnchor anchor_of(const std::string& name, const ClosedLoopResult& run) {
  if (run.trace.size() != run.steps) {
    throw std::invalid_argument("anchor_of: the run of '" + name + "' kept no trace");
  }
  BoundAnchor a{name, {}};
  a.commands.reserve(run.trace.size());
  for (const TraceSample& s : run.trace) a.commands.push_back(s.u);
  return a;
}

PerformanceBound anchored_bound(const LoadedCase& c, const std::vector<NamedRun>& runs,
                                const BoundOptions& options, const BoundSeed& seed,
                                const BoundProgress& progress) {
  const NamedRun* best = nullptr;
  for (const NamedRun& r : runs) {
    if (std::isfinite(r.run->performance_index) &&
        (!best || r.run->performance_index < best->run->performance_index)) {
      best = &r;
    }
  }
  if (!best) throw std::invalid_argument("anchored_bound: no run with a finite index");
  const BoundAnchor anchor = anchor_of(best->name, *best->run);
  PerformanceBound b =
      compute_bound(*c.sim, c.scenario, options, StateVector::Zero(), seed, progress, &anchor);
  b.anchored_index = b.performance_index;
  // Convex, the bound chained from its own optimum is exact and takes a second; from states
  // no controller reached, it can be lower than the anchored one (linear Test 2: 0.5 %).
  if (bound_is_exact(c.plant.params) && !c.plant.model->has_delay()) {
    const PerformanceBound chained = compute_bound(*c.sim, c.scenario, options);
    b.chained_index = chained.performance_index;
    if (chained.converged && chained.performance_index < b.performance_index) {
      b.performance_index = chained.performance_index;
      b.converged = chained.converged;
      b.gap = chained.gap;
      b.segments = chained.segments;
    }
  }
  return b;
}

bool bound_is_exact(const PlantParams& p) {
  if (p.body != BodyKind::kLinear) return false;
  const LinearBodyParams& l = p.linear;
  if (l.gravity_sine_rad_s2 != 0.0 || l.centrifugal_gain != 0.0 ||
      l.yaw_inertia_pitch_exponent != 0.0 || p.pitch_limit_rad != 0.0) {
    return false;
  }
  for (const MotorParams& m : p.motor) {
    if (m.thrust_gain_negative != m.thrust_gain_positive || m.dead_zone_v != 0.0 ||
        m.quadratic_gain_1_v != 0.0) {
      return false;
    }
  }
  for (const FrictionParams& f : p.friction) {
    if (f.coulomb != 0.0 || f.quadratic != 0.0 || f.breakaway != 0.0) return false;
  }
  return true;
}

}  // namespace aero::tuner
