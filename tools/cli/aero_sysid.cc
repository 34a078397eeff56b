// aero_sysid: identification of the one plant model from measured records (docs/SYSID.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/controller_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/model/parts.h"
#include "aero/sysid/change.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/identify.h"
#include "aero/sysid/report.h"
#include "aero/util/csv.h"

namespace {

std::string show(double v) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

std::vector<aero::sysid::Record> read_records(const std::vector<std::string>& specs) {
  std::vector<std::string> paths, holds;
  for (const auto& s : specs) {
    const auto colon = s.rfind(":hold=");
    paths.push_back(colon == std::string::npos ? s : s.substr(0, colon));
    holds.push_back(colon == std::string::npos ? "" : s.substr(colon + 6));
  }
  std::fprintf(stderr, "aero_sysid: reading %zu files\n", paths.size());
  std::vector<aero::sysid::Record> records = aero::sysid::load_records(paths);
  for (std::size_t i = 0; i < paths.size(); ++i) {
    for (auto& r : records) {
      if (r.path != paths[i] || holds[i].empty()) continue;
      (holds[i] == "pitch" ? r.held.pitch : r.held.yaw) = true;
      r.notes.push_back(holds[i] + " held (locked) as the command line says");
    }
  }
  return records;
}

// "nonlinear", "linear" or a file: the declared model and its name for the report.
aero::config::LoadedPlant declared_model(const std::string& spec, const std::string& config_dir) {
  if (spec == "nonlinear") return aero::config::load_plant(config_dir + "/plant/nonlinear.pbtxt");
  if (spec == "linear") return aero::config::load_plant(config_dir + "/plant/quanser.pbtxt");
  return aero::config::load_plant(spec);
}

void print_result(const aero::sysid::SysidResult& r, const std::string& out) {
  for (const auto& rec : r.records) {
    std::printf("%s%s, held-out free-run NRMSE (pitch / yaw) from %s s:\n", rec.name.c_str(),
                rec.feedback ? " (closed loop)" : "", show(rec.t_split_s).c_str());
    for (const auto& row : rec.rows) {
      std::printf("  %-18s %s / %s\n", row.name.c_str(), show(row.free_run.pitch).c_str(),
                  show(row.free_run.yaw).c_str());
    }
    for (const auto& w : rec.windows) {
      if (w.what != "step") continue;
      std::printf("  step %s-%s s:", show(w.t0_s).c_str(), show(w.t1_s).c_str());
      for (const auto& [name, s] : w.free_run) {
        std::printf(" %s %s / %s;", name.c_str(), show(s.pitch).c_str(), show(s.yaw).c_str());
      }
      std::printf("\n");
    }
  }
  std::printf("parts added:");
  if (r.parts.empty()) std::printf(" none");
  for (const auto& e : r.parts) std::printf(" %s;", e.c_str());
  std::printf("\nfinal: %s. %s\n", r.kept_as_given ? "the model as given" : "the identified model",
              r.kept_why.c_str());
  for (const auto& u : r.unexplained) std::printf("unexplained: %s\n", u.text.c_str());
  for (const auto& rec : r.records) {
    if (rec.change.detected)
      std::printf("plant change in %s: %s at %.2f s\n", rec.name.c_str(), rec.change.axis.c_str(),
                  rec.change.t_s);
  }
  std::printf("analysis %.2f s; report in %s/report.md, model in %s/model.pbtxt\n", r.seconds,
              out.c_str(), out.c_str());
}

int write_record_csv(const aero::sysid::Record& d, const std::string& path) {
  std::vector<std::vector<double>> rows(d.size());
  for (std::size_t i = 0; i < d.size(); ++i)
    rows[i] = {d.t_s[i], d.v0_v[i], d.v1_v[i], d.pitch_rad[i], d.yaw_rad[i]};
  aero::write_csv(path, {"t", "v0", "v1", "pitch", "yaw"}, rows);
  std::printf("wrote %s (%zu samples)\n", path.c_str(), d.size());
  return 0;
}

struct Args {
  std::vector<std::string> records;
  std::string out, model, config_dir, generate, truth;
  std::string generate_open_loop, baseline;
  aero::sysid::ExperimentConfig exp;
  aero::sysid::SysidOptions opt;
  aero::sysid::ReportOptions rep;
  std::string command_line;
};

const std::vector<aero::cli::Option> kOptions = {
    {"--record", "CSV[:hold=AXIS]", "",
     "columns t,v0,v1 and any of pitch,yaw,pitch_rate,yaw_rate, rotor0_speed,rotor1_speed; a "
     "file with t and rotor speeds only is merged into the record with its time base. The first "
     "record is the primary one. :hold=pitch says that joint was locked (otherwise a missing axis "
     "is chosen held or free by the declared model's fit, and said). A recorder log is read "
     "through its CSV export: tools/aero export LOG > run.csv",
     true},
    {"--input", "CSV", "", "one --record", true},
    {"--out", "DIR", "",
     "report.json, report.md, fit.png, identified.pbtxt, model.pbtxt (the final model: "
     "tools/aero run --plant DIR/model.pbtxt flies it), design_model.pbtxt (its linear design "
     "model)"},
    {"--model", "M", "nonlinear",
     "the declared model: nonlinear (Eq. 18-19) | linear (Eq. 156, quanser.pbtxt) | FILE.pbtxt "
     "(any plant model, an identified one too)"},
    {"--search", "S", "auto",
     "auto (free-run for a nonlinear model, equation-error for a linear one) | free-run | "
     "equation-error"},
    {"--parts", "A,B,...", "",
     "try only these parts (\"motor_lag v1,stribeck_friction yaw\"); the opt-in parts "
     "(inertia_coupling yaw, thrust_friction v0/v1) only so"},
    {"--est-fraction", "F", "0.6", "estimation share of each record (moved by excitation)"},
    {"--closed-loop-horizon", "S", "5",
     "a closed-loop record is fitted in runs of S s from the measured state"},
    {"--max-steps", "N", "6", "at most N parts added"},
    {"--no-leave-one-out", "", "", "do not refit without each closed-loop record"},
    {"--no-plots", "", "", "skip fit.png (gnuplot)"},
    {"--baseline", "FILE", "",
     "instead: what changed against FILE (an identified model.pbtxt) in the new records: the "
     "values and parts that moved beyond their uncertainty"},
    aero::cli::config_dir_option(),
    {"--generate", "CSV", "",
     "instead: write a synthetic closed-loop experiment (the configs' cascade P-PI, PRBS dither, "
     "2048/4096-count encoders, disturbance)"},
    {"--generate-open-loop", "CSV", "", "instead: a synthetic open-loop record (voltage steps)"},
    {"--truth", "FILE", "",
     "their plant (default: plant/linear.pbtxt closed loop; the thesis' nonlinear model with "
     "rotor reaction on both motors open loop)"},
    {"--duration", "S", "120", "their length"},
    {"--seed", "N", "1", "their random seed"},
    {"--pitch-range", "R", "0.8", "closed loop: set-points uniform in +-R rad"},
};

Args parse(int argc, char** argv) {
  const aero::cli::Args args(
      argc, argv, "aero_sysid",
      "aero_sysid --record CSV[:hold=AXIS] [--record CSV ...] --out DIR [options]\n"
      "aero_sysid --input CSV --out DIR [options]      (the same, one record)\n"
      "aero_sysid --baseline MODEL.pbtxt --record CSV [--record CSV ...] [--out DIR]\n\n"
      "Fits the one plant model (docs/MODEL.md) to records of one rig at once: the declared "
      "model gives the structure and the priors; the search adds parts of the model's library "
      "(motor lag, rotor reaction, thrust inflow, input delay, Stribeck friction, ...) one at a "
      "time, each judged on data its fit has not seen; the final model is kept only when it "
      "predicts the records' held-out parts no worse than the model as given (the mean of both "
      "axes over every record); closed-loop records are also left out in turn and their steps "
      "scored.",
      kOptions, {}, "exit: 0 done, 1 failure (bad data, unreadable file), 2 bad usage");
  Args a;
  a.command_line = "tools/aero sysid " + args.arguments();
  for (const char* f : {"--record", "--input"}) {
    for (const std::string& v : args.values(f)) a.records.push_back(v);
  }
  a.out = args.get("--out");
  a.model = args.get("--model");
  a.generate = args.get("--generate");
  a.generate_open_loop = args.get("--generate-open-loop");
  a.truth = args.get("--truth");
  a.baseline = args.get("--baseline");
  a.rep.plots = !args.flag("--no-plots");
  a.opt.leave_one_out = !args.flag("--no-leave-one-out");
  a.exp.duration_s = args.number("--duration", 10.0, 3600.0);
  a.exp.seed = static_cast<std::uint64_t>(args.integer("--seed", 0));
  // Inside the pitch stops (1.05 rad).
  a.exp.pitch_range_rad = args.number("--pitch-range", 0.01, 1.0);
  a.opt.est_fraction = args.number("--est-fraction", 0.15, 0.9);
  a.opt.max_steps = static_cast<int>(args.integer("--max-steps", 0, 20));
  const std::string& search = args.choice("--search", {"auto", "free-run", "equation-error"});
  a.opt.search = search == "auto"       ? aero::sysid::SearchStrategy::kAuto
                 : search == "free-run" ? aero::sysid::SearchStrategy::kFreeRun
                                        : aero::sysid::SearchStrategy::kEquationError;
  a.opt.closed_loop_horizon_s = args.number("--closed-loop-horizon", 0.5, 60.0);
  a.opt.library = args.list("--parts");
  const bool generating = !a.generate.empty() || !a.generate_open_loop.empty();
  if (!generating && a.records.empty()) args.fail("--record (or --input) is required");
  if (!generating && a.baseline.empty() && a.out.empty()) args.fail("--out is required");
  a.config_dir = aero::cli::config_dir(args);
  for (const std::string& r : a.records) {
    const auto colon = r.rfind(":hold=");
    const std::string hold = colon == std::string::npos ? "" : r.substr(colon + 6);
    if (!hold.empty() && hold != "pitch" && hold != "yaw") {
      args.fail("--record " + r + ": hold= must be pitch or yaw");
    }
  }
  return a;
}

int generate(const Args& a) {
  if (!a.generate_open_loop.empty()) {
    aero::PlantParams truth =
        a.truth.empty() ? aero::config::load_plant(a.config_dir + "/plant/nonlinear.pbtxt").params
                        : aero::config::load_plant(a.truth).params;
    if (a.truth.empty()) {
      for (int m = 0; m < 2; ++m) {
        aero::set_part(truth, "motor_lag", m, {{"time_constant_s", 0.1}});
        aero::set_part(truth, "rotor_reaction", m, {{"inertia_kg_m2", 2e-5}});
      }
    }
    aero::sysid::OpenLoopConfig c;
    c.duration_s = a.exp.duration_s;
    c.seed = a.exp.seed;
    return write_record_csv(aero::sysid::open_loop_record(truth, c), a.generate_open_loop);
  }
  const std::string path = a.truth.empty() ? a.config_dir + "/plant/linear.pbtxt" : a.truth;
  const auto lp = aero::config::load_plant(path);
  auto controller = aero::make_controller(
      aero::load_controller_config(a.config_dir + "/controllers/cascade.pbtxt"), a.config_dir);
  std::fprintf(stderr, "aero_sysid: simulating %.0f s of closed loop on %s...\n", a.exp.duration_s,
               path.c_str());
  return write_record_csv(aero::sysid::closed_loop_record(lp.params, *controller, a.exp),
                          a.generate);
}

}  // namespace

int main(int argc, char** argv) {
  Args a = parse(argc, argv);
  try {
    if (!a.generate.empty() || !a.generate_open_loop.empty()) return generate(a);
    std::vector<aero::sysid::Record> records = read_records(a.records);
    const auto progress = [](const std::string& line) {
      std::fprintf(stderr, "%s\n", line.c_str());
    };
    if (!a.baseline.empty()) {
      const aero::config::LoadedPlant base = aero::config::load_plant(a.baseline);
      aero::sysid::ChangeOptions co;
      co.progress = progress;
      const aero::sysid::ChangeResult c =
          aero::sysid::what_changed(records, base.params, base.uncertainty, co);
      std::printf("%s", aero::sysid::change_text(c, a.baseline).c_str());
      if (!a.out.empty()) aero::sysid::write_change_report(c, a.baseline, a.out, a.command_line);
      return 0;
    }
    const aero::config::LoadedPlant declared = declared_model(a.model, a.config_dir);
    a.opt.progress = progress;
    a.opt.fit.progress = progress;
    const aero::sysid::SysidResult r =
        aero::sysid::identify(records, declared.params, a.model, a.opt);
    aero::sysid::write_report(r, records, a.out, a.command_line, a.rep);
    print_result(r, a.out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aero_sysid: %s\n", e.what());
    return 1;
  }
  return 0;
}
