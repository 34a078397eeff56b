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

#include "aero/config/text_proto.h"
#include "aero/tuner/bound_cache.h"
#include "aero/tuner/tune.h"

using namespace aero;
using namespace aero::tuner;

namespace {

const char* kUsage =
    "usage: aero_tune CONTROLLER [--plant P[,P2...] --scenarios S1,S2,...] [--cases C1,...]\n"
    "                 [--objective max-ratio|sum] [--evaluations N] [--seed N] [--jobs N]\n"
    "                 [--out FILE] [--overwrite] [--report table|none] [--anchor A,B,...]\n"
    "                 [--sensors S] [--estimator E] [--cache DIR|none] [--json]\n"
    "                 [--config-dir D]\n\n"
    "Tunes CONTROLLER's weights (a cascade, lqr, mpc or mrac tuning in D/controllers or a\n"
    "file: LQR Q, R and the observer; the MPC's weights, Laguerre parameters, horizon and\n"
    "observer; the cascade's gains; MRAC's gains, reference models and adaptation gains) by\n"
    "CMA-ES on the cases, for the lowest worst ratio of its index to each case's bound\n"
    "(tools/aero bound, anchored on the best of --anchor there). Every candidate passes the\n"
    "design's own checks first (LQR: 6 dB gain margin; MPC: stable unconstrained loop and\n"
    "observer; its constraints are never tuned). Writes the tuning beside CONTROLLER as\n"
    "NAME_tuned.pbtxt and reports both on every case, also those it was not tuned on.\n\n"
    "  --plant P --scenarios S  the cases: every plant (a name in D/plant or a file, e.g. an\n"
    "                 identified model.pbtxt) with every scenario\n"
    "  --cases C,...  or the table's names (linear_test1, nonlinear_test2, ...,\n"
    "                 identified_test1 with --plant FILE) or PLANT:SCENARIO; default: the\n"
    "                 table's six\n"
    "  --objective    max-ratio (default): the worst PI/bound; sum: Σ PI/bound\n"
    "  --evaluations  candidates tried, the thesis tuning included (default 300)\n"
    "  --seed N       the search's seed (default 1): the same seed, the same result\n"
    "  --jobs N       runs at once (default: the cores)\n"
    "  --out FILE     default: CONTROLLER's folder/NAME_tuned.pbtxt; an existing file is\n"
    "                 refused without --overwrite, CONTROLLER's own file always\n"
    "  --report       table (default): also report on the table's cases; none\n"
    "  --anchor LIST  the bounds' anchors (default cascade,lqr,mpc,mrac)\n"
    "  --sensors S, --estimator E  what the controller sees (default aero, kalman: the table's)\n"
    "  --cache DIR    bounds kept by what they depend on (default $AERO_CACHE_DIR or\n"
    "                 ~/.cache/aero, /bounds); none: compute every one\n"
    "  --json         the report as one JSON object on stdout\n"
    "Exit status: 0 written, 2 bad arguments or an existing --out, 1 failure.\n";

[[noreturn]] void bad(const std::string& what) {
  std::cerr << "aero_tune: " << what << "\n";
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

long parse_count(const std::string& option, const std::string& v, long min) {
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || n < min) {
    bad(option + " needs an integer >= " + std::to_string(min) + ", not '" + v + "'");
  }
  return n;
}

std::string num(double v, int digits = 4) {
  if (!std::isfinite(v)) return "n/a";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string jnum(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string bound_mark(const TuneCase& c) {
  return (c.bound_exact ? "" : "*") + std::string(c.bound_converged ? "" : "†");
}

}  // namespace

int main(int argc, char** argv) {
  std::string controller, plants, scenarios, cases_arg, out_file, report = "table";
  std::string config_dir = AERO_CONFIG_DIR, anchor_list = "cascade,lqr,mpc,mrac";
  std::string cache = default_bound_cache();
  bool overwrite = false, json = false;
  TuneOptions o;
  o.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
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
      plants = value();
    } else if (a == "--scenarios") {
      scenarios = value();
    } else if (a == "--cases") {
      cases_arg = value();
    } else if (a == "--objective") {
      const std::string v = value();
      if (v == "max-ratio") {
        o.objective = Objective::kMaxRatio;
      } else if (v == "sum") {
        o.objective = Objective::kSumRatio;
      } else {
        bad("--objective is max-ratio or sum, not '" + v + "'");
      }
    } else if (a == "--evaluations") {
      o.search.evaluations = static_cast<int>(parse_count(a, value(), 1));
    } else if (a == "--seed") {
      o.search.seed = static_cast<std::uint64_t>(parse_count(a, value(), 0));
    } else if (a == "--jobs") {
      o.jobs = static_cast<int>(parse_count(a, value(), 1));
    } else if (a == "--out") {
      out_file = value();
    } else if (a == "--overwrite") {
      overwrite = true;
    } else if (a == "--report") {
      report = value();
      if (report != "table" && report != "none") bad("--report is table or none");
    } else if (a == "--anchor") {
      anchor_list = value();
    } else if (a == "--sensors") {
      o.setup.sensors = value();
    } else if (a == "--estimator") {
      o.setup.estimator = value();
    } else if (a == "--cache") {
      cache = value();
      if (cache == "none") cache.clear();
    } else if (a == "--json") {
      json = true;
    } else if (a == "--config-dir") {
      config_dir = value();
    } else if (!a.empty() && a[0] != '-' && controller.empty()) {
      controller = a;
    } else {
      bad("unknown argument '" + a + "'\n" + kUsage);
    }
  }
  if (controller.empty()) bad(std::string("which controller? \n") + kUsage);
  if (plants.empty() != scenarios.empty()) bad("--plant and --scenarios go together");
  if (!plants.empty() && !cases_arg.empty()) bad("--cases or --plant with --scenarios, not both");
  o.setup.config_dir = config_dir;

  // Everything that can be refused is, before any run.
  LoadedController start;
  std::vector<CaseSpec> tuned_specs, report_specs;
  std::vector<LoadedController> anchors;
  try {
    start = load_controller_config(config_path(config_dir, "controllers", controller));
    parameter_space(start.proto);
    if (!plants.empty()) {
      tuned_specs = case_product(config_dir, split(plants), split(scenarios));
    } else if (!cases_arg.empty()) {
      tuned_specs = cases_by_name(config_dir, split(cases_arg));
    } else {
      tuned_specs = table_cases(config_dir);
    }
    if (tuned_specs.empty()) bad("no case to tune on");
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
    for (const std::string& n : split(anchor_list)) {
      anchors.push_back(load_controller_config(config_path(config_dir, "controllers", n)));
    }
    if (anchors.empty()) bad("--anchor needs at least one controller");
  } catch (const std::invalid_argument& e) {
    bad(e.what());
  } catch (const config::ConfigError& e) {
    bad(e.what());
  }
  const std::filesystem::path input = std::filesystem::absolute(start.path);
  if (out_file.empty()) {
    out_file = (input.parent_path() / (input.stem().string() + "_tuned.pbtxt")).string();
  }
  std::error_code ec;
  if (std::filesystem::equivalent(out_file, input, ec)) {
    bad("--out " + out_file + " is the tuning being tuned: it is never written over");
  }
  if (std::filesystem::exists(out_file) && !overwrite) {
    bad(out_file + " exists: --overwrite to replace it, or --out another file");
  }
  const std::string tuned_id = start.id + "_tuned";
  if (tuned_id.size() > 31) bad("the tuned id '" + tuned_id + "' is over 31 characters");

  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  try {
    std::vector<TuneCase> cases;
    for (std::size_t i = 0; i < report_specs.size(); ++i) {
      TuneCase c;
      c.loaded = load_case(report_specs[i]);
      c.tuned_on = i < tuned_specs.size();
      cases.push_back(std::move(c));
    }
    BoundOptions bo;
    bo.jobs = o.jobs;
    bound_cases(cases, anchors, o.setup, bo, cache,
                [](const std::string& line) { std::cerr << "aero_tune: " << line << "\n"; });
    const double bound_s = elapsed();
    const bool tty = isatty(STDERR_FILENO);
    const char* objective_name = o.objective == Objective::kMaxRatio ? "max-ratio" : "sum";
    const TuneResult r = tune(start, cases, o, [&](const SearchProgress& p) {
      std::fprintf(stderr,
                   "%saero_tune %s: generation %d, %d/%d candidates on %zu cases, best %s %.4f, "
                   "step %.3f, %.0f s%s",
                   tty ? "\r" : "", start.id.c_str(), p.generation, p.evaluations,
                   o.search.evaluations, tuned_specs.size(), objective_name, p.best, p.sigma,
                   elapsed(), tty ? "   " : "\n");
    });
    if (tty) std::fprintf(stderr, "\n");
    const double seconds = elapsed();
    config::ControllerConfig tuned = r.tuned;
    tuned.set_id(tuned_id);
    std::ostringstream file;
    std::string command = "tools/aero tune";
    for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
    file << "# " << tuned_id << ": " << start.id << " (" << input.filename().string()
         << ") tuned by `" << command << "`, docs/CONTROLLERS.md \"The tuner\".\n"
         << "# Objective " << objective_name << " over";
    for (const CaseSpec& s : tuned_specs) file << " " << s.name;
    file << "; seed " << o.search.seed << ", " << r.search.evaluations << " candidates, "
         << num(seconds, 0) << " s.\n# case: bound, " << start.id
         << " PI (ratio), tuned PI (ratio)\n";
    for (std::size_t j = 0; j < cases.size(); ++j) {
      file << "#   " << cases[j].loaded.spec.name << (cases[j].tuned_on ? "" : " (not tuned on)")
           << ": " << num(cases[j].bound) << bound_mark(cases[j]) << ", "
           << num(r.start.cases[j].pi) << " (" << num(r.start.cases[j].ratio, 3) << "x), "
           << num(r.best.cases[j].pi) << " (" << num(r.best.cases[j].ratio, 3) << "x)\n";
    }
    file << "# Design check: " << (r.best.check.empty() ? "none beyond building it" : r.best.check)
         << "\n"
         << tuning_text(tuned);
    // The file is complete or absent: written beside, then renamed over.
    const std::string tmp = out_file + ".tmp";
    {
      std::ofstream f(tmp);
      f << file.str();
      if (!f) throw std::runtime_error("cannot write " + tmp);
    }
    std::filesystem::rename(tmp, out_file);
    load_controller_config(out_file);  // what was written loads
    if (json) {
      std::cout << "{\"controller\": \"" << start.id << "\", \"out\": \"" << out_file
                << "\", \"objective\": \"" << objective_name << "\", \"seed\": " << o.search.seed
                << ", \"evaluations\": " << r.search.evaluations
                << ", \"generations\": " << r.search.generations
                << ", \"seconds\": " << jnum(seconds) << ", \"bound_seconds\": " << jnum(bound_s)
                << ", \"start_objective\": " << jnum(r.start.objective)
                << ", \"tuned_objective\": " << jnum(r.best.objective) << ", \"cases\": [";
      for (std::size_t j = 0; j < cases.size(); ++j) {
        const TuneCase& c = cases[j];
        std::cout << (j ? ", " : "") << "{\"case\": \"" << c.loaded.spec.name
                  << "\", \"tuned_on\": " << (c.tuned_on ? "true" : "false")
                  << ", \"bound\": " << jnum(c.bound)
                  << ", \"bound_exact\": " << (c.bound_exact ? "true" : "false")
                  << ", \"bound_converged\": " << (c.bound_converged ? "true" : "false")
                  << ", \"start_pi\": " << jnum(r.start.cases[j].pi)
                  << ", \"start_ratio\": " << jnum(r.start.cases[j].ratio)
                  << ", \"tuned_pi\": " << jnum(r.best.cases[j].pi)
                  << ", \"tuned_ratio\": " << jnum(r.best.cases[j].ratio) << "}";
      }
      std::cout << "], \"parameters\": [";
      for (std::size_t i = 0; i < r.space.size(); ++i) {
        std::cout << (i ? ", " : "") << "{\"name\": \"" << r.space[i].name
                  << "\", \"start\": " << jnum(r.start_values[i])
                  << ", \"tuned\": " << jnum(r.tuned_values[i]) << "}";
      }
      std::cout << "]}\n";
    } else {
      std::printf(
          "%s tuned (%s over %zu cases, seed %llu): %s %.4f -> %.4f, %d candidates, "
          "%.0f s (bounds %.0f s)\nwrote %s\n\n",
          start.id.c_str(), objective_name, tuned_specs.size(),
          static_cast<unsigned long long>(o.search.seed), objective_name, r.start.objective,
          r.best.objective, r.search.evaluations, seconds, bound_s, out_file.c_str());
      std::printf("%-26s %10s %20s %20s\n", "case", "bound", start.id.c_str(), tuned_id.c_str());
      for (std::size_t j = 0; j < cases.size(); ++j) {
        const TuneCase& c = cases[j];
        std::printf("%-26s %10s %11s (%5sx) %11s (%5sx)\n",
                    (c.loaded.spec.name + (c.tuned_on ? "" : " (not tuned)")).c_str(),
                    (num(c.bound) + bound_mark(c)).c_str(), num(r.start.cases[j].pi).c_str(),
                    num(r.start.cases[j].ratio, 3).c_str(), num(r.best.cases[j].pi).c_str(),
                    num(r.best.cases[j].ratio, 3).c_str());
      }
      std::printf(
          "(* an upper estimate of the bound: a local optimum, the true one may be lower; "
          "† not converged)\n\n%-34s %12s %12s\n",
          "parameter", "from", "tuned");
      for (std::size_t i = 0; i < r.space.size(); ++i) {
        std::printf("%-34s %12.5g %12.5g\n", r.space[i].name.c_str(), r.start_values[i],
                    r.tuned_values[i]);
      }
      std::printf("design check: %s\n",
                  r.best.check.empty() ? "none beyond building it" : r.best.check.c_str());
    }
  } catch (const std::exception& e) {
    std::cerr << "aero_tune: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
