// aero_sysid: identification with residual analysis (issue 6, docs/SYSID.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "aero/config/controller_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/text_proto.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/greybox_experiment.h"
#include "aero/sysid/greybox_report.h"
#include "aero/sysid/identify.h"
#include "aero/sysid/report.h"
#include "aero/util/csv.h"

namespace {

const char* const kUsage =
    R"(usage: aero_sysid --record CSV[:hold=AXIS] [--record CSV ...] --out DIR [options]
       aero_sysid --input CSV --out DIR [options]   (the equation-error effect search)

Grey-box (docs/SYSID.md, issue 14): fits the thesis' nonlinear model Eq. 18-19 with its
values as priors to several records of one rig at once, tries the effect library (motor
lag, rotor reaction, thrust inflow, input delay; each judged on a validation part of the
estimation data), keeps the result on each axis only where it is no worse on held-out
data than the model as given, and scores it beside hold and constant velocity.

  --record CSV        columns t,v0,v1 and any of pitch,yaw,pitch_rate,yaw_rate,
                      rotor0_speed,rotor1_speed; a file with t and rotor speeds only is
                      merged into the record with its time base. The first record is the
                      primary one (its held-out part is the claim); :hold=pitch says that
                      joint was locked (otherwise a missing axis is chosen held or free by
                      the declared model's fit, and said)
  --est-fraction F    estimation share of the primary record (default 0.6; moved by
                      excitation, see the report)
  --max-steps N       at most N effects added (default 6)
  --generate-open-loop CSV  instead: write a synthetic open-loop record (the grey-box
                      model at its priors with rotor reaction on both motors, 2048/4096-count
                      encoders) of --duration S for tools/aero bench

Effect search (the method of issue 6):

Fits the declared model to measured data, tests its residuals, traces what is left to a
library of candidate effects, adds the significant ones and reports the error before/after.

  --input CSV         columns t,v0,v1,pitch,yaw[,pitch_rate,yaw_rate] (s, V, rad, rad/s;
                      v0 pitch motor, v1 yaw motor, signs of thesis sec. 4). A recorder log
                      is read through its CSV export: tools/aero export LOG > run.csv
  --out DIR           report.json, report.md, *.png, corrected_model.pbtxt (simulate it:
                      sysid::load_identified_plant), design_model.pbtxt (linear A, B for a
                      controller's design_model)
  --model M           linear (Eq. 156, default) | nonlinear (Eq. 18-19) | FILE.pbtxt
  --resample HZ       resample non-uniform data to HZ (otherwise bad timing is an error)
  --est-fraction F    first fraction of the record for estimation (default 0.6)
  --smooth-window S   Savitzky-Golay window [s] for the derivatives (default 0.2)
  --sim-horizon S     restart the free-run simulation every S seconds (default 0: never)
  --alpha A           family-wise significance level (default 0.01, Bonferroni)
  --max-steps N       at most N effects added (default 6)
  --oe-horizon S      output-error refinement over segments of S seconds (default 10)
  --equation-error-only  no output-error refinement (faster; weaker on short records)
  --no-plots          skip the PNGs (gnuplot)
  --config-dir DIR    where plant/*.pbtxt live (default: the source tree's deploy/config)

  --generate CSV      instead: write a synthetic closed-loop experiment (cascade P-PI of
                      deploy/config, PRBS dither, 2048/4096-count encoders, disturbance) to CSV
  --truth FILE        its plant: a PlantConfig (nonlinear, or linear A, B with effects;
                      default plant/linear.pbtxt, Eq. 158)
  --duration S        its length (default 120 s); --seed N its random seed (default 1)
  --pitch-range R     its setpoints are uniform in ±R rad (default 0.8)
exit: 0 done, 1 failure (bad data, unreadable file), 2 bad usage
)";

[[noreturn]] void usage_error(const std::string& what) {
  std::fprintf(stderr, "aero_sysid: %s\n%s", what.c_str(), kUsage);
  std::exit(2);
}

double number(const char* flag, const char* value) {
  char* end = nullptr;
  const double v = std::strtod(value, &end);
  if (end == value || *end != '\0')
    usage_error(std::string(flag) + " needs a number, not '" + value + "'");
  return v;
}

int run_greybox(const std::vector<std::string>& specs, const std::string& out,
                const std::string& config_dir, aero::sysid::GreyOptions opt,
                const std::string& command_line) {
  try {
    std::vector<std::string> paths;
    std::vector<std::string> holds;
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
    const auto declared = aero::config::load_plant(config_dir + "/plant/nonlinear.pbtxt");
    opt.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    opt.fit.progress = opt.progress;
    const aero::sysid::GreyResult r =
        aero::sysid::identify_greybox(records, *declared.nonlinear, opt);
    aero::sysid::write_greybox_report(r, records, out, command_line);
    const auto& p = r.records.front();
    const auto show = [](double v) {
      char b[32];
      if (!std::isfinite(v)) return std::string("n/a");
      std::snprintf(b, sizeof b, "%.3f", v);
      return std::string(b);
    };
    std::printf("%s, held-out free-run NRMSE (pitch / yaw) from %s s:\n", p.name.c_str(),
                show(p.t_split_s).c_str());
    for (const auto& row : p.rows) {
      std::printf("  %-18s %s / %s\n", row.name.c_str(), show(row.free_run.pitch).c_str(),
                  show(row.free_run.yaw).c_str());
    }
    std::printf("effects added:");
    if (r.effects.empty()) std::printf(" none");
    for (const auto& e : r.effects) std::printf(" %s;", e.c_str());
    std::printf("\n%s\n", r.kept_why.c_str());
    for (const auto& u : r.unexplained) std::printf("unexplained: %s\n", u.text.c_str());
    for (const auto& rec : r.records) {
      if (rec.change.detected)
        std::printf("plant change in %s: %s at %.2f s\n", rec.name.c_str(), rec.change.axis.c_str(),
                    rec.change.t_s);
    }
    std::printf("analysis %.2f s; report in %s/report.md, model in %s/model.pbtxt\n", r.seconds,
                out.c_str(), out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aero_sysid: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string input, out, model = "linear", config_dir = AERO_CONFIG_DIR, generate, truth;
  std::string generate_open_loop;
  std::vector<std::string> records;
  aero::sysid::GreyOptions grey;
  std::string command_line = "tools/aero sysid";
  for (int i = 1; i < argc; ++i) command_line += std::string(" ") + argv[i];
  aero::sysid::ExperimentConfig exp;
  exp.duration_s = 120.0;
  exp.pitch_range_rad = 0.8;
  aero::sysid::LoadOptions load;
  aero::sysid::SysidOptions opt;
  aero::sysid::ReportOptions rep;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--equation-error-only") {
      opt.output_error = false;
      continue;
    }
    if (a == "--no-plots") {
      rep.plots = false;
      continue;
    }
    static const char* const kValued[] = {
        "--input",         "--out",         "--model",
        "--config-dir",    "--resample",    "--est-fraction",
        "--smooth-window", "--sim-horizon", "--oe-horizon",
        "--alpha",         "--max-steps",   "--generate",
        "--truth",         "--duration",    "--seed",
        "--pitch-range",   "--record",      "--generate-open-loop"};
    bool known = false;
    for (const char* k : kValued) known = known || a == k;
    if (!known) usage_error("unknown option " + a);
    if (i + 1 >= argc) usage_error(a + " needs a value");
    const char* v = argv[++i];
    if (a == "--record")
      records.push_back(v);
    else if (a == "--generate-open-loop")
      generate_open_loop = v;
    else if (a == "--input")
      input = v;
    else if (a == "--out")
      out = v;
    else if (a == "--model")
      model = v;
    else if (a == "--generate")
      generate = v;
    else if (a == "--truth")
      truth = v;
    else if (a == "--duration")
      exp.duration_s = number("--duration", v);
    else if (a == "--seed")
      exp.seed = static_cast<std::uint64_t>(number("--seed", v));
    else if (a == "--pitch-range")
      exp.pitch_range_rad = number("--pitch-range", v);
    else if (a == "--config-dir")
      config_dir = v;
    else if (a == "--resample")
      load.resample_hz = number("--resample", v);
    else if (a == "--est-fraction")
      opt.est_fraction = number("--est-fraction", v);
    else if (a == "--smooth-window")
      opt.smooth_window_s = number("--smooth-window", v);
    else if (a == "--sim-horizon")
      opt.sim_horizon_s = number("--sim-horizon", v);
    else if (a == "--oe-horizon")
      opt.oe_horizon_s = number("--oe-horizon", v);
    else if (a == "--alpha")
      opt.alpha = number("--alpha", v);
    else if (a == "--max-steps")
      opt.max_steps = static_cast<int>(number("--max-steps", v));
    else
      usage_error("unknown option " + a);
  }
  if (!generate_open_loop.empty()) {
    try {
      const auto lp = aero::config::load_plant(config_dir + "/plant/nonlinear.pbtxt");
      aero::sysid::GreyBoxParams truth_p = aero::sysid::thesis_prior(*lp.nonlinear);
      aero::sysid::add_effect(truth_p, {"rotor_reaction", 0});
      aero::sysid::add_effect(truth_p, {"rotor_reaction", 1});
      aero::sysid::OpenLoopConfig c;
      c.duration_s = exp.duration_s;
      c.seed = exp.seed;
      const aero::sysid::Record d = aero::sysid::generate_open_loop(truth_p, c);
      std::vector<std::vector<double>> rows(d.size());
      for (std::size_t i = 0; i < d.size(); ++i)
        rows[i] = {d.t_s[i], d.v0_v[i], d.v1_v[i], d.pitch_rad[i], d.yaw_rad[i]};
      aero::write_csv(generate_open_loop, {"t", "v0", "v1", "pitch", "yaw"}, rows);
      std::printf("wrote %s (%zu samples)\n", generate_open_loop.c_str(), d.size());
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "aero_sysid: %s\n", e.what());
      return 1;
    }
  }
  if (!records.empty()) {
    if (out.empty()) usage_error("--out is required");
    if (!input.empty()) usage_error("--record and --input do not mix");
    grey.est_fraction = opt.est_fraction;
    grey.max_steps = opt.max_steps;
    if (!(grey.est_fraction > 0.1 && grey.est_fraction < 0.95))
      usage_error("--est-fraction must be in (0.1, 0.95)");
    return run_greybox(records, out, config_dir, grey, command_line);
  }
  if (!generate.empty()) {
    try {
      const std::string path = truth.empty() ? config_dir + "/plant/linear.pbtxt" : truth;
      const auto lp = aero::config::load_plant(path);
      auto controller = aero::make_controller(
          aero::load_controller_config(config_dir + "/controllers/cascade.pbtxt"), config_dir);
      std::fprintf(stderr, "aero_sysid: simulating %.0f s of closed loop on %s...\n",
                   exp.duration_s, path.c_str());
      const aero::sysid::IdData d =
          lp.nonlinear ? aero::sysid::generate_experiment(lp.model, *controller, exp)
                       : aero::sysid::generate_experiment(
                             aero::sysid::load_identified_plant(path).params, *controller, exp);
      std::vector<std::vector<double>> rows(d.size());
      for (std::size_t i = 0; i < d.size(); ++i) {
        rows[i] = {d.t_s[i], d.v0_v[i], d.v1_v[i], d.pitch_rad[i], d.yaw_rad[i]};
      }
      aero::write_csv(generate, {"t", "v0", "v1", "pitch", "yaw"}, rows);
      std::printf("wrote %s (%zu samples)\n", generate.c_str(), d.size());
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "aero_sysid: %s\n", e.what());
      return 1;
    }
  }
  if (input.empty() || out.empty()) usage_error("--input and --out are required");
  if (!(opt.est_fraction > 0.1 && opt.est_fraction < 0.95))
    usage_error("--est-fraction must be in (0.1, 0.95)");
  if (load.resample_hz < 0.0) usage_error("--resample must be > 0");
  if (!(opt.smooth_window_s > 0.0)) usage_error("--smooth-window must be > 0");
  const auto dot = input.rfind('.');
  if (dot == std::string::npos || input.substr(dot) != ".csv") {
    std::fprintf(stderr,
                 "aero_sysid: %s is not a .csv; for a recorder log, export it first: "
                 "tools/aero export LOG > run.csv\n",
                 input.c_str());
    return 1;
  }
  try {
    std::fprintf(stderr, "aero_sysid: reading %s\n", input.c_str());
    const aero::sysid::IdData data = aero::sysid::load_id_csv(input, load);
    const aero::sysid::DeclaredModel declared = aero::sysid::declared_model(model, config_dir);
    std::fprintf(stderr, "aero_sysid: %zu samples at %.1f Hz; identifying (model %s)...\n",
                 data.size(), 1.0 / data.period_s, declared.name.c_str());
    const aero::sysid::SysidResult r = aero::sysid::identify(data, declared, opt);
    aero::sysid::write_report(r, out, rep);
    std::printf("baseline  sim NRMSE pitch %.4f yaw %.4f   pred NRMSE pitch %.4f yaw %.4f\n",
                r.baseline.sim_nrmse.pitch, r.baseline.sim_nrmse.yaw, r.baseline.pred_nrmse.pitch,
                r.baseline.pred_nrmse.yaw);
    for (const auto& st : r.steps) {
      std::printf("+ %-18s %-5s explains %5.1f%%  p %.2g  -> sim NRMSE pitch %.4f yaw %.4f\n",
                  st.effect.name.c_str(), st.effect.axis.c_str(), 100.0 * st.score.explained,
                  st.score.p, st.after.sim_nrmse.pitch, st.after.sim_nrmse.yaw);
    }
    std::printf("final     sim NRMSE pitch %.4f yaw %.4f   pred NRMSE pitch %.4f yaw %.4f\n",
                r.final.sim_nrmse.pitch, r.final.sim_nrmse.yaw, r.final.pred_nrmse.pitch,
                r.final.pred_nrmse.yaw);
    if (!r.unexplained.empty()) std::printf("unexplained: %s\n", r.unexplained.c_str());
    std::printf("analysis %.2f s; report in %s/report.json\n", r.seconds, out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aero_sysid: %s\n", e.what());
    return 1;
  }
  return 0;
}
