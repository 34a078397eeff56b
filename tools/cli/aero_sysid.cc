// aero_sysid: identification of the one plant model from measured records (docs/SYSID.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "aero/config/controller_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/model/parts.h"
#include "aero/sysid/change.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/identify.h"
#include "aero/sysid/report.h"
#include "aero/util/csv.h"

namespace {

const char* const kUsage =
    R"(usage: aero_sysid --record CSV[:hold=AXIS] [--record CSV ...] --out DIR [options]
       aero_sysid --input CSV --out DIR [options]      (the same, one record)
       aero_sysid --baseline MODEL.pbtxt --record CSV [--record CSV ...] [--out DIR]

Fits the one plant model (docs/MODEL.md) to records of one rig at once: the declared model
gives the structure and the priors; the search adds parts of the model's library (motor lag,
rotor reaction, thrust inflow, input delay, Stribeck friction, ...) one at a time, each judged
on data its fit has not seen; the final model is kept only when it predicts the records'
held-out parts no worse than the model as given (the mean of both axes over every record);
closed-loop records are also left out in turn and their steps scored.

  --record CSV        columns t,v0,v1 and any of pitch,yaw,pitch_rate,yaw_rate,
                      rotor0_speed,rotor1_speed; a file with t and rotor speeds only is merged
                      into the record with its time base. The first record is the primary one.
                      :hold=pitch says that joint was locked (otherwise a missing axis is
                      chosen held or free by the declared model's fit, and said). A recorder
                      log is read through its CSV export: tools/aero export LOG > run.csv
  --input CSV         one --record
  --out DIR           report.json, report.md, fit.png, identified.pbtxt, model.pbtxt (the
                      final model: tools/aero run --plant DIR/model.pbtxt flies it),
                      design_model.pbtxt (its linear design model)
  --model M           the declared model: nonlinear (Eq. 18-19, default) | linear (Eq. 156,
                      quanser.pbtxt) | FILE.pbtxt (any plant model, an identified one too)
  --search S          auto (default: free-run for a nonlinear model, equation-error for a
                      linear one) | free-run | equation-error
  --parts A,B,...     try only these parts ("motor_lag v1,stribeck_friction yaw"); the
                      opt-in parts (inertia_coupling yaw, thrust_friction v0/v1) only so
  --est-fraction F    estimation share of each record (default 0.6; moved by excitation)
  --closed-loop-horizon S  a closed-loop record is fitted in runs of S s from the measured
                      state (default 5)
  --max-steps N       at most N parts added (default 6)
  --no-leave-one-out  do not refit without each closed-loop record
  --no-plots          skip fit.png (gnuplot)
  --baseline FILE     instead: what changed against FILE (an identified model.pbtxt) in the
                      new records: the values and parts that moved beyond their uncertainty
  --config-dir DIR    where plant/*.pbtxt live (default: the source tree's deploy/config)

  --generate CSV      instead: write a synthetic closed-loop experiment (cascade P-PI of
                      deploy/config, PRBS dither, 2048/4096-count encoders, disturbance)
  --generate-open-loop CSV  instead: a synthetic open-loop record (voltage steps)
  --truth FILE        their plant (default: plant/linear.pbtxt closed loop; the thesis'
                      nonlinear model with rotor reaction on both motors open loop)
  --duration S        their length (default 120 s); --seed N their random seed (default 1)
  --pitch-range R     closed loop: set-points uniform in ±R rad (default 0.8)
exit: 0 done, 1 failure (bad data, unreadable file), 2 bad usage
)";

[[noreturn]] void usage_error(const std::string& what) {
  std::fprintf(stderr, "aero_sysid: %s\n%s", what.c_str(), kUsage);
  std::exit(2);
}

double number(const std::string& flag, const char* value) {
  char* end = nullptr;
  const double v = std::strtod(value, &end);
  if (end == value || *end != '\0' || !std::isfinite(v))
    usage_error(flag + " needs a number, not '" + value + "'");
  return v;
}

std::string show(double v) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::size_t b = 0;
  while (b <= s.size()) {
    const std::size_t e = s.find(',', b);
    const std::string item = s.substr(b, e == std::string::npos ? std::string::npos : e - b);
    if (!item.empty()) out.push_back(item);
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return out;
}

std::vector<aero::sysid::Record> read_records(const std::vector<std::string>& specs) {
  std::vector<std::string> paths, holds;
  for (const auto& s : specs) {
    const auto colon = s.rfind(":hold=");
    paths.push_back(colon == std::string::npos ? s : s.substr(0, colon));
    holds.push_back(colon == std::string::npos ? "" : s.substr(colon + 6));
    if (!holds.back().empty() && holds.back() != "pitch" && holds.back() != "yaw")
      usage_error("--record " + s + ": hold= must be pitch or yaw");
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
  std::string out, model = "nonlinear", config_dir = AERO_CONFIG_DIR, generate, truth;
  std::string generate_open_loop, baseline;
  aero::sysid::ExperimentConfig exp;
  aero::sysid::SysidOptions opt;
  aero::sysid::ReportOptions rep;
  std::string command_line = "tools/aero sysid";
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) a.command_line += std::string(" ") + argv[i];
  a.exp.duration_s = 120.0;
  a.exp.pitch_range_rad = 0.8;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    if (f == "--help" || f == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (f == "--no-plots") {
      a.rep.plots = false;
      continue;
    }
    if (f == "--no-leave-one-out") {
      a.opt.leave_one_out = false;
      continue;
    }
    static const char* const kValued[] = {
        "--input",    "--out",       "--model",        "--config-dir", "--est-fraction",
        "--max-steps", "--generate", "--truth",        "--duration",   "--seed",
        "--pitch-range", "--record", "--generate-open-loop", "--search", "--parts", "--baseline",
        "--closed-loop-horizon"};
    bool known = false;
    for (const char* k : kValued) known = known || f == k;
    if (!known) usage_error("unknown option " + f);
    if (i + 1 >= argc) usage_error(f + " needs a value");
    const char* v = argv[++i];
    if (f == "--record" || f == "--input") {
      a.records.push_back(v);
    } else if (f == "--generate-open-loop") {
      a.generate_open_loop = v;
    } else if (f == "--out") {
      a.out = v;
    } else if (f == "--model") {
      a.model = v;
    } else if (f == "--generate") {
      a.generate = v;
    } else if (f == "--truth") {
      a.truth = v;
    } else if (f == "--baseline") {
      a.baseline = v;
    } else if (f == "--duration") {
      a.exp.duration_s = number(f, v);
      if (!(a.exp.duration_s >= 10.0 && a.exp.duration_s <= 3600.0))
        usage_error("--duration must be 10 to 3600 s");
    } else if (f == "--seed") {
      a.exp.seed = static_cast<std::uint64_t>(number(f, v));
    } else if (f == "--pitch-range") {
      a.exp.pitch_range_rad = number(f, v);
      if (!(a.exp.pitch_range_rad > 0.0 && a.exp.pitch_range_rad < 1.05))
        usage_error("--pitch-range must be in (0, 1.05) rad (the pitch stops)");
    } else if (f == "--config-dir") {
      a.config_dir = v;
    } else if (f == "--est-fraction") {
      a.opt.est_fraction = number(f, v);
      if (!(a.opt.est_fraction > 0.1 && a.opt.est_fraction < 0.95))
        usage_error("--est-fraction must be in (0.1, 0.95)");
    } else if (f == "--max-steps") {
      const double n = number(f, v);
      if (!(n >= 0.0 && n <= 20.0) || n != std::floor(n)) usage_error("--max-steps must be 0 to 20");
      a.opt.max_steps = static_cast<int>(n);
    } else if (f == "--search") {
      const std::string s = v;
      if (s == "auto") a.opt.search = aero::sysid::SearchStrategy::kAuto;
      else if (s == "free-run") a.opt.search = aero::sysid::SearchStrategy::kFreeRun;
      else if (s == "equation-error") a.opt.search = aero::sysid::SearchStrategy::kEquationError;
      else usage_error("--search must be auto, free-run or equation-error, not '" + s + "'");
    } else if (f == "--closed-loop-horizon") {
      a.opt.closed_loop_horizon_s = number(f, v);
      if (!(a.opt.closed_loop_horizon_s >= 0.5 && a.opt.closed_loop_horizon_s <= 60.0))
        usage_error("--closed-loop-horizon must be 0.5 to 60 s");
    } else if (f == "--parts") {
      a.opt.library = split_list(v);
    }
  }
  return a;
}

int generate(const Args& a) {
  if (!a.generate_open_loop.empty()) {
    aero::PlantParams truth = a.truth.empty()
                                  ? aero::config::load_plant(a.config_dir + "/plant/nonlinear.pbtxt").params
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
  std::fprintf(stderr, "aero_sysid: simulating %.0f s of closed loop on %s...\n",
               a.exp.duration_s, path.c_str());
  return write_record_csv(aero::sysid::closed_loop_record(lp.params, *controller, a.exp),
                          a.generate);
}

}  // namespace

int main(int argc, char** argv) {
  Args a = parse(argc, argv);
  try {
    if (!a.generate.empty() || !a.generate_open_loop.empty()) return generate(a);
    if (a.records.empty()) usage_error("--record (or --input) is required");
    std::vector<aero::sysid::Record> records = read_records(a.records);
    const auto progress = [](const std::string& line) {
      std::fprintf(stderr, "%s\n", line.c_str());
    };
    if (!a.baseline.empty()) {
      const aero::config::LoadedPlant base = aero::config::load_plant(a.baseline);
      aero::sysid::ChangeOptions co;
      co.progress = progress;
      const aero::sysid::ChangeResult c = aero::sysid::what_changed(records, base.params, base.uncertainty, co);
      std::printf("%s", aero::sysid::change_text(c, a.baseline).c_str());
      if (!a.out.empty()) aero::sysid::write_change_report(c, a.baseline, a.out, a.command_line);
      return 0;
    }
    if (a.out.empty()) usage_error("--out is required");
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
