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
#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/tool_output.pb.h"
#include "aero/report/json.h"
#include "aero/tuner/cases.h"

using namespace aero;

namespace {

std::string num(double v, int digits = 6) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::vector<cli::Option> options() {
  return {
      {"--plant", "NAME|FILE", "",
       "the configs' plant/NAME.pbtxt (e.g. linear, nonlinear, linear_damaged, "
       "nonlinear_damaged: Test 2) or a plant file (an identified model.pbtxt, with its motor "
       "lag and input delay too); required"},
      {"--scenario", "NAME", "",
       "the configs' scenarios/NAME.pbtxt (e.g. test1, test1_edited); required"},
      {"--anchor", "LIST|none", "",
       "the controllers run first (in-process, as tools/aero table runs them); the bound "
       "starts each segment where the best of them stood (default: cascade,lqr,mpc,mrac and "
       "each NAME_tuned there is); 'none': segment after segment from the bound's own optimum "
       "(a plant with an input delay needs an anchor)"},
      {"--json", "", "", "one JSON object on stdout; progress stays on stderr"},
      {"--hold-ms", "T", "",
       "the input is held T ms (a multiple of the scenario's period; default: the period "
       "itself, 2 ms)"},
      {"--tail-s", "T", "0",
       "optimise T s past each segment end with the same set-point (scored only inside the "
       "segment): the controller does not know when the set-point changes either (0: it is "
       "allowed to know)"},
      {"--seed-plant", "NAME|none", "",
       "also first guess each segment with the bound on this plant from the same state and "
       "keep the better (default with an anchor: none; without: for nonlinear*, the linear* "
       "twin)"},
      {"--limit-v", "V", "24", "voltage limit on each motor"},
      {"--sensors", "S", "aero", "what the anchors see (the table's)"},
      {"--estimator", "E", "kalman", "what the anchors see (the table's)"},
      {"--max-iterations", "N", "300", "SQP iterations per segment"},
      {"--jobs", "N", std::to_string(std::max(1u, std::thread::hardware_concurrency())),
       "segments optimised at once (default: the cores; same result)"},
      cli::config_dir_option(),
  };
}

// What the command line asks for, its files found.
struct Request {
  std::string plant_name, scenario_name, plant_file, scenario_file, config_dir;
  std::vector<std::string> anchors;
  std::string seed_name, seed_file;  // seed_file empty: no seed plant
  double hold_ms = NAN, tail_s = 0.0, limit_v = 24.0;
  int iterations = 300, jobs = 1;
  tuner::RunSetup setup;
};

// The anchors: every family and its tuned twin there is, a list, or none.
std::vector<std::string> anchors_of(const cli::Args& args, const std::string& anchor_list,
                                    const std::string& config_dir) {
  std::vector<std::string> anchors;
  if (anchor_list == "default") {
    for (const std::string family : {"cascade", "lqr", "mpc", "mrac"}) {
      for (const std::string& n : {family, family + "_tuned"}) {
        if (std::filesystem::is_regular_file(config_dir + "/controllers/" + n + ".pbtxt")) {
          anchors.push_back(n);
        }
      }
    }
  } else if (anchor_list != "none") {
    anchors = cli::split_list(anchor_list);
    if (anchors.empty()) args.fail("--anchor needs controller names or 'none'");
  }
  for (const std::string& n : anchors) tuner::config_path(config_dir, "controllers", n);
  return anchors;
}

Request request(const cli::Args& args) {
  Request r;
  r.plant_name = args.get("--plant");
  r.scenario_name = args.get("--scenario");
  if (r.plant_name.empty() || r.scenario_name.empty()) {
    args.fail("--plant and --scenario are required");
  }
  const std::string anchor_list = args.given("--anchor") ? args.get("--anchor") : "default";
  r.seed_name = args.given("--seed-plant") ? args.get("--seed-plant") : "auto";
  if (args.given("--hold-ms")) r.hold_ms = args.number("--hold-ms", 0.0);
  r.tail_s = args.number("--tail-s", 0.0);
  r.limit_v = args.number("--limit-v", 1e-3, 24.0);
  r.iterations = static_cast<int>(args.integer("--max-iterations", 1, 1000000));
  r.jobs = static_cast<int>(args.integer("--jobs", 1, 4096));
  r.setup.sensors = args.get("--sensors");
  r.setup.estimator = args.get("--estimator");
  r.config_dir = cli::config_dir(args);
  r.setup.config_dir = r.config_dir;
  try {
    r.plant_file = tuner::config_path(r.config_dir, "plant", r.plant_name);
    r.scenario_file = tuner::config_path(r.config_dir, "scenarios", r.scenario_name);
    r.anchors = anchors_of(args, anchor_list, r.config_dir);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }
  if (r.seed_name == "auto") {
    // Without an anchor a nonlinear plant's segments start from the bound of its linear twin;
    // a plant file of another name that is nonlinear (an identified model) from Eq. 158's.
    r.seed_name = "none";
    if (r.anchors.empty()) {
      if (r.plant_name.rfind("nonlinear", 0) == 0) {
        r.seed_name = r.plant_name.substr(3);
      } else if (r.plant_file != r.config_dir + "/plant/" + r.plant_name + ".pbtxt") {
        try {
          if (config::load_plant(r.plant_file).rigid()) r.seed_name = "linear";
        } catch (const std::exception&) {
          // Its error is said when it is loaded below.
        }
      }
    }
  }
  try {
    if (r.seed_name != "none") {
      r.seed_file = tuner::config_path(r.config_dir, "plant", r.seed_name);
    }
  } catch (const std::invalid_argument& e) {
    args.fail(std::string("--seed-plant: ") + e.what());
  }
  return r;
}

// The optimiser's options; a hold or an anchor the plant cannot take is refused (exit 2).
BoundOptions bound_options(const cli::Args& args, const Request& r, const tuner::LoadedCase& cs) {
  const Scenario& scenario = cs.scenario;
  BoundOptions options;
  options.voltage_limit_v = r.limit_v;
  options.max_sqp_iterations = r.iterations;
  options.jobs = r.jobs;
  const double period_ms = scenario.period_s * 1e3;
  if (std::isfinite(r.hold_ms)) {
    const double ratio = r.hold_ms / period_ms;
    if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-9) {
      args.fail("--hold-ms must be a positive multiple of the period (" + num(period_ms) + " ms)");
    }
    options.hold_periods = static_cast<int>(std::round(ratio));
  }
  if (cs.plant.model->has_delay() && options.hold_periods != 1) {
    args.fail(r.plant_file + " has an input delay: --hold-ms takes only the period there");
  }
  if (cs.plant.model->has_delay() && r.anchors.empty()) {
    args.fail(r.plant_file + " has an input delay: the bound needs an anchor (not --anchor none)");
  }
  options.tail_periods = static_cast<int>(std::round(r.tail_s / scenario.period_s));
  return options;
}

struct Outcome {
  PerformanceBound bound;
  std::vector<ClosedLoopResult> runs;  // the anchors', in r.anchors' order
  BoundOptions options;
  double seconds = 0.0;
  bool exact = false;
};

void print_json(const Request& r, const Scenario& scenario, const Outcome& o) {
  const PerformanceBound& bound = o.bound;
  const BoundOptions& options = o.options;
  aero::report::BoundResult out;
  out.set_plant(r.plant_name);
  out.set_scenario(r.scenario_name);
  out.set_period_s(scenario.period_s);
  out.set_hold_s(options.hold_periods * scenario.period_s);
  out.set_tail_s(options.tail_periods * scenario.period_s);
  out.set_voltage_limit_v(r.limit_v);
  if (!r.seed_file.empty()) out.set_seed_plant(r.seed_name);
  if (!bound.anchor.empty()) {
    out.set_anchor(bound.anchor);
    out.set_anchor_performance_index(bound.anchor_index);
  }
  out.set_anchored_performance_index(bound.anchored_index);
  out.set_chained_performance_index(bound.chained_index);
  for (std::size_t i = 0; i < o.runs.size(); ++i) {
    (*out.mutable_anchors())[r.anchors[i]] = o.runs[i].performance_index;
  }
  out.set_performance_index(bound.performance_index);
  out.set_converged(bound.converged);
  out.set_gap(bound.gap);
  out.set_relative_gap(bound.relative_gap());
  out.set_exact(o.exact);
  out.set_seconds(o.seconds);
  for (const SegmentBound& s : bound.segments) {
    aero::report::BoundSegment* seg = out.add_segments();
    seg->set_t_start_s(s.t_start_s);
    seg->set_pitch_ref_deg(rad_to_deg(s.reference.pitch_rad));
    seg->set_yaw_ref_deg(rad_to_deg(s.reference.yaw_rad));
    seg->set_performance_index(s.performance_index);
    seg->set_anchor_performance_index(s.anchor_performance_index);
    seg->set_seed_performance_index(s.seed_performance_index);
    seg->set_seed(s.seed);
    seg->set_sqp_iterations(s.sqp_iterations);
    seg->set_qp_iterations(s.qp_iterations);
    seg->set_last_predicted_decrease(s.last_predicted_decrease);
    seg->set_converged(s.converged);
    seg->set_status(s.status);
  }
  std::cout << aero::report::to_json(out, aero::report::JsonLayout::kCompact) << "\n";
}

void print_table(const Request& r, const Scenario& scenario, const Outcome& o) {
  const PerformanceBound& bound = o.bound;
  const BoundOptions& options = o.options;
  std::printf("bound on %s, %s: PI %.4f (%s)\n", r.plant_name.c_str(), r.scenario_name.c_str(),
              bound.performance_index,
              bound.converged ? "every segment converged"
                              : ("NOT converged: gap " + num(bound.gap, 3) + " (" +
                                 num(100.0 * bound.relative_gap(), 3) + " %) left")
                                    .c_str());
  std::printf("%s\n", o.exact ? "exact: the problem is convex (a linear plant)"
                              : "an upper estimate: a local optimum of a non-convex problem; "
                                "the true optimum may be lower");
  if (!bound.anchor.empty()) {
    std::printf("anchored on %s (PI %.4f, the best of", bound.anchor.c_str(), bound.anchor_index);
    for (std::size_t i = 0; i < o.runs.size(); ++i) {
      std::printf(" %s %.4f", r.anchors[i].c_str(), o.runs[i].performance_index);
    }
    std::printf(")\n");
    if (std::isfinite(bound.chained_index)) {
      std::printf("anchored %.4f, chained from its own optimum %.4f: the lower is the bound\n",
                  bound.anchored_index, bound.chained_index);
    }
  }
  std::printf("input held %.0f ms, tail %.1f s, limit ±%.0f V, seed plant %s, %.1f s\n\n",
              options.hold_periods * scenario.period_s * 1e3,
              options.tail_periods * scenario.period_s, r.limit_v,
              r.seed_file.empty() ? "none" : r.seed_name.c_str(), o.seconds);
  std::printf("%8s %9s %9s %10s %10s %5s  %s\n", "t [s]", "pitch°", "yaw°", "PI", "anchor", "QPs",
              "status");
  for (const SegmentBound& s : bound.segments) {
    std::printf(
        "%8.2f %9.1f %9.1f %10.5f %10s %5d  %s\n", s.t_start_s, rad_to_deg(s.reference.pitch_rad),
        rad_to_deg(s.reference.yaw_rad), s.performance_index,
        std::isfinite(s.anchor_performance_index) ? num(s.anchor_performance_index, 5).c_str()
                                                  : "n/a",
        s.sqp_iterations, s.status.c_str());
  }
}

// The anchors' runs, the bound from them (or chained), timed.
Outcome compute(const Request& r, const tuner::LoadedCase& cs, const BoundOptions& options) {
  const Scenario& scenario = cs.scenario;
  Outcome o;
  o.options = options;
  BoundSeed seed;
  if (!r.seed_file.empty()) {
    const auto seed_plant = config::load_plant(r.seed_file);
    seed = bound_seed_from(std::make_shared<PlantSimulator>(seed_plant.model, scenario.period_s),
                           scenario.period_s, options);
  }
  std::vector<tuner::NamedRun> named;
  for (const std::string& n : r.anchors) {
    const LoadedController lc =
        load_controller_config(tuner::config_path(r.config_dir, "controllers", n));
    o.runs.push_back(tuner::run_case(cs, lc, r.setup, true));
    std::cerr << "aero_bound: " << n << " runs to PI " << num(o.runs.back().performance_index, 6)
              << "\n";
  }
  for (std::size_t i = 0; i < o.runs.size(); ++i) named.push_back({r.anchors[i], &o.runs[i]});
  const auto start = std::chrono::steady_clock::now();
  const BoundProgress progress = [&](const SegmentBound& s, std::size_t done, std::size_t n) {
    std::cerr << "aero_bound: segment " << done << "/" << n << " (t = " << s.t_start_s << " s): PI "
              << num(s.performance_index, 5) << ", " << s.sqp_iterations << " QPs, " << s.status
              << "\n";
  };
  o.bound = named.empty()
                ? compute_bound(*cs.sim, scenario, options, StateVector::Zero(), seed, progress)
                : tuner::anchored_bound(cs, named, options, seed, progress);
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  o.exact = tuner::bound_is_exact(cs.plant.params);
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_bound",
      "The lowest performance index (Eq. 159) a controller without preview of set-point changes "
      "could reach: per set-point segment, from where the best controller of the case stood at "
      "the change, the optimum under the voltage limits, first guessed with that controller's own "
      "voltages (sequential QP with an interior-point LQ solver; docs/CONTROLLERS.md, 'The "
      "bound'). It is below that controller's index by construction.",
      options(), {},
      "Exit status: 0 done (also when a segment did not converge: see 'converged' and 'gap'), 2 "
      "bad arguments, 1 failure.");
  const Request r = request(args);
  try {
    const tuner::LoadedCase cs =
        tuner::load_case({r.plant_name + "_" + r.scenario_name, r.plant_file, r.scenario_file});
    const Outcome o = compute(r, cs, bound_options(args, r, cs));
    if (args.flag("--json")) {
      print_json(r, cs.scenario, o);
    } else {
      print_table(r, cs.scenario, o);
    }
  } catch (const std::exception& e) {
    std::cerr << "aero_bound: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
