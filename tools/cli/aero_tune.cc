// aero_tune: a controller family's weights tuned on a set of cases for the lowest worst ratio
// of its index to each case's bound (docs/CONTROLLERS.md, "The tuner").
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/text_proto.h"
#include "aero/config/tool_output.pb.h"
#include "aero/report/json.h"
#include "aero/tuner/bound_cache.h"
#include "aero/tuner/tune.h"

using namespace aero;
using namespace aero::tuner;

namespace {

std::string num(double v, int digits = 4) {
  if (!std::isfinite(v)) return "n/a";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string bound_mark(const TuneCase& c) {
  return (c.bound_exact ? "" : "*") + std::string(c.bound_converged ? "" : "†");
}

std::vector<cli::Option> options(const std::string& cores) {
  return {
      {"--plant", "P[,P2...]", "",
       "with --scenarios, the cases: every plant (a name in the configs' plant/ or a file, "
       "e.g. an identified model.pbtxt) with every scenario"},
      {"--scenarios", "S1,S2,...", "", "see --plant"},
      {"--cases", "C1,...", "",
       "or the table's names (linear_test1, nonlinear_test2, ..., identified_test1 with "
       "--plant FILE) or PLANT:SCENARIO; default: the table's six"},
      {"--objective", "max-ratio|sum", "max-ratio",
       "max-ratio: the worst PI/bound; sum: the sum of PI/bound"},
      {"--evaluations", "N", "300", "candidates tried, the thesis tuning included"},
      {"--seed", "N", "1", "the search's seed: the same seed, the same result"},
      {"--jobs", "N", cores, "runs at once (default: the cores)"},
      {"--out", "FILE", "",
       "default: CONTROLLER's folder/NAME_tuned.pbtxt; an existing file is refused without "
       "--overwrite, CONTROLLER's own file always"},
      {"--overwrite", "", "", "replace an existing --out"},
      {"--report", "table|none", "table", "table: also report on the table's cases"},
      {"--anchor", "LIST", "cascade,lqr,mpc,mrac", "the bounds' anchors"},
      {"--sensors", "S", "aero", "what the controller sees (the table's)"},
      {"--estimator", "E", "kalman", "what the controller sees (the table's)"},
      {"--cache", "DIR|none", "",
       "bounds kept by what they depend on (default $AERO_CACHE_DIR or ~/.cache/aero, "
       "/bounds); none: compute every one"},
      {"--json", "", "", "the report as one JSON object on stdout"},
      cli::config_dir_option(),
  };
}

// What the command line asks for, everything that can be refused refused before any run.
struct Request {
  TuneOptions o;
  LoadedController start;
  std::vector<CaseSpec> tuned_specs, report_specs;
  std::vector<LoadedController> anchors;
  std::filesystem::path input;  // the tuning tuned
  std::string out_file, cache, tuned_id;
  bool json = false;
};

// The cases tuned on and those reported (the table's too, with --report table), the anchors.
void load_specs(const cli::Args& args, const std::string& config_dir, Request& q) {
  const std::string& controller = args.positional("CONTROLLER");
  const std::string& plants = args.get("--plant");
  const std::string& cases_arg = args.get("--cases");
  const std::string& report = args.choice("--report", {"table", "none"});
  LoadedController& start = q.start;
  std::vector<CaseSpec>& tuned_specs = q.tuned_specs;
  std::vector<CaseSpec>& report_specs = q.report_specs;
  std::vector<LoadedController>& anchors = q.anchors;
  try {
    start = load_controller_config(config_path(config_dir, "controllers", controller));
    parameter_space(start.proto);
    if (!plants.empty()) {
      tuned_specs = case_product(config_dir, args.list("--plant"), args.list("--scenarios"));
    } else if (!cases_arg.empty()) {
      tuned_specs = cases_by_name(config_dir, args.list("--cases"));
    } else {
      tuned_specs = table_cases(config_dir);
    }
    if (tuned_specs.empty()) args.fail("no case to tune on");
    report_specs = tuned_specs;
    if (report == "table") {
      for (const CaseSpec& t : table_cases(config_dir)) {
        bool have = false;
        for (const CaseSpec& s : report_specs) {
          have |= s.plant_file == t.plant_file && s.scenario_file == t.scenario_file;
        }
        if (!have) report_specs.push_back(t);
      }
    }
    for (const std::string& n : args.list("--anchor")) {
      anchors.push_back(load_controller_config(config_path(config_dir, "controllers", n)));
    }
    if (anchors.empty()) args.fail("--anchor needs at least one controller");
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  } catch (const config::ConfigError& e) {
    args.fail(e.what());
  }
}

Request request(const cli::Args& args) {
  Request q;
  const std::string& plants = args.get("--plant");
  const std::string& scenarios = args.get("--scenarios");
  const std::string& cases_arg = args.get("--cases");
  q.out_file = args.get("--out");
  q.cache = args.given("--cache") ? args.get("--cache") : default_bound_cache();
  if (q.cache == "none") q.cache.clear();
  const bool overwrite = args.flag("--overwrite");
  q.json = args.flag("--json");
  TuneOptions& o = q.o;
  o.objective = args.choice("--objective", {"max-ratio", "sum"}) == "sum" ? Objective::kSumRatio
                                                                          : Objective::kMaxRatio;
  o.search.evaluations = static_cast<int>(args.integer("--evaluations", 1, 1000000));
  o.search.seed = static_cast<std::uint64_t>(args.integer("--seed", 0));
  o.jobs = static_cast<int>(args.integer("--jobs", 1, 4096));
  o.setup.sensors = args.get("--sensors");
  o.setup.estimator = args.get("--estimator");
  if (plants.empty() != scenarios.empty()) args.fail("--plant and --scenarios go together");
  if (!plants.empty() && !cases_arg.empty()) {
    args.fail("--cases or --plant with --scenarios, not both");
  }
  const std::string config_dir = cli::config_dir(args);
  o.setup.config_dir = config_dir;
  load_specs(args, config_dir, q);
  q.input = std::filesystem::absolute(q.start.path);
  if (q.out_file.empty()) {
    q.out_file = (q.input.parent_path() / (q.input.stem().string() + "_tuned.pbtxt")).string();
  }
  std::error_code ec;
  if (std::filesystem::equivalent(q.out_file, q.input, ec)) {
    args.fail("--out " + q.out_file + " is the tuning being tuned: it is never written over");
  }
  if (std::filesystem::exists(q.out_file) && !overwrite) {
    args.fail(q.out_file + " exists: --overwrite to replace it, or --out another file");
  }
  q.tuned_id = q.start.id + "_tuned";
  if (q.tuned_id.size() > 31) args.fail("the tuned id '" + q.tuned_id + "' is over 31 characters");
  return q;
}

struct Outcome {
  std::vector<TuneCase> cases;  // the reported cases with their bounds
  TuneResult r;
  double seconds = 0.0, bound_s = 0.0;
};

const char* objective_name(const TuneOptions& o) {
  return o.objective == Objective::kMaxRatio ? "max-ratio" : "sum";
}

// The tuned file: a header that says how it was tuned and how it did on every case, then the
// tuning.
std::string tuned_file_text(const cli::Args& args, const Request& q, const Outcome& u) {
  config::ControllerConfig tuned = u.r.tuned;
  tuned.set_id(q.tuned_id);
  std::ostringstream file;
  const std::string command = "tools/aero tune " + args.arguments();
  file << "# " << q.tuned_id << ": " << q.start.id << " (" << q.input.filename().string()
       << ") tuned by `" << command << "`, docs/CONTROLLERS.md \"The tuner\".\n"
       << "# Objective " << objective_name(q.o) << " over";
  for (const CaseSpec& s : q.tuned_specs) file << " " << s.name;
  file << "; seed " << q.o.search.seed << ", " << u.r.search.evaluations << " candidates, "
       << num(u.seconds, 0) << " s.\n# case: bound, " << q.start.id
       << " PI (ratio), tuned PI (ratio)\n";
  for (std::size_t j = 0; j < u.cases.size(); ++j) {
    file << "#   " << u.cases[j].loaded.spec.name << (u.cases[j].tuned_on ? "" : " (not tuned on)")
         << ": " << num(u.cases[j].bound) << bound_mark(u.cases[j]) << ", "
         << num(u.r.start.cases[j].pi) << " (" << num(u.r.start.cases[j].ratio, 3) << "x), "
         << num(u.r.best.cases[j].pi) << " (" << num(u.r.best.cases[j].ratio, 3) << "x)\n";
  }
  file << "# Design check: "
       << (u.r.best.check.empty() ? "none beyond building it" : u.r.best.check) << "\n"
       << tuning_text(tuned);
  return file.str();
}

// The file is complete or absent: written beside, then renamed over; what was written loads.
void write_tuned(const std::string& out_file, const std::string& text) {
  const std::string tmp = out_file + ".tmp";
  {
    std::ofstream f(tmp);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, out_file);
  load_controller_config(out_file);
}

void print_json(const Request& q, const Outcome& u) {
  aero::report::TuneReport out;
  out.set_controller(q.start.id);
  out.set_out(q.out_file);
  out.set_objective(objective_name(q.o));
  out.set_seed(q.o.search.seed);
  out.set_evaluations(u.r.search.evaluations);
  out.set_generations(u.r.search.generations);
  out.set_seconds(u.seconds);
  out.set_bound_seconds(u.bound_s);
  out.set_start_objective(u.r.start.objective);
  out.set_tuned_objective(u.r.best.objective);
  for (std::size_t j = 0; j < u.cases.size(); ++j) {
    const TuneCase& c = u.cases[j];
    aero::report::TuneCaseReport* row = out.add_cases();
    row->set_case_(c.loaded.spec.name);
    row->set_tuned_on(c.tuned_on);
    row->set_bound(c.bound);
    row->set_bound_exact(c.bound_exact);
    row->set_bound_converged(c.bound_converged);
    row->set_start_pi(u.r.start.cases[j].pi);
    row->set_start_ratio(u.r.start.cases[j].ratio);
    row->set_tuned_pi(u.r.best.cases[j].pi);
    row->set_tuned_ratio(u.r.best.cases[j].ratio);
  }
  for (std::size_t i = 0; i < u.r.space.size(); ++i) {
    aero::report::TuneParameter* p = out.add_parameters();
    p->set_name(u.r.space[i].name);
    p->set_start(u.r.start_values[i]);
    p->set_tuned(u.r.tuned_values[i]);
  }
  std::cout << aero::report::to_json(out, aero::report::JsonLayout::kCompact) << "\n";
}

void print_table(const Request& q, const Outcome& u) {
  std::printf(
      "%s tuned (%s over %zu cases, seed %llu): %s %.4f -> %.4f, %d candidates, "
      "%.0f s (bounds %.0f s)\nwrote %s\n\n",
      q.start.id.c_str(), objective_name(q.o), q.tuned_specs.size(),
      static_cast<unsigned long long>(q.o.search.seed), objective_name(q.o), u.r.start.objective,
      u.r.best.objective, u.r.search.evaluations, u.seconds, u.bound_s, q.out_file.c_str());
  std::printf("%-26s %10s %20s %20s\n", "case", "bound", q.start.id.c_str(), q.tuned_id.c_str());
  for (std::size_t j = 0; j < u.cases.size(); ++j) {
    const TuneCase& c = u.cases[j];
    std::printf("%-26s %10s %11s (%5sx) %11s (%5sx)\n",
                (c.loaded.spec.name + (c.tuned_on ? "" : " (not tuned)")).c_str(),
                (num(c.bound) + bound_mark(c)).c_str(), num(u.r.start.cases[j].pi).c_str(),
                num(u.r.start.cases[j].ratio, 3).c_str(), num(u.r.best.cases[j].pi).c_str(),
                num(u.r.best.cases[j].ratio, 3).c_str());
  }
  std::printf(
      "(* an upper estimate of the bound: a local optimum, the true one may be lower; "
      "† not converged)\n\n%-34s %12s %12s\n",
      "parameter", "from", "tuned");
  for (std::size_t i = 0; i < u.r.space.size(); ++i) {
    std::printf("%-34s %12.5g %12.5g\n", u.r.space[i].name.c_str(), u.r.start_values[i],
                u.r.tuned_values[i]);
  }
  std::printf("design check: %s\n",
              u.r.best.check.empty() ? "none beyond building it" : u.r.best.check.c_str());
}

// The cases' bounds (cached), then the search, with its progress line.
Outcome run_tune(const Request& q) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  Outcome u;
  for (std::size_t i = 0; i < q.report_specs.size(); ++i) {
    TuneCase c;
    c.loaded = load_case(q.report_specs[i]);
    c.tuned_on = i < q.tuned_specs.size();
    u.cases.push_back(std::move(c));
  }
  BoundOptions bo;
  bo.jobs = q.o.jobs;
  bound_cases(u.cases, q.anchors, q.o.setup, bo, q.cache,
              [](const std::string& line) { std::cerr << "aero_tune: " << line << "\n"; });
  u.bound_s = elapsed();
  const bool tty = isatty(STDERR_FILENO);
  u.r = tune(q.start, u.cases, q.o, [&](const SearchProgress& p) {
    std::fprintf(stderr,
                 "%saero_tune %s: generation %d, %d/%d candidates on %zu cases, best %s %.4f, "
                 "step %.3f, %.0f s%s",
                 tty ? "\r" : "", q.start.id.c_str(), p.generation, p.evaluations,
                 q.o.search.evaluations, q.tuned_specs.size(), objective_name(q.o), p.best, p.sigma,
                 elapsed(), tty ? "   " : "\n");
  });
  if (tty) std::fprintf(stderr, "\n");
  u.seconds = elapsed();
  return u;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string cores = std::to_string(std::max(1u, std::thread::hardware_concurrency()));
  const cli::Args args(
      argc, argv, "aero_tune",
      "Tunes CONTROLLER's weights (a cascade, lqr, mpc or mrac tuning in the configs' "
      "controllers/ or a file: LQR Q, R and the observer; the MPC's weights, Laguerre "
      "parameters, horizon and observer; the cascade's gains; MRAC's gains, reference models and "
      "adaptation gains) by CMA-ES on the cases, for the lowest worst ratio of its index to each "
      "case's bound (tools/aero bound, anchored on the best of --anchor there). Every candidate "
      "passes the design's own checks first (LQR: 6 dB gain margin; MPC: stable unconstrained "
      "loop and observer; its constraints are never tuned). Writes the tuning beside CONTROLLER "
      "as NAME_tuned.pbtxt and reports both on every case, also those it was not tuned on.",
      options(cores),
      {{"CONTROLLER", "the tuning to start from: a name in the configs' controllers/ or a file"}},
      "Exit status: 0 written, 2 bad arguments or an existing --out, 1 failure.");
  const Request q = request(args);
  try {
    const Outcome u = run_tune(q);
    write_tuned(q.out_file, tuned_file_text(args, q, u));
    if (q.json) {
      print_json(q, u);
    } else {
      print_table(q, u);
    }
  } catch (const std::exception& e) {
    std::cerr << "aero_tune: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
