#include "aero/sysid/report.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "aero/config/plant_loader.h"
#include "aero/model/linearise.h"
#include "aero/report/json.h"
#include "aero/sysid/simulate.h"
#include "aero/util/output_file.h"
#include "aero/util/plot.h"

namespace aero::sysid {
namespace {

report::AxisNrmse axis(const AxisScore& a) {
  report::AxisNrmse out;
  out.set_pitch(a.pitch);
  out.set_yaw(a.yaw);
  return out;
}

std::string pair(const AxisScore& a) { return fmt(a.pitch) + " / " + fmt(a.yaw); }

report::RecordReport record_message(const RecordReport& rep) {
  report::RecordReport o;
  o.set_name(rep.name);
  o.set_primary(rep.primary);
  o.set_feedback(rep.feedback);
  o.set_samples(static_cast<std::uint32_t>(rep.samples));
  o.set_period_s(rep.period_s);
  o.set_t_split_s(rep.t_split_s);
  o.set_split_why(rep.split_why);
  o.mutable_angles()->set_pitch(rep.grid[0]);
  o.mutable_angles()->set_yaw(rep.grid[1]);
  o.mutable_held()->set_pitch(rep.held.pitch);
  o.mutable_held()->set_yaw(rep.held.yaw);
  for (const auto& n : rep.notes) o.add_notes(n);
  for (const PredictorRow& p : rep.rows) {
    report::PredictorReport* row = o.add_held_out();
    row->set_name(p.name);
    *row->mutable_free_run_nrmse() = axis(p.free_run);
    for (const AxisScore& k : p.k_step) *row->add_k_step_nrmse() = axis(k);
  }
  for (const WindowRow& w : rep.windows) {
    report::WindowReport* win = o.add_windows();
    win->set_what(w.what);
    win->set_t0_s(w.t0_s);
    win->set_t1_s(w.t1_s);
    win->set_held_out(w.held_out);
    for (const auto& [name, score] : w.free_run)
      (*win->mutable_free_run_nrmse())[name] = axis(score);
  }
  report::PlantChangeReport* change = o.mutable_plant_change();
  change->set_detected(rep.change.detected);
  if (!rep.change.axis.empty()) change->set_axis(rep.change.axis);
  change->set_t_s(rep.change.detected ? rep.change.t_s : kNotComputed);
  change->set_statistic(rep.change.statistic);
  for (const auto& v : rep.verdicts) o.add_verdicts(v);
  return o;
}

}  // namespace

report::SysidReport report_message(const SysidResult& r, const std::string& cmd) {
  report::SysidReport o;
  o.set_method("output error with priors over the one model (docs/SYSID.md)");
  o.set_command(cmd);
  o.set_declared(r.declared_name);
  o.set_search(r.search);
  o.set_seconds(r.seconds);
  o.set_final(r.kept_as_given ? "as_given" : "identified");
  o.set_final_why(r.kept_why);
  o.mutable_guard()->set_identified(r.guard_identified);
  o.mutable_guard()->set_as_given(r.guard_as_given);
  for (double h : r.horizons_s) o.add_horizons_s(h);
  for (const auto& p : r.parts) o.add_parts_added(p);
  for (const PartDecision& d : r.decisions) {
    report::PartDecisionReport* m = o.add_decisions();
    m->set_part(d.part);
    m->set_round(d.round);
    m->set_accepted(d.accepted);
    m->set_delta_bic(d.delta_bic);
    m->set_selection_neg2ll(d.est_cost);
    m->set_validation_cost(d.val_cost);
    m->set_why(d.why);
  }
  for (const ParamReport& p : r.params) {
    report::ParameterReport* m = o.add_parameters();
    m->set_name(p.name);
    m->set_unit(p.unit);
    m->set_part(p.part.empty() ? "body" : p.part);
    m->set_value(p.value);
    m->set_posterior_sd(p.posterior_sd);
    m->set_prior(p.prior);
    m->set_prior_sd(p.prior_sd);
    m->add_physical_range(p.phys_lo);
    m->add_physical_range(p.phys_hi);
    m->set_plausible(p.plausible);
    m->set_identified_by_data(p.identified);
    m->set_prior_source(p.source);
  }
  for (const Unexplained& u : r.unexplained) {
    report::UnexplainedReport* m = o.add_unexplained();
    m->set_record(u.record);
    m->set_axis(u.axis);
    m->set_k_step_0_5s_nrmse(u.nrmse);
    const bool signal = !u.signal.empty();
    if (signal) m->set_signal(u.signal);
    m->set_correlation(signal ? u.correlation : kNotComputed);
    m->set_lag_s(signal ? u.lag_s : kNotComputed);
    for (const auto& [from, to] : u.windows_s) {
      report::TimeWindow* w = m->add_windows_s();
      w->set_from_s(from);
      w->set_to_s(to);
    }
    m->set_text(u.text);
  }
  for (const RecordReport& rep : r.records) *o.add_records() = record_message(rep);
  return o;
}

std::string report_json(const SysidResult& r, const std::string& cmd) {
  return report::to_json(report_message(r, cmd)) + "\n";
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
      o << "\nWindows (free run from the measured state at their start), pitch / yaw:\n\n| window "
           "|";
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
      << (rep.change.detected
              ? "**detected** on " + rep.change.axis + " at " + fmt(rep.change.t_s) +
                    " s (t² = " + fmt(rep.change.statistic) + ")"
              : "none detected (largest t² " + fmt(rep.change.statistic) + ", threshold 40)")
      << "\n\n";
  }
  o << "## Values\n\n| name | value | ± (posterior σ) | prior ± σ | physical range | note |\n"
       "|---|---|---|---|---|---|\n";
  for (const ParamReport& p : r.params) {
    o << "| " << p.name << " [" << p.unit << "] | " << fmt(p.value) << " | " << fmt(p.posterior_sd)
      << " | " << fmt(p.prior) << " ± " << fmt(p.prior_sd) << " | " << fmt(p.phys_lo) << "-"
      << fmt(p.phys_hi) << " | " << (p.plausible ? "" : "**implausible** ")
      << (p.identified ? "" : "held by the prior") << " |\n";
  }
  o << "\n## Parts tried (fitted on the selection part, judged on its validation part)\n\n"
       "| round | part | ΔBIC | validation cost | decision |\n|---|---|---|---|---|\n";
  for (const PartDecision& d : r.decisions) {
    o << "| " << d.round << " | " << d.part << " | " << fmt(d.delta_bic) << " | " << fmt(d.val_cost)
      << " | " << d.why << " |\n";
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
  desc << "linear design model of " << from << " (regression over a box; R² pitch " << fmt(d.r2[0])
       << ", yaw " << fmt(d.r2[1]) << ")";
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
    const std::vector<ModelState> own_f = own_states(fin, rec, b + 1),
                                  own_g = own_states(given, rec, b + 1);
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
                        "t [s]",
                        "rad",
                        {meas, final, as_given}});
    }
  }
  if (!panels.empty())
    plot_png(path, "Free runs of the final model and the model as given", panels, 1000,
             260 * static_cast<int>(panels.size()));
}

}  // namespace

void write_report(const SysidResult& r, const std::vector<Record>& records, const std::string& dir,
                  const std::string& cmd, const ReportOptions& options) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const std::vector<std::string> names = {"report.json", "report.md",          "identified.pbtxt",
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
