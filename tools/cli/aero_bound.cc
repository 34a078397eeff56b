// aero_bound: the best performance index a controller without preview of set-point changes
// could reach on a plant and a command signal under the voltage limits (the definition and
// the method are in docs/CONTROLLERS.md, "The bound").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "aero/bound/performance_bound.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/tuner/cases.h"

using namespace aero;

namespace {

const char* kUsage =
    "usage: aero_bound --plant NAME|FILE --scenario NAME [--json] [--anchor A,B,...|none]\n"
    "                  [--hold-ms T] [--tail-s T] [--seed-plant NAME|none] [--limit-v V]\n"
    "                  [--sensors S] [--estimator E] [--jobs N] [--config-dir D]\n\n"
    "The lowest performance index (Eq. 159) a controller without preview of set-point\n"
    "changes could reach: per set-point segment, from where the best controller of the case\n"
    "stood at the change, the optimum under the voltage limits, first guessed with that\n"
    "controller's own voltages (sequential QP with an interior-point LQ solver;\n"
    "docs/CONTROLLERS.md, 'The bound'). It is below that controller's index by construction.\n\n"
    "  --plant NAME|FILE  deploy/config/plant/NAME.pbtxt (e.g. linear, nonlinear,\n"
    "                     linear_damaged, nonlinear_damaged: Test 2) or a plant file (an\n"
    "                     identified model.pbtxt, with its motor lag and input delay too)\n"
    "  --scenario NAME    deploy/config/scenarios/NAME.pbtxt (e.g. test1, test1_edited)\n"
    "  --anchor LIST      the controllers run first (in-process, as tools/aero table runs\n"
    "                     them); the bound starts each segment where the best of them stood\n"
    "                     (default: cascade,lqr,mpc,mrac and each NAME_tuned there is);\n"
    "                     'none': segment after segment from the bound's own optimum (a\n"
    "                     plant with an input delay needs an anchor)\n"
    "  --json             one JSON object on stdout; progress stays on stderr\n"
    "  --hold-ms T        the input is held T ms (a multiple of the scenario's period;\n"
    "                     default: the period itself, 2 ms)\n"
    "  --tail-s T         optimise T s past each segment end with the same set-point (scored\n"
    "                     only inside the segment): the controller does not know when the\n"
    "                     set-point changes either (default 0: it is allowed to know)\n"
    "  --seed-plant NAME  also first guess each segment with the bound on this plant from the\n"
    "                     same state and keep the better (default with an anchor: none;\n"
    "                     without: for nonlinear*, the linear* twin)\n"
    "  --limit-v V        voltage limit on each motor (default 24)\n"
    "  --sensors S, --estimator E  what the anchors see (default aero, kalman: the table's)\n"
    "  --max-iterations N SQP iterations per segment (default 300)\n"
    "  --jobs N           segments optimised at once (default: the cores; same result)\n"
    "  --config-dir D     default: the source tree's deploy/config\n"
    "Exit status: 0 done (also when a segment did not converge: see 'converged' and 'gap'),\n"
    "2 bad arguments, 1 failure.\n";

[[noreturn]] void bad(const std::string& what) {
  std::cerr << "aero_bound: " << what << "\n";
  std::exit(2);
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::string num(double v, int digits = 6) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

double parse_number(const std::string& option, const std::string& v) {
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !std::isfinite(d) || d < 0.0) {
    std::cerr << "aero_bound: " << option << " needs a non-negative number, not '" << v << "'\n";
    std::exit(2);
  }
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  std::string plant_name, scenario_name, seed_name = "auto", config_dir = AERO_CONFIG_DIR;
  std::string anchor_list = "default";
  tuner::RunSetup setup;
  bool json = false;
  double hold_ms = NAN, tail_s = 0.0, limit_v = 24.0, iterations = 300;
  double jobs = std::max(1u, std::thread::hardware_concurrency());
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) bad(a + " needs a value\n" + kUsage);
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--plant") {
      plant_name = value();
    } else if (a == "--scenario") {
      scenario_name = value();
    } else if (a == "--json") {
      json = true;
    } else if (a == "--hold-ms") {
      hold_ms = parse_number(a, value());
    } else if (a == "--tail-s") {
      tail_s = parse_number(a, value());
    } else if (a == "--limit-v") {
      limit_v = parse_number(a, value());
    } else if (a == "--seed-plant") {
      seed_name = value();
    } else if (a == "--anchor") {
      anchor_list = value();
    } else if (a == "--sensors") {
      setup.sensors = value();
    } else if (a == "--estimator") {
      setup.estimator = value();
    } else if (a == "--max-iterations") {
      iterations = parse_number(a, value());
    } else if (a == "--jobs") {
      jobs = parse_number(a, value());
    } else if (a == "--config-dir") {
      config_dir = value();
    } else {
      bad("unknown argument '" + a + "'\n" + kUsage);
    }
  }
  if (plant_name.empty() || scenario_name.empty()) {
    bad(std::string("--plant and --scenario are required\n") + kUsage);
  }
  if (!(limit_v > 0.0)) bad("--limit-v must be positive");
  if (iterations < 1 || jobs < 1 || iterations != std::floor(iterations) ||
      jobs != std::floor(jobs)) {
    bad("--max-iterations and --jobs must be positive integers");
  }
  setup.config_dir = config_dir;
  std::string plant_file, scenario_file;
  std::vector<std::string> anchors;
  try {
    plant_file = tuner::config_path(config_dir, "plant", plant_name);
    scenario_file = tuner::config_path(config_dir, "scenarios", scenario_name);
    if (anchor_list == "default") {
      for (const std::string family : {"cascade", "lqr", "mpc", "mrac"}) {
        for (const std::string& n : {family, family + "_tuned"}) {
          if (std::filesystem::is_regular_file(config_dir + "/controllers/" + n + ".pbtxt")) {
            anchors.push_back(n);
          }
        }
      }
    } else if (anchor_list != "none") {
      anchors = split(anchor_list);
      if (anchors.empty()) bad("--anchor needs controller names or 'none'");
    }
    for (const std::string& n : anchors) tuner::config_path(config_dir, "controllers", n);
  } catch (const std::invalid_argument& e) {
    bad(e.what());
  }
  if (seed_name == "auto") {
    // Without an anchor a nonlinear plant's segments start from the bound of its linear twin;
    // a plant file of another name that is nonlinear (an identified model) from Eq. 158's.
    seed_name = "none";
    if (anchors.empty()) {
      if (plant_name.rfind("nonlinear", 0) == 0) {
        seed_name = plant_name.substr(3);
      } else if (plant_file != config_dir + "/plant/" + plant_name + ".pbtxt") {
        try {
          if (config::load_plant(plant_file).rigid()) seed_name = "linear";
        } catch (const std::exception&) {
          // Its error is said when it is loaded below.
        }
      }
    }
  }
  std::string seed_file;
  try {
    if (seed_name != "none") seed_file = tuner::config_path(config_dir, "plant", seed_name);
  } catch (const std::invalid_argument& e) {
    bad(std::string("--seed-plant: ") + e.what());
  }
  try {
    const tuner::LoadedCase cs =
        tuner::load_case({plant_name + "_" + scenario_name, plant_file, scenario_file});
    const Scenario& scenario = cs.scenario;
    BoundOptions options;
    options.voltage_limit_v = limit_v;
    options.max_sqp_iterations = static_cast<int>(iterations);
    options.jobs = static_cast<int>(jobs);
    const double period_ms = scenario.period_s * 1e3;
    if (std::isfinite(hold_ms)) {
      const double ratio = hold_ms / period_ms;
      if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-9) {
        bad("--hold-ms must be a positive multiple of the period (" + num(period_ms) + " ms)");
      }
      options.hold_periods = static_cast<int>(std::round(ratio));
    }
    if (cs.plant.model->has_delay() && options.hold_periods != 1) {
      bad(plant_file + " has an input delay: --hold-ms takes only the period there");
    }
    if (cs.plant.model->has_delay() && anchors.empty()) {
      bad(plant_file + " has an input delay: the bound needs an anchor (not --anchor none)");
    }
    options.tail_periods = static_cast<int>(std::round(tail_s / scenario.period_s));
    BoundSeed seed;
    if (!seed_file.empty()) {
      const auto seed_plant = config::load_plant(seed_file);
      seed = bound_seed_from(std::make_shared<PlantSimulator>(seed_plant.model, scenario.period_s),
                             scenario.period_s, options);
    }
    // The anchors' runs.
    std::vector<ClosedLoopResult> runs;
    std::vector<tuner::NamedRun> named;
    for (const std::string& n : anchors) {
      const LoadedController lc =
          load_controller_config(tuner::config_path(config_dir, "controllers", n));
      runs.push_back(tuner::run_case(cs, lc, setup, true));
      std::cerr << "aero_bound: " << n << " runs to PI " << num(runs.back().performance_index, 6)
                << "\n";
    }
    for (std::size_t i = 0; i < runs.size(); ++i) named.push_back({anchors[i], &runs[i]});
    const auto start = std::chrono::steady_clock::now();
    const BoundProgress progress = [&](const SegmentBound& s, std::size_t done, std::size_t n) {
      std::cerr << "aero_bound: segment " << done << "/" << n << " (t = " << s.t_start_s
                << " s): PI " << num(s.performance_index, 5) << ", " << s.sqp_iterations << " QPs, "
                << s.status << "\n";
    };
    const PerformanceBound bound =
        named.empty()
            ? compute_bound(*cs.sim, scenario, options, StateVector::Zero(), seed, progress)
            : tuner::anchored_bound(cs, named, options, seed, progress);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const bool exact = tuner::bound_is_exact(cs.plant.params);
    if (json) {
      std::cout << "{\"plant\": \"" << plant_name << "\", \"scenario\": \"" << scenario_name
                << "\", \"period_s\": " << num(scenario.period_s)
                << ", \"hold_s\": " << num(options.hold_periods * scenario.period_s)
                << ", \"tail_s\": " << num(options.tail_periods * scenario.period_s)
                << ", \"voltage_limit_v\": " << num(limit_v)
                << ", \"seed_plant\": " << (seed_file.empty() ? "null" : "\"" + seed_name + "\"")
                << ", \"anchor\": " << (bound.anchor.empty() ? "null" : "\"" + bound.anchor + "\"")
                << ", \"anchor_performance_index\": "
                << (bound.anchor.empty() ? "null" : num(bound.anchor_index, 10))
                << ", \"anchored_performance_index\": " << num(bound.anchored_index, 10)
                << ", \"chained_performance_index\": " << num(bound.chained_index, 10)
                << ", \"anchors\": {";
      for (std::size_t i = 0; i < runs.size(); ++i) {
        std::cout << (i ? ", " : "") << "\"" << anchors[i]
                  << "\": " << num(runs[i].performance_index, 10);
      }
      std::cout << "}, \"performance_index\": " << num(bound.performance_index, 10)
                << ", \"converged\": " << (bound.converged ? "true" : "false")
                << ", \"gap\": " << num(bound.gap, 4)
                << ", \"relative_gap\": " << num(bound.relative_gap(), 4)
                << ", \"exact\": " << (exact ? "true" : "false")
                << ", \"seconds\": " << num(seconds, 4) << ", \"segments\": [";
      for (std::size_t i = 0; i < bound.segments.size(); ++i) {
        const SegmentBound& s = bound.segments[i];
        std::cout << (i ? ", " : "") << "{\"t_start_s\": " << num(s.t_start_s)
                  << ", \"pitch_ref_deg\": " << num(rad_to_deg(s.reference.pitch_rad))
                  << ", \"yaw_ref_deg\": " << num(rad_to_deg(s.reference.yaw_rad))
                  << ", \"performance_index\": " << num(s.performance_index, 10)
                  << ", \"anchor_performance_index\": " << num(s.anchor_performance_index, 10)
                  << ", \"seed_performance_index\": " << num(s.seed_performance_index, 10)
                  << ", \"seed\": \"" << s.seed << "\", \"sqp_iterations\": " << s.sqp_iterations
                  << ", \"qp_iterations\": " << s.qp_iterations
                  << ", \"last_predicted_decrease\": " << num(s.last_predicted_decrease, 3)
                  << ", \"converged\": " << (s.converged ? "true" : "false") << ", \"status\": \""
                  << s.status << "\"}";
      }
      std::cout << "]}\n";
    } else {
      std::printf("bound on %s, %s: PI %.4f (%s)\n", plant_name.c_str(), scenario_name.c_str(),
                  bound.performance_index,
                  bound.converged ? "every segment converged"
                                  : ("NOT converged: gap " + num(bound.gap, 3) + " (" +
                                     num(100.0 * bound.relative_gap(), 3) + " %) left")
                                        .c_str());
      std::printf("%s\n", exact ? "exact: the problem is convex (a linear plant)"
                                : "an upper estimate: a local optimum of a non-convex problem; "
                                  "the true optimum may be lower");
      if (!bound.anchor.empty()) {
        std::printf("anchored on %s (PI %.4f, the best of", bound.anchor.c_str(),
                    bound.anchor_index);
        for (std::size_t i = 0; i < runs.size(); ++i) {
          std::printf(" %s %.4f", anchors[i].c_str(), runs[i].performance_index);
        }
        std::printf(")\n");
        if (std::isfinite(bound.chained_index)) {
          std::printf("anchored %.4f, chained from its own optimum %.4f: the lower is the bound\n",
                      bound.anchored_index, bound.chained_index);
        }
      }
      std::printf("input held %.0f ms, tail %.1f s, limit ±%.0f V, seed plant %s, %.1f s\n\n",
                  options.hold_periods * scenario.period_s * 1e3,
                  options.tail_periods * scenario.period_s, limit_v,
                  seed_file.empty() ? "none" : seed_name.c_str(), seconds);
      std::printf("%8s %9s %9s %10s %10s %5s  %s\n", "t [s]", "pitch°", "yaw°", "PI", "anchor",
                  "QPs", "status");
      for (const SegmentBound& s : bound.segments) {
        std::printf(
            "%8.2f %9.1f %9.1f %10.5f %10s %5d  %s\n", s.t_start_s,
            rad_to_deg(s.reference.pitch_rad), rad_to_deg(s.reference.yaw_rad), s.performance_index,
            std::isfinite(s.anchor_performance_index) ? num(s.anchor_performance_index, 5).c_str()
                                                      : "n/a",
            s.sqp_iterations, s.status.c_str());
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "aero_bound: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
