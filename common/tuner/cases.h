#pragma once
// The cases controllers are compared on (a plant and a command signal), a controller run on
// one in-process as the results table runs it, and the bound of a case anchored on the best of
// a set of runs: what `tools/aero table`, `bound` and `tune` share.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aero/bound/performance_bound.h"
#include "aero/config/controller_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/sim/closed_loop.h"

namespace aero::tuner {

struct CaseSpec {
  std::string name;        // e.g. nonlinear_test2
  std::string plant_file;  // paths
  std::string scenario_file;
};

// A name in config_dir/kind (plant, scenarios, controllers) or a path to a .pbtxt; throws
// std::invalid_argument listing the valid names when it is neither.
std::string config_path(const std::string& config_dir, const std::string& kind,
                        const std::string& name);

// The results table's cases: {linear, nonlinear} × {test1, test2 (Test 1 on the damaged
// plant), test1_edited}; with `identified` (a plant file) also identified_test1 and
// identified_test1_edited on it.
std::vector<CaseSpec> table_cases(const std::string& config_dir,
                                  const std::string& identified = "");

// Cases by name: a table case name, or PLANT:SCENARIO (each a name or a path). Throws
// std::invalid_argument naming an unknown one.
std::vector<CaseSpec> cases_by_name(const std::string& config_dir,
                                    const std::vector<std::string>& names,
                                    const std::string& identified = "");

// Every plant × every scenario, named <plant>_<scenario> by the files' stems.
std::vector<CaseSpec> case_product(const std::string& config_dir,
                                   const std::vector<std::string>& plants,
                                   const std::vector<std::string>& scenarios);

struct LoadedCase {
  CaseSpec spec;
  config::LoadedPlant plant;
  Scenario scenario;
  std::shared_ptr<const PlantSimulator> sim;
};
LoadedCase load_case(const CaseSpec& spec);  // throws config::ConfigError

// How a controller sees the plant: the table's defaults are the AERO's sensors through the
// Kalman filter, every run on the same noise stream.
struct RunSetup {
  std::string config_dir;
  std::string sensors = "aero";
  std::string estimator = "kalman";
  std::optional<std::uint64_t> noise_seed;
};

// A controller (built fresh, so every run starts from its design) on a case.
ClosedLoopResult run_case(const LoadedCase& c, const LoadedController& controller,
                          const RunSetup& setup, bool keep_trace,
                          const std::string& design_model = "");

// The anchor of a run: the commands it applied.
BoundAnchor anchor_of(const std::string& name, const ClosedLoopResult& run);

// The bound of a case anchored on the run of `runs` with the lowest index (each with its
// trace): below every one of them. Where the problem is convex (bound_is_exact) the bound
// chained from its own optimum is computed too and the lower is the bound. Throws
// std::invalid_argument when no run has a finite index.
struct NamedRun {
  std::string name;
  const ClosedLoopResult* run;
};
PerformanceBound anchored_bound(const LoadedCase& c, const std::vector<NamedRun>& runs,
                                const BoundOptions& options, const BoundSeed& seed = {},
                                const BoundProgress& progress = {});

// True when the bound's problem is convex (a linear body without a part that makes it
// nonlinear: dead zone, asymmetry, quadratic thrust, dry friction, the sine, the stop...): then
// the optimum found is the optimum. Otherwise it is a local one, an upper estimate.
bool bound_is_exact(const PlantParams& params);

}  // namespace aero::tuner
