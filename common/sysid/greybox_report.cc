#include "aero/sysid/greybox_report.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "aero/util/output_file.h"

namespace aero::sysid {
namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

std::string txt(double v, int precision = 3) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream o;
  o.precision(precision);
  o << v;
  return o.str();
}

std::string str(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string axis_json(const AxisScore& a) {
  return "{\"pitch\": " + num(a.pitch) + ", \"yaw\": " + num(a.yaw) + "}";
}

template <class T, class F>
std::string list(const std::vector<T>& v, F f) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + f(v[i]);
  return out + "]";
}

}  // namespace

std::string greybox_json(const GreyResult& r, const std::string& cmd) {
  std::ostringstream o;
  o << "{\n  \"method\": \"grey-box output error with priors (docs/SYSID.md)\",\n";
  o << "  \"command\": " << str(cmd) << ",\n";
  o << "  \"declared\": \"nonlinear (thesis Eq. 18-19, its values as priors)\",\n";
  o << "  \"seconds\": " << num(r.seconds) << ",\n";
  o << "  \"kept\": "
    << str(r.kept_as_given      ? "as_given"
           : r.axis_as_given[0] ? "identified, pitch as given"
           : r.axis_as_given[1] ? "identified, yaw as given"
                                : "identified")
    << ",\n";
  o << "  \"kept_why\": " << str(r.kept_why) << ",\n";
  o << "  \"cost\": {\"estimation_as_given\": " << num(r.est_cost_declared_fit)
    << ", \"estimation\": " << num(r.est_cost) << ", \"held_out_angles\": " << num(r.val_cost)
    << ", \"held_out_angles_as_given\": " << num(r.val_cost_as_given) << "},\n";
  o << "  \"horizons_s\": " << list(r.horizons_s, num) << ",\n";
  o << "  \"effects\": " << list(r.effects, str) << ",\n";
  o << "  \"decisions\": " << list(r.decisions, [](const EffectDecision& d) {
    return "{\"effect\": " + str(d.effect) + ", \"round\": " + std::to_string(d.round) +
           ", \"accepted\": " + (d.accepted ? "true" : "false") +
           ", \"delta_bic\": " + num(d.delta_bic) + ", \"selection_neg2ll\": " + num(d.est_cost) +
           ", \"validation_cost\": " + num(d.val_cost) + ", \"why\": " + str(d.why) + "}";
  }) << ",\n";
  o << "  \"parameters\": " << list(r.params, [](const ParamReport& p) {
    return "{\"name\": " + str(p.name) + ", \"unit\": " + str(p.unit) +
           ", \"effect\": " + str(p.effect.empty() ? "Eq. 18-19" : p.effect) +
           ", \"value\": " + num(p.value) + ", \"posterior_sd\": " + num(p.posterior_sd) +
           ", \"prior\": " + num(p.prior) + ", \"prior_sd\": " + num(p.prior_sd) +
           ", \"physical_range\": [" + num(p.phys_lo) + ", " + num(p.phys_hi) +
           "], \"plausible\": " + (p.plausible ? "true" : "false") +
           ", \"identified_by_data\": " + (p.identified ? "true" : "false") +
           ", \"prior_source\": " + str(p.source) + "}";
  }) << ",\n";
  o << "  \"unexplained\": " << list(r.unexplained, [](const Unexplained& u) {
    return "{\"record\": " + str(u.record) + ", \"axis\": " + str(u.axis) +
           ", \"k_step_0_5s_nrmse\": " + num(u.nrmse) +
           ", \"signal\": " + (u.signal.empty() ? std::string("null") : str(u.signal)) +
           ", \"correlation\": " + num(u.signal.empty() ? NAN : u.correlation) +
           ", \"lag_s\": " + num(u.signal.empty() ? NAN : u.lag_s) + ", \"windows_s\": " +
           list(u.windows_s,
                [](const std::pair<double, double>& w) {
                  return "[" + num(w.first) + ", " + num(w.second) + "]";
                }) +
           ", \"text\": " + str(u.text) + "}";
  }) << ",\n";
  o << "  \"records\": [\n";
  for (std::size_t k = 0; k < r.records.size(); ++k) {
    const RecordReport& rep = r.records[k];
    o << "    {\"name\": " << str(rep.name) << ", \"primary\": " << (rep.primary ? "true" : "false")
      << ", \"samples\": " << rep.samples << ", \"period_s\": " << num(rep.period_s)
      << ", \"t_split_s\": " << num(rep.t_split_s) << ", \"split_why\": " << str(rep.split_why)
      << ",\n     \"angles\": {\"pitch\": " << str(rep.grid[0]) << ", \"yaw\": " << str(rep.grid[1])
      << "}, \"held\": {\"pitch\": " << (rep.held.pitch ? "true" : "false")
      << ", \"yaw\": " << (rep.held.yaw ? "true" : "false")
      << "},\n     \"notes\": " << list(rep.notes, str) << ",\n     \"predictors\": "
      << list(rep.rows,
              [](const PredictorRow& p) {
                return "{\"name\": " + str(p.name) +
                       ", \"free_run_nrmse\": " + axis_json(p.free_run) +
                       ", \"k_step_nrmse\": " + list(p.k_step, axis_json) + "}";
              })
      << ",\n     \"segments\": "
      << list(rep.segments,
              [](const SegmentRow& s) {
                return "{\"t0_s\": " + num(s.t0_s) + ", \"t1_s\": " + num(s.t1_s) +
                       ", \"held_out\": " + (s.held_out ? "true" : "false") +
                       ", \"identified\": " + axis_json(s.free_run[0]) +
                       ", \"as_given\": " + axis_json(s.free_run[1]) +
                       ", \"hold\": " + axis_json(s.free_run[2]) +
                       ", \"constant_velocity\": " + axis_json(s.free_run[3]) +
                       ", \"final\": " + axis_json(s.free_run[4]) + "}";
              })
      << ",\n     \"plant_change\": {\"detected\": " << (rep.change.detected ? "true" : "false")
      << ", \"axis\": " << (rep.change.axis.empty() ? std::string("null") : str(rep.change.axis))
      << ", \"t_s\": " << num(rep.change.detected ? rep.change.t_s : NAN)
      << ", \"statistic\": " << num(rep.change.statistic)
      << "},\n     \"verdicts\": " << list(rep.verdicts, str) << "}"
      << (k + 1 < r.records.size() ? "," : "") << "\n";
  }
  o << "  ]\n}\n";
  return o.str();
}

std::string greybox_markdown(const GreyResult& r, const std::string& cmd) {
  std::ostringstream o;
  o << "# Grey-box identification (docs/SYSID.md)\n\n`" << cmd << "`\n\n";
  o << "Declared: the thesis' nonlinear model, Eq. 18-19, its values as priors. Analysis took "
    << txt(r.seconds) << " s.\n\n**" << r.kept_why << ".**\n\n";
  o << "Effects added: " << (r.effects.empty() ? std::string("none") : "");
  for (std::size_t i = 0; i < r.effects.size(); ++i) o << (i ? ", " : "") << r.effects[i];
  o << ".\n\n";
  for (const RecordReport& rep : r.records) {
    o << "## " << rep.name << (rep.primary ? " (primary: the held-out claim)" : "") << "\n\n";
    o << "- " << rep.samples << " samples at " << txt(rep.period_s)
      << " s; split: " << rep.split_why << "\n";
    o << "- pitch: " << rep.grid[0] << "; yaw: " << rep.grid[1] << "\n";
    for (const auto& n : rep.notes) o << "- " << n << "\n";
    o << "\n"
      << (rep.primary ? "Held-out part" : "Whole record (fitted on: not a held-out claim)")
      << ", NRMSE pitch / yaw (free run: ‖y − ŷ‖/‖y − ȳ‖; k-step: against the motion over the "
         "horizon, so hold ≈ 1):\n\n| predictor | free run |";
    for (double h : r.horizons_s) o << " " << txt(h) << " s ahead |";
    o << "\n|---|---|";
    for (std::size_t i = 0; i < r.horizons_s.size(); ++i) o << "---|";
    o << "\n";
    for (const PredictorRow& p : rep.rows) {
      o << "| " << p.name << " | " << txt(p.free_run.pitch) << " / " << txt(p.free_run.yaw) << " |";
      for (const AxisScore& k : p.k_step) o << " " << txt(k.pitch) << " / " << txt(k.yaw) << " |";
      o << "\n";
    }
    o << "\n";
    for (const auto& v : rep.verdicts) o << "- " << v << "\n";
    o << "\nPer transient segment (free run from the measured state at its start), pitch / yaw:\n\n"
         "| segment | held out | identified | as given | hold | constant velocity | final |\n"
         "|---|---|---|---|---|---|---|\n";
    for (const SegmentRow& s : rep.segments) {
      o << "| " << txt(s.t0_s) << "-" << txt(s.t1_s) << " s | " << (s.held_out ? "yes" : "no");
      for (const AxisScore& a : s.free_run) o << " | " << txt(a.pitch) << " / " << txt(a.yaw);
      o << " |\n";
    }
    o << "\nPlant change within the record: "
      << (rep.change.detected
              ? "**detected** on " + rep.change.axis + " at " + txt(rep.change.t_s, 4) +
                    " s (t² = " + txt(rep.change.statistic) + ")"
              : "none detected (largest t² " + txt(rep.change.statistic) + ", threshold 40)")
      << "\n\n";
  }
  o << "## Parameters\n\n| name | value | ± (posterior σ) | prior ± σ | physical range | note |\n"
       "|---|---|---|---|---|---|\n";
  for (const ParamReport& p : r.params) {
    o << "| " << p.name << " [" << p.unit << "] | " << txt(p.value, 4) << " | "
      << txt(p.posterior_sd, 2) << " | " << txt(p.prior, 4) << " ± " << txt(p.prior_sd, 2) << " | "
      << txt(p.phys_lo, 3) << "-" << txt(p.phys_hi, 3) << " | "
      << (p.plausible ? "" : "**implausible** ")
      << (p.identified                         ? ""
          : p.source.rfind("as given", 0) == 0 ? p.source
                                               : "held by the prior")
      << " |\n";
  }
  o << "\n## Effects tried (fitted on the selection part, judged on its validation part)\n\n"
       "| round | effect | ΔBIC | validation cost | decision "
       "|\n|---|---|---|---|---|\n";
  for (const EffectDecision& d : r.decisions) {
    o << "| " << d.round << " | " << d.effect << " | " << txt(d.delta_bic) << " | "
      << txt(d.val_cost) << " | " << d.why << " |\n";
  }
  o << "\n## Unexplained\n\n";
  if (r.unexplained.empty()) o << "Nothing beyond the threshold.\n";
  for (const Unexplained& u : r.unexplained) o << "- " << u.text << "\n";
  return o.str();
}

void write_greybox_report(const GreyResult& r, const std::vector<Record>& records,
                          const std::string& dir, const std::string& cmd) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const std::string names[3] = {"report.json", "report.md", "model.pbtxt"};
  // Every output refused before any is written: a refusal leaves nothing half-replaced.
  for (const auto& n : names) refuse_if_input((fs::path(dir) / n).string());
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream f = open_output((fs::path(dir) / name).string());
    f << text;
    if (!f) throw std::runtime_error("cannot write " + (fs::path(dir) / name).string());
  };
  write("report.json", greybox_json(r, cmd));
  write("report.md", greybox_markdown(r, cmd));
  write("model.pbtxt",
        greybox_pbtxt(r.written, records.front().period_s, "identified",
                      r.kept_as_given ? "declared model as given (identification did not beat it)"
                      : r.axis_as_given[0] || r.axis_as_given[1]
                          ? "grey-box identified from " + records.front().name +
                                ", one axis as given (see report.md)"
                          : "grey-box identified from " + records.front().name));
}

}  // namespace aero::sysid
