// aero_table: the results table of thesis Tables 5 and 6, in-process.
//   aero_table --out DIR [--config-dir D] [--controllers a,b] [--cases c1,c2] [--no-plots]
//              [--sensors aero|ideal|FILE] [--estimator kalman|passthrough|FILE] [--seed N]
// Every controller runs on {linear, nonlinear} x {test1, test2, test1_edited}; test2 is
// actuator damage (plant/*_damaged.pbtxt) with the controllers NOT re-tuned. By default the
// controllers see the AERO's sensors (quantised encoders, noisy biased gyro) through the
// Kalman filter, as on the rig; the PI is scored on the true angles. Every cell uses the same
// sensor seed: the controllers are compared on the same noise. Writes DIR/table.md,
// DIR/table.json and DIR/<controller>_<plant>_<test>.png.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/config/table.pb.h"
#include "aero/config/text_proto.h"
#include "aero/estimation/estimator.h"
#include "aero/estimation/sensor_model.h"
#include "aero/report/json.h"
#include "aero/sim/closed_loop.h"
#include "aero/tuner/bound_cache.h"
#include "aero/util/plot.h"
#include "table_report.h"

namespace {

using namespace aero;
using namespace aero::table;

void plot_cell(const std::string& png, const std::string& title, const ClosedLoopResult& r) {
  PlotSeries pitch{"pitch", {}, {}}, pitch_ref{"pitch command", {}, {}, "steps"};
  PlotSeries yaw{"yaw", {}, {}}, yaw_ref{"yaw command", {}, {}, "steps"};
  PlotSeries v0{"V0 (pitch motor)", {}, {}}, v1{"V1 (yaw motor)", {}, {}};
  for (std::size_t i = 0; i < r.trace.size(); i += 10) {
    const TraceSample& s = r.trace[i];
    for (PlotSeries* p : {&pitch, &pitch_ref, &yaw, &yaw_ref, &v0, &v1}) p->x.push_back(s.t_s);
    pitch.y.push_back(rad_to_deg(s.x_true[kPitch]));
    pitch_ref.y.push_back(rad_to_deg(s.reference.pitch_rad));
    yaw.y.push_back(rad_to_deg(s.x_true[kYaw]));
    yaw_ref.y.push_back(rad_to_deg(s.reference.yaw_rad));
    v0.y.push_back(s.u[kV0]);
    v1.y.push_back(s.u[kV1]);
  }
  plot_png(png, title,
           {{"Pitch", "t [s]", "deg", {pitch_ref, pitch}},
            {"Yaw", "t [s]", "deg", {yaw_ref, yaw}},
            {"Motor voltages", "t [s]", "V", {v0, v1}}});
}

// The error left when the response has settled: RMS over the last 2 s before each change
// of the command (sec. 9's steady-state error), both axes [deg].
double settled_error_deg(const ClosedLoopResult& r, const Scenario& scenario) {
  double sum = 0.0;
  long n = 0;
  std::vector<double> ends;
  for (const auto& step : scenario.schedule.steps()) ends.push_back(step.t_from_ns * 1e-9);
  ends.push_back(scenario.duration_s);
  for (const TraceSample& s : r.trace) {
    bool in_window = false;
    for (double end : ends) in_window |= s.t_s >= end - 2.0 && s.t_s < end && end > 2.0;
    if (!in_window) continue;
    const double ep = s.reference.pitch_rad - s.x_true[kPitch];
    const double ey = s.reference.yaw_rad - s.x_true[kYaw];
    sum += ep * ep + ey * ey;
    ++n;
  }
  return n ? rad_to_deg(std::sqrt(sum / n)) : NAN;
}

std::vector<cli::Option> options() {
  return {
      {"--out", "DIR", "", "where the table goes; required"},
      {"--controllers", "a,b,...", "",
       "controller files in the configs' controllers/ (default: cascade,lqr,mpc,mrac,"
       "mrac_mit,mrac_normalized,mrac_fixed,lqr_self_tuning,mpc_self_tuning and each of "
       "cascade_tuned,lqr_tuned,mpc_tuned,mrac_tuned there is)"},
      {"--cases", "c,...", "",
       "subset of linear_test1,nonlinear_test1,linear_test2,nonlinear_test2,"
       "linear_test1_edited,nonlinear_test1_edited"},
      {"--sensors", "S", "aero",
       "the simulated sensors: a name in the configs' sensors/ or a .pbtxt (aero: the AERO's "
       "encoders and gyro; 'ideal': the true state)"},
      {"--estimator", "E", "kalman",
       "the state estimator: a name in the configs' estimators/ or a .pbtxt ('passthrough' "
       "with ideal sensors is the noise-free table)"},
      {"--seed", "N", "",
       "sensor noise seed, the same for every cell (default: the sensor file's)"},
      {"--no-plots", "", "", "no PNG per cell"},
      {"--no-bound", "", "",
       "skip the performance bound of each case (tools/aero bound, anchored on the case's "
       "best row; a nonlinear one takes about a minute), printed beside every PI as a ratio"},
      {"--cache", "DIR|none", "",
       "bounds kept by what they depend on (default $AERO_CACHE_DIR or ~/.cache/aero, "
       "/bounds; 'none')"},
      {"--plant", "FILE", "",
       "also the cases identified_test1 and identified_test1_edited on this plant (tools/aero "
       "sysid's DIR/model.pbtxt), each LQR and MPC twice: as the thesis designed it, and "
       "re-designed on FILE (its linear design)"},
      cli::config_dir_option(),
  };
}

// The rows: the given controllers, or the default ones with each tuned tuning there is.
std::vector<std::string> rows_of(const cli::Args& args, const std::string& config_dir) {
  if (args.given("--controllers")) return args.list("--controllers");
  std::vector<std::string> controllers = {"cascade",
                                          "lqr",
                                          "mpc",
                                          "mrac",
                                          "mrac_mit",
                                          "mrac_normalized",
                                          "mrac_fixed",
                                          "lqr_self_tuning",
                                          "mpc_self_tuning"};
  // A tuned tuning is a row when it is there (tools/aero tune writes them).
  for (const std::string family : {"cascade", "lqr", "mpc", "mrac"}) {
    const std::string c = family + "_tuned";
    if (std::filesystem::is_regular_file(config_dir + "/controllers/" + c + ".pbtxt")) {
      controllers.push_back(c);
    }
  }
  return controllers;
}

// {linear, nonlinear} x {test1, test2, test1_edited}, the identified plant's two, filtered.
std::vector<Case> cases_of(const cli::Args& args, const std::string& identified) {
  const std::vector<std::string> case_filter = args.list("--cases");
  std::vector<Case> cases;
  for (const std::string plant : {"linear", "nonlinear"}) {
    cases.push_back({plant, "test1", "plant/" + plant + ".pbtxt", "scenarios/test1.pbtxt"});
    cases.push_back({plant, "test2", "plant/" + plant + "_damaged.pbtxt", "scenarios/test1.pbtxt"});
    cases.push_back(
        {plant, "test1_edited", "plant/" + plant + ".pbtxt", "scenarios/test1_edited.pbtxt"});
  }
  if (!identified.empty()) {
    cases.push_back({"identified", "test1", identified, "scenarios/test1.pbtxt"});
    cases.push_back({"identified", "test1_edited", identified, "scenarios/test1_edited.pbtxt"});
  }
  if (!case_filter.empty()) {
    std::vector<Case> kept;
    for (const Case& c : cases) {
      if (std::find(case_filter.begin(), case_filter.end(), c.name()) != case_filter.end()) {
        kept.push_back(c);
      }
    }
    if (kept.empty()) {
      args.fail("--cases matched no case");
    }
    cases = kept;
  }
  return cases;
}

Request request(const cli::Args& args) {
  Request q;
  q.out_dir = args.get("--out");
  if (q.out_dir.empty()) args.fail("--out DIR is required");
  q.config_dir = cli::config_dir(args);
  q.estimator_name = args.get("--estimator");
  q.sensors_name = args.get("--sensors");
  if (args.given("--seed")) q.seed = static_cast<std::uint64_t>(args.integer("--seed", 0));
  q.controllers = rows_of(args, q.config_dir);
  q.cache = args.given("--cache") ? args.get("--cache") : tuner::default_bound_cache();
  if (q.cache == "none") q.cache.clear();
  q.identified = args.get("--plant");
  q.plots = !args.flag("--no-plots");
  q.with_bound = !args.flag("--no-bound");
  q.cases = cases_of(args, q.identified);
  return q;
}

// The sensors and the estimator built once, so that a bad name fails before any run; the
// noise seed they draw with (only when there is noise to draw). Throws what they throw.
std::uint64_t probe_seed(const Request& q) {
  std::uint64_t seed_used = 0;
  auto probe = make_sensor_model(q.sensors_name, q.config_dir, q.seed);
  make_estimator(q.estimator_name, q.config_dir);
  // The seed only matters when there is noise to draw.
  const auto* aero_sensors = dynamic_cast<const AeroSensors*>(probe.get());
  if (aero_sensors && (aero_sensors->config().gyro_noise_rad_s > 0.0 ||
                       aero_sensors->config().gyro_bias_walk_rad_s_sqrt_s > 0.0)) {
    seed_used = aero_sensors->config().seed;
  }
  return seed_used;
}

std::string path_of(const std::string& config_dir, const std::string& f) {
  return f.find('/') == 0 || f.rfind("./", 0) == 0 || std::filesystem::exists(f)
             ? f
             : config_dir + "/" + f;
}

// The rows of a case: each controller, and on an identified plant each LQR and MPC also
// re-designed on it: (row name, design model).
std::vector<std::pair<std::string, std::string>> entries_for(
    const Request& q, const std::vector<LoadedController>& loaded, const Case& cs) {
  std::vector<std::pair<std::string, std::string>> e;
  for (std::size_t c = 0; c < loaded.size(); ++c) {
    e.push_back({q.controllers[c], ""});
    const std::string& alg = loaded[c].algorithm;
    if (cs.plant == "identified" && (alg == "lqr" || alg == "mpc")) {
      e.push_back({q.controllers[c] + " re-designed", cs.plant_file});
    }
  }
  return e;
}

// One row on one case: its run (kept for the bound's anchor), its numbers, its plot.
Cell run_cell(const Request& q, const LoadedController& loaded, const std::string& row,
              const std::string& design_model, const Case& cs, const Scenario& scenario,
              const PlantSimulator& sim, std::size_t index, std::size_t total,
              ClosedLoopResult& r_out) {
  Cell cell;
  cell.controller = row;
  cell.plant = cs.plant;
  cell.test = cs.test;
  std::cerr << "[" << index + 1 << "/" << total << "] " << cell.controller << " on " << cs.name()
            << " ... " << std::flush;
  const auto start = std::chrono::steady_clock::now();
  auto controller = make_controller(loaded, q.config_dir, design_model);
  auto sensors = make_sensor_model(q.sensors_name, q.config_dir, q.seed);
  auto estimator = make_estimator(q.estimator_name, q.config_dir);
  ClosedLoopOptions options;
  options.keep_trace = true;
  const ClosedLoopResult& r = r_out =
      run_closed_loop(scenario, sim, *sensors, *estimator, *controller, options);
  cell.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  cell.pi = r.performance_index;
  cell.finite = std::isfinite(r.performance_index);
  cell.max_pitch_deg = rad_to_deg(r.max_abs_pitch_rad);
  long saturated = 0;
  for (const TraceSample& t : r.trace) {
    saturated += t.u.cwiseAbs().maxCoeff() >= options.voltage_limit_v - 1e-9;
  }
  cell.saturated_fraction = static_cast<double>(saturated) / r.steps;
  cell.settled_error_deg = settled_error_deg(r, scenario);
  std::cerr << "PI " << fmt(cell.pi, 2) << " (" << fmt(cell.seconds, 1) << " s)\n";
  if (q.plots) {
    std::string file = cell.controller;
    std::replace(file.begin(), file.end(), ' ', '_');
    plot_cell(
        q.out_dir + "/" + file + "_" + cs.name() + ".png",
        cell.controller + " on the " + cs.plant + " model, " + cs.test + ", PI " + fmt(cell.pi, 2),
        r);
  }
  return cell;
}

// The case's bound on the plant itself (no sensors, no estimator), each segment from where
// the best row of the case stood: no row is below it.
CaseBound case_bound(const Request& q, const Case& cs, const config::LoadedPlant& plant,
                     const Scenario& scenario, const std::vector<Cell>& cells,
                     const std::vector<ClosedLoopResult>& runs) {
  // On the plant itself (no sensors, no estimator), each segment from where the best row
  // of the case stood: no row is below it.
  std::vector<tuner::NamedRun> named;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    named.push_back({cells[cells.size() - runs.size() + i].controller, &runs[i]});
  }
  std::cerr << "bound on " << cs.name() << " ... " << std::flush;
  const auto start = std::chrono::steady_clock::now();
  const tuner::LoadedCase lc{
      {cs.name(), path_of(q.config_dir, cs.plant_file), q.config_dir + "/" + cs.scenario_file},
      plant,
      scenario,
      std::make_shared<PlantSimulator>(plant.model, scenario.period_s)};
  BoundOptions bo;
  bo.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool cached = false;
  const PerformanceBound b = tuner::cached_anchored_bound(lc, named, bo, q.cache, &cached);
  CaseBound cb;
  cb = {b.performance_index, b.converged, tuner::bound_is_exact(plant.params), b.relative_gap(),
        b.anchor};
  std::cerr
      << "PI " << bound_text(cb, 3) << ", anchored on " << b.anchor << " ("
      << (cached
              ? "from " + q.cache
              : fmt(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                    1) +
                    " s")
      << ")\n";
  return cb;
}

// Every row on every case, and each case's bound.
Results run_table(const Request& q) {
  Results res;
  std::filesystem::create_directories(q.out_dir);
  std::vector<LoadedController> loaded;
  for (const std::string& name : q.controllers) {
    loaded.push_back(load_controller_config(q.config_dir + "/controllers/" + name + ".pbtxt"));
  }
  std::size_t total = 0;
  for (const Case& cs : q.cases) total += entries_for(q, loaded, cs).size();
  for (const Case& cs : q.cases) {
    const auto plant = config::load_plant(path_of(q.config_dir, cs.plant_file));
    const Scenario scenario = config::load_scenario(q.config_dir + "/" + cs.scenario_file);
    const PlantSimulator sim(plant.model, scenario.period_s);
    std::vector<ClosedLoopResult> runs;  // every row's, to anchor the bound on the best
    for (const auto& [row, design_model] : entries_for(q, loaded, cs)) {
      const std::size_t c = static_cast<std::size_t>(
          std::find(q.controllers.begin(), q.controllers.end(), row.substr(0, row.find(' '))) -
          q.controllers.begin());
      ClosedLoopResult r;
      res.cells.push_back(
          run_cell(q, loaded[c], row, design_model, cs, scenario, sim, res.cells.size(), total, r));
      runs.push_back(std::move(r));
      runs.back().trace.shrink_to_fit();
    }
    if (q.with_bound) res.bounds[cs.name()] = case_bound(q, cs, plant, scenario, res.cells, runs);
  }
  return res;
}

}  // namespace

int main(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_table",
      "Runs every controller in-process on {linear, nonlinear} x {test1, test2, test1_edited} and "
      "writes DIR/table.md (thesis Tables 5-6 form), DIR/table.json and one PNG per cell.",
      options());
  Request q = request(args);
  try {
    q.seed_used = probe_seed(q);
  } catch (const std::exception& e) {
    std::cerr << "aero_table: " << e.what() << "\n";
    return 2;
  }
  Results res;
  try {
    res = run_table(q);
  } catch (const std::exception& e) {
    std::cerr << "aero_table: " << e.what() << "\n";
    return 1;
  }
  write_markdown(q, res);
  write_table_json(q, res);
  std::cerr << "aero_table: wrote " << q.out_dir << "/table.md, table.json"
            << (q.plots ? " and plots" : "") << "\n";
  return 0;
}
