#include "aero/sysid/report.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "aero/config/plant_loader.h"
#include "aero/model/linearise.h"
#include "aero/sysid/simulate.h"
#include "aero/util/output_file.h"
#include "aero/util/plot.h"

namespace aero::sysid {
namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

std::string str(const std::string& s) {
  std::ostringstream out;
  out << '"';
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out << '\\' << c;
    } else if (c == '\n') {
      out << "\\n";
    } else if (c < 0x20) {
      out << "\\u00" << "0123456789abcdef"[c >> 4] << "0123456789abcdef"[c & 15];
    } else {
      out << c;
    }
  }
  out << '"';
  return out.str();
}

std::string boolean(bool b) { return b ? "true" : "false"; }

std::string axis_json(const AxisScore& a) {
  return "{\"pitch\": " + num(a.pitch) + ", \"yaw\": " + num(a.yaw) + "}";
}

template <class T, class F>
std::string list(const std::vector<T>& v, F f) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + f(v[i]);
  return out + "]";
}

std::string pair(const AxisScore& a) { return fmt(a.pitch) + " / " + fmt(a.yaw); }

std::string record_json(const RecordReport& rep) {
  std::ostringstream o;
  o << "{\"name\": " << str(rep.name) << ", \"primary\": " << boolean(rep.primary)
    << ", \"feedback\": " << boolean(rep.feedback) << ", \"samples\": " << rep.samples
    << ", \"period_s\": " << num(rep.period_s) << ", \"t_split_s\": " << num(rep.t_split_s)
    << ", \"split_why\": " << str(rep.split_why) << ",\n     \"angles\": {\"pitch\": "
    << str(rep.grid[0]) << ", \"yaw\": " << str(rep.grid[1])
    << "}, \"held\": {\"pitch\": " << boolean(rep.held.pitch)
    << ", \"yaw\": " << boolean(rep.held.yaw) << "},\n     \"notes\": " << list(rep.notes, str)
    << ",\n     \"held_out\": "
    << list(rep.rows,
            [](const PredictorRow& p) {
              return "{\"name\": " + str(p.name) + ", \"free_run_nrmse\": " +
                     axis_json(p.free_run) + ", \"k_step_nrmse\": " + list(p.k_step, axis_json) +
                     "}";
            })
    << ",\n     \"windows\": "
    << list(rep.windows,
            [](const WindowRow& w) {
              return "{\"what\": " + str(w.what) + ", \"t0_s\": " + num(w.t0_s) +
                     ", \"t1_s\": " + num(w.t1_s) + ", \"held_out\": " + boolean(w.held_out) +
                     ", \"free_run_nrmse\": {" +
                     [&] {
                       std::string s;
                       for (std::size_t i = 0; i < w.free_run.size(); ++i) {
                         s += (i ? ", " : "") + str(w.free_run[i].first) + ": " +
                              axis_json(w.free_run[i].second);
                       }
                       return s;
                     }() +
                     "}}";
            })
    << ",\n     \"plant_change\": {\"detected\": " << boolean(rep.change.detected)
    << ", \"axis\": " << (rep.change.axis.empty() ? std::string("null") : str(rep.change.axis))
    << ", \"t_s\": " << num(rep.change.detected ? rep.change.t_s : NAN)
    << ", \"statistic\": " << num(rep.change.statistic)
    << "},\n     \"verdicts\": " << list(rep.verdicts, str) << "}";
  return o.str();
}

}  // namespace

std::string report_json(const SysidResult& r, const std::string& cmd) {
  std::ostringstream o;
  o << "{\n  \"method\": \"output error with priors over the one model (docs/SYSID.md)\",\n";
  o << "  \"command\": " << str(cmd) << ",\n";
  o << "  \"declared\": " << str(r.declared_name) << ",\n";
  o << "  \"search\": " << str(r.search) << ",\n";
  o << "  \"seconds\": " << num(r.seconds) << ",\n";
  o << "  \"final\": " << str(r.kept_as_given ? "as_given" : "identified") << ",\n";
  o << "  \"final_why\": " << str(r.kept_why) << ",\n";
  o << "  \"guard\": {\"identified\": " << num(r.guard_identified)
    << ", \"as_given\": " << num(r.guard_as_given) << "},\n";
  o << "  \"horizons_s\": " << list(r.horizons_s, num) << ",\n";
  o << "  \"parts_added\": " << list(r.parts, str) << ",\n";
  o << "  \"decisions\": " << list(r.decisions, [](const PartDecision& d) {
    return "{\"part\": " + str(d.part) + ", \"round\": " + std::to_string(d.round) +
           ", \"accepted\": " + boolean(d.accepted) + ", \"delta_bic\": " + num(d.delta_bic) +
           ", \"selection_neg2ll\": " + num(d.est_cost) +
           ", \"validation_cost\": " + num(d.val_cost) + ", \"why\": " + str(d.why) + "}";
  }) << ",\n";
  o << "  \"parameters\": " << list(r.params, [](const ParamReport& p) {
    return "{\"name\": " + str(p.name) + ", \"unit\": " + str(p.unit) +
           ", \"part\": " + str(p.part.empty() ? "body" : p.part) + ", \"value\": " + num(p.value) +
           ", \"posterior_sd\": " + num(p.posterior_sd) + ", \"prior\": " + num(p.prior) +
           ", \"prior_sd\": " + num(p.prior_sd) + ", \"physical_range\": [" + num(p.phys_lo) +
           ", " + num(p.phys_hi) + "], \"plausible\": " + boolean(p.plausible) +
           ", \"identified_by_data\": " + boolean(p.identified) +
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
    o << "    " << record_json(r.records[k]) << (k + 1 < r.records.size() ? "," : "") << "\n";
  }
  o << "  ]\n}\n";
  return o.str();
}

std::string report_markdown(const SysidResult& r, const std::string& cmd) {
  std::ostringstream o;
  o << "# Identification (docs/SYSID.md)\n\n`" << cmd << "`\n\n";
  o << "Declared: " << r.declared_name << ", its values as priors; search: " << r.search
    << ". Analysis took " << fmt(r.seconds) << " s.\n\n**Final model (model.pbtxt): "
    << (r.kept_as_given ? "the model as given" : "the identified one") << ".** " << r.kept_why
    << "\n\nParts added: " << (r.parts.empty() ? std::string("none") : "");
  for (std::size_t i = 0; i < r.parts.size(); ++i) o << (i ? ", " : "") << r.parts[i];
  o << ".\n\n";
  for (const RecordReport& rep : r.records) {
    o << "## " << rep.name << (rep.primary ? " (primary)" : "")
      << (rep.feedback ? " (closed loop)" : "") << "\n\n";
    o << "- " << rep.samples << " samples at " << fmt(rep.period_s)
      << " s; split: " << rep.split_why << "\n";
    o << "- pitch: " << rep.grid[0] << "; yaw: " << rep.grid[1] << "\n";
    for (const auto& n : rep.notes) o << "- " << n << "\n";
    o << "\nHeld-out part (from " << fmt(rep.t_split_s)
      << " s), NRMSE pitch / yaw (free run: ‖y − ŷ‖/‖y − ȳ‖; k-step: against the motion over "
         "the horizon, so hold ≈ 1):\n\n| predictor | free run |";
    for (double h : r.horizons_s) o << " " << fmt(h) << " s ahead |";
    o << "\n|---|---|";
    for (std::size_t i = 0; i < r.horizons_s.size(); ++i) o << "---|";
    o << "\n";
    for (const PredictorRow& p : rep.rows) {
      o << "| " << p.name << " | " << pair(p.free_run) << " |";
      for (const AxisScore& k : p.k_step) o << " " << pair(k) << " |";
      o << "\n";
    }
    o << "\n";
    for (const auto& v : rep.verdicts) o << "- " << v << "\n";
    if (!rep.windows.empty()) {
      o << "\nWindows (free run from the measured state at their start), pitch / yaw:\n\n| window |";
      for (const auto& [name, s] : rep.windows.front().free_run) o << " " << name << " |";
      o << "\n|---|";
      for (std::size_t i = 0; i < rep.windows.front().free_run.size(); ++i) o << "---|";
      o << "\n";
      for (const WindowRow& w : rep.windows) {
        o << "| " << w.what << " " << fmt(w.t0_s) << "-" << fmt(w.t1_s) << " s"
          << (w.held_out ? " (held out)" : "") << " |";
        for (const auto& [name, s] : w.free_run) o << " " << pair(s) << " |";
        o << "\n";
      }
    }
    o << "\nPlant change within the record: "
      << (rep.change.detected ? "**detected** on " + rep.change.axis + " at " +
                                    fmt(rep.change.t_s) + " s (t² = " +
                                    fmt(rep.change.statistic) + ")"
                              : "none detected (largest t² " + fmt(rep.change.statistic) +
                                    ", threshold 40)")
      << "\n\n";
  }
  o << "## Values\n\n| name | value | ± (posterior σ) | prior ± σ | physical range | note |\n"
       "|---|---|---|---|---|---|\n";
  for (const ParamReport& p : r.params) {
    o << "| " << p.name << " [" << p.unit << "] | " << fmt(p.value) << " | "
      << fmt(p.posterior_sd) << " | " << fmt(p.prior) << " ± " << fmt(p.prior_sd) << " | "
      << fmt(p.phys_lo) << "-" << fmt(p.phys_hi) << " | "
      << (p.plausible ? "" : "**implausible** ") << (p.identified ? "" : "held by the prior")
      << " |\n";
  }
  o << "\n## Parts tried (fitted on the selection part, judged on its validation part)\n\n"
       "| round | part | ΔBIC | validation cost | decision |\n|---|---|---|---|---|\n";
  for (const PartDecision& d : r.decisions) {
    o << "| " << d.round << " | " << d.part << " | " << fmt(d.delta_bic) << " | "
      << fmt(d.val_cost) << " | " << d.why << " |\n";
  }
  o << "\n## Unexplained\n\n";
  if (r.unexplained.empty()) o << "Nothing beyond the threshold.\n";
  for (const Unexplained& u : r.unexplained) o << "- " << u.text << "\n";
  return o.str();
}

namespace {

std::string design_text(const PlantParams& p, const std::string& from) {
  const LinearDesign d = linear_design(PlantModel(p));
  PlantParams lin = linear_params(d.a, d.b);
  std::ostringstream desc;
  desc << "linear design model of " << from << " (regression over a box; R² pitch "
       << fmt(d.r2[0]) << ", yaw " << fmt(d.r2[1]) << ")";
  return config::plant_text(lin, "identified_design", desc.str());
}

// Measured angles against the final model's free runs: each record's held-out part, and a
// closed-loop record's step.
void plot_fits(const SysidResult& r, const std::vector<Record>& records, const std::string& path) {
  std::vector<PlotPanel> panels;
  for (std::size_t k = 0; k < records.size(); ++k) {
    const Record& rec = records[k];
    const RecordReport& rep = r.records[k];
    std::size_t b = 0, e = rec.size();
    if (rep.feedback) {
      const Segment w = step_window(rec, 5.0);
      if (w.end > w.begin) b = w.begin, e = w.end;
    } else if (std::isfinite(rep.t_split_s)) {
      b = static_cast<std::size_t>(std::lround((rep.t_split_s - rec.t_s[0]) / rec.period_s));
    }
    const PlantModel fin = record_model(r.written, rec), given = record_model(r.declared, rec);
    const std::vector<ModelState> own_f = own_states(fin, rec, b + 1), own_g = own_states(given, rec, b + 1);
    const Trajectory tf = simulate(fin, rec, b, e, measured_state(rec, b, own_f[b]));
    const Trajectory tg = simulate(given, rec, b, e, measured_state(rec, b, own_g[b]));
    const std::size_t stride = std::max<std::size_t>(1, (e - b) / 1500);
    for (int a = 0; a < 2; ++a) {
      if (!logged(rec, a)) continue;
      PlotSeries meas{"measured", {}, {}}, final{"final", {}, {}}, as_given{"as given", {}, {}};
      for (std::size_t i = b; i < e; i += stride) {
        meas.x.push_back(rec.t_s[i]), meas.y.push_back(rec.angle(a)[i]);
        final.x.push_back(rec.t_s[i]), final.y.push_back((a == 0 ? tf.pitch : tf.yaw)[i - b]);
        as_given.x.push_back(rec.t_s[i]), as_given.y.push_back((a == 0 ? tg.pitch : tg.yaw)[i - b]);
      }
      panels.push_back({rec.name + ": " + (a == 0 ? "pitch" : "yaw") +
                            (rep.feedback ? " (the step)" : " (held out)"),
                        "t [s]", "rad", {meas, final, as_given}});
    }
  }
  if (!panels.empty()) plot_png(path, "Free runs of the final model and the model as given", panels, 1000, 260 * static_cast<int>(panels.size()));
}

}  // namespace

void write_report(const SysidResult& r, const std::vector<Record>& records, const std::string& dir,
                  const std::string& cmd, const ReportOptions& options) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const std::vector<std::string> names = {"report.json", "report.md", "identified.pbtxt",
                                          "model.pbtxt", "design_model.pbtxt", "fit.png"};
  // Every output refused before any is written: a refusal leaves nothing half-replaced.
  for (const auto& n : names) refuse_if_input((fs::path(dir) / n).string());
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream f = open_output((fs::path(dir) / name).string());
    f << text;
    if (!f) throw std::runtime_error("cannot write " + (fs::path(dir) / name).string());
  };
  std::string from;
  for (const Record& rec : records) from += (from.empty() ? "" : ", ") + rec.name;
  const auto source = [](const std::string& why) {
    return [why](const std::string&) { return why; };
  };
  // The posterior σ of every value the data narrowed: what --baseline compares with.
  std::map<std::string, double> sd;
  for (const ParamReport& p : r.params) {
    if (p.identified && std::isfinite(p.posterior_sd)) sd[p.name] = p.posterior_sd;
  }
  write("report.json", report_json(r, cmd));
  write("report.md", report_markdown(r, cmd));
  write("identified.pbtxt", config::plant_text(r.identified, "identified",
                                               "identified by tools/aero sysid from " + from,
                                               source("tools/aero sysid"), sd));
  write("model.pbtxt",
        config::plant_text(r.written, "identified",
                           r.kept_as_given ? "the declared model as given (the identified one "
                                             "predicted the held-out parts worse: report.md)"
                                           : "identified by tools/aero sysid from " + from,
                           source(r.kept_as_given ? "as given" : "tools/aero sysid"),
                           r.kept_as_given ? std::map<std::string, double>{} : sd));
  write("design_model.pbtxt", design_text(r.written, "model.pbtxt"));
  if (options.plots) plot_fits(r, records, (fs::path(dir) / "fit.png").string());
}

}  // namespace aero::sysid
