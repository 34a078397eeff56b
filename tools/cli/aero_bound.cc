// aero_bound: the best performance index a controller without preview of set-point changes
// could reach on a plant and a command signal under the voltage limits (issue 15; the
// definition and the method are in docs/CONTROLLERS.md, "The bound").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "aero/bound/performance_bound.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/sim/closed_loop.h"

using namespace aero;

namespace {

const char* kUsage =
    "usage: aero_bound --plant NAME|FILE --scenario NAME [--json] [--hold-ms T] [--tail-s T]\n"
    "                  [--seed-plant NAME|none] [--limit-v V] [--config-dir D]\n\n"
    "The lowest performance index (Eq. 159) any controller without preview of set-point\n"
    "changes could reach: per set-point segment, from the state the bound's own optimum of\n"
    "the previous segment reached, the optimum under the voltage limits (sequential QP with\n"
    "an interior-point LQ solver; docs/CONTROLLERS.md, 'The bound').\n\n"
    "  --plant NAME|FILE  deploy/config/plant/NAME.pbtxt (e.g. linear, nonlinear,\n"
    "                     linear_damaged, nonlinear_damaged: Test 2) or a plant file (an\n"
    "                     identified model.pbtxt; one with a motor lag or an input delay\n"
    "                     is refused with exit 2: the bound optimises the body's state)\n"
    "  --scenario NAME    deploy/config/scenarios/NAME.pbtxt (e.g. test1, test1_edited)\n"
    "  --json             one JSON object on stdout; progress stays on stderr\n"
    "  --hold-ms T        the input is held T ms (a multiple of the scenario's period;\n"
    "                     default: the period itself, 2 ms)\n"
    "  --tail-s T         optimise T s past each segment end with the same set-point (scored\n"
    "                     only inside the segment): the controller does not know when the\n"
    "                     set-point changes either (default 0: it is allowed to know)\n"
    "  --seed-plant NAME  first guess of each segment: the bound on this plant from the same\n"
    "                     state (default: for nonlinear*, the linear* twin; else none)\n"
    "  --limit-v V        voltage limit on each motor (default 24)\n"
    "  --config-dir D     default: the source tree's deploy/config\n"
    "Exit status: 0 done (also when a segment did not converge: see 'converged'), 2 bad\n"
    "arguments, 1 failure.\n";

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> out;
  if (!std::filesystem::is_directory(dir)) return out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".pbtxt") out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// A name in config_dir/kind or a path to a file; an unknown one lists the valid ones and
// exits 2.
std::string config_file(const std::string& config_dir, const std::string& kind,
                        const std::string& name, const std::string& option) {
  const bool is_path = name.find('/') != std::string::npos ||
                       (name.size() > 6 && name.compare(name.size() - 6, 6, ".pbtxt") == 0);
  if (is_path && std::filesystem::is_regular_file(name)) return name;
  const std::string path = config_dir + "/" + kind + "/" + name + ".pbtxt";
  if (!name.empty() && std::filesystem::is_regular_file(path)) return path;
  std::cerr << "aero_bound: " << option << " '" << name << "' is not one of:";
  for (const std::string& n : names_in(config_dir + "/" + kind)) std::cerr << " " << n;
  std::cerr << "\n";
  std::exit(2);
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
  bool json = false;
  double hold_ms = NAN, tail_s = 0.0, limit_v = 24.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "aero_bound: " << a << " needs a value\n" << kUsage;
        std::exit(2);
      }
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
    } else if (a == "--config-dir") {
      config_dir = value();
    } else {
      std::cerr << "aero_bound: unknown argument '" << a << "'\n" << kUsage;
      return 2;
    }
  }
  if (plant_name.empty() || scenario_name.empty()) {
    std::cerr << "aero_bound: --plant and --scenario are required\n" << kUsage;
    return 2;
  }
  const std::string plant_file = config_file(config_dir, "plant", plant_name, "--plant");
  const std::string scenario_file =
      config_file(config_dir, "scenarios", scenario_name, "--scenario");
  if (seed_name == "auto") {
    // A nonlinear plant's segments start from the bound of its linear twin; a plant file of
    // another name that is nonlinear (an identified model) from Eq. 158's.
    seed_name = plant_name.rfind("nonlinear", 0) == 0 ? plant_name.substr(3) : "none";
    if (seed_name == "none" && plant_file.find(".pbtxt") != std::string::npos &&
        plant_file != config_dir + "/plant/" + plant_name + ".pbtxt") {
      try {
        if (config::load_plant(plant_file).rigid()) seed_name = "linear";
      } catch (const std::exception&) {
        // Its error is said when it is loaded below.
      }
    }
  }
  const std::string seed_file =
      seed_name == "none" ? "" : config_file(config_dir, "plant", seed_name, "--seed-plant");
  if (!(limit_v > 0.0)) {
    std::cerr << "aero_bound: --limit-v must be positive\n";
    return 2;
  }
  try {
    const auto plant = config::load_plant(plant_file);
    const Scenario scenario = config::load_scenario(scenario_file);
    BoundOptions options;
    options.voltage_limit_v = limit_v;
    const double period_ms = scenario.period_s * 1e3;
    if (std::isfinite(hold_ms)) {
      const double ratio = hold_ms / period_ms;
      if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-9) {
        std::cerr << "aero_bound: --hold-ms must be a positive multiple of the period ("
                  << period_ms << " ms)\n";
        return 2;
      }
      options.hold_periods = static_cast<int>(std::round(ratio));
    }
    options.tail_periods = static_cast<int>(std::round(tail_s / scenario.period_s));
    const PlantSimulator sim(plant.model, scenario.period_s);
    if (sim.has_motor_state()) {
      std::cerr << "aero_bound: " << plant_file
                << " has a motor lag or an input delay; the bound optimises over the body's "
                   "state and does not take them yet\n";
      return 2;
    }
    BoundSeed seed;
    if (!seed_file.empty()) {
      const auto seed_plant = config::load_plant(seed_file);
      seed = bound_seed_from(std::make_shared<PlantSimulator>(seed_plant.model, scenario.period_s),
                             scenario.period_s, options);
    }
    const auto start = std::chrono::steady_clock::now();
    const PerformanceBound bound = compute_bound(
        sim, scenario, options, StateVector::Zero(), seed,
        [&](const SegmentBound& s, std::size_t i, std::size_t n) {
          std::cerr << "aero_bound: segment " << i + 1 << "/" << n << " (t = " << s.t_start_s
                    << " s): PI " << num(s.performance_index, 5) << ", " << s.sqp_iterations
                    << " QPs, " << s.status << "\n";
        });
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (json) {
      std::cout << "{\"plant\": \"" << plant_name << "\", \"scenario\": \"" << scenario_name
                << "\", \"period_s\": " << num(scenario.period_s)
                << ", \"hold_s\": " << num(options.hold_periods * scenario.period_s)
                << ", \"tail_s\": " << num(options.tail_periods * scenario.period_s)
                << ", \"voltage_limit_v\": " << num(limit_v)
                << ", \"seed_plant\": " << (seed_file.empty() ? "null" : "\"" + seed_name + "\"")
                << ", \"performance_index\": " << num(bound.performance_index, 10)
                << ", \"converged\": " << (bound.converged ? "true" : "false")
                << ", \"seconds\": " << num(seconds, 4) << ", \"segments\": [";
      for (std::size_t i = 0; i < bound.segments.size(); ++i) {
        const SegmentBound& s = bound.segments[i];
        std::cout << (i ? ", " : "") << "{\"t_start_s\": " << num(s.t_start_s)
                  << ", \"pitch_ref_deg\": " << num(rad_to_deg(s.reference.pitch_rad))
                  << ", \"yaw_ref_deg\": " << num(rad_to_deg(s.reference.yaw_rad))
                  << ", \"performance_index\": " << num(s.performance_index, 10)
                  << ", \"seed_performance_index\": "
                  << num(seed_file.empty() ? NAN : s.seed_performance_index, 10)
                  << ", \"sqp_iterations\": " << s.sqp_iterations
                  << ", \"qp_iterations\": " << s.qp_iterations
                  << ", \"last_predicted_decrease\": " << num(s.last_predicted_decrease, 3)
                  << ", \"converged\": " << (s.converged ? "true" : "false") << ", \"status\": \""
                  << s.status << "\"}";
      }
      std::cout << "]}\n";
    } else {
      std::printf("bound on %s, %s: PI %.4f (%s)\n", plant_name.c_str(), scenario_name.c_str(),
                  bound.performance_index,
                  bound.converged ? "every segment converged" : "NOT every segment converged");
      std::printf("input held %.0f ms, tail %.1f s, limit ±%.0f V, seed %s, %.1f s\n\n",
                  options.hold_periods * scenario.period_s * 1e3,
                  options.tail_periods * scenario.period_s, limit_v,
                  seed_file.empty() ? "none (0 V)" : seed_name.c_str(), seconds);
      std::printf("%8s %9s %9s %10s %10s %5s  %s\n", "t [s]", "pitch°", "yaw°", "PI", "seed PI",
                  "QPs", "status");
      for (const SegmentBound& s : bound.segments) {
        std::printf("%8.2f %9.1f %9.1f %10.5f %10s %5d  %s\n", s.t_start_s,
                    rad_to_deg(s.reference.pitch_rad), rad_to_deg(s.reference.yaw_rad),
                    s.performance_index,
                    seed_file.empty() ? "n/a" : num(s.seed_performance_index, 5).c_str(),
                    s.sqp_iterations, s.status.c_str());
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "aero_bound: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
