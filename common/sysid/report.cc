#include "aero/sysid/report.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "aero/util/output_file.h"
#include "aero/util/plot.h"

namespace aero::sysid {
namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return v > 0 ? "\"inf\"" : (v < 0 ? "\"-inf\"" : "\"nan\"");
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string str(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\')
      out += '\\', out += c;
    else if (c == '\n')
      out += "\\n";
    else
      out += c;
  }
  return out + "\"";
}

std::string pair(const AxisPair& p) {
  return "{\"pitch\":" + num(p.pitch) + ",\"yaw\":" + num(p.yaw) + "}";
}

constexpr const char* kBoundStyle = "lines lc rgb '#555555' dt 2";

const char* const kSignals[6] = {"v0", "v1", "pitch", "yaw", "pitch_rate", "yaw_rate"};

std::string metrics_json(const Metrics& m) {
  std::string s = "{\"sim_nrmse\":" + pair(m.sim_nrmse) + ",\"pred_nrmse\":" + pair(m.pred_nrmse) +
                  ",\"whiteness_p\":" + pair(m.whiteness_p) + ",\"fit_percent\":" +
                  pair({100.0 * (1.0 - m.sim_nrmse.pitch), 100.0 * (1.0 - m.sim_nrmse.yaw)});
  const char* axes[2] = {"pitch", "yaw"};
  s += ",\"residual_tests\":{";
  for (int a = 0; a < 2; ++a) {
    const Whiteness& w = m.whiteness[a];
    s += std::string(a ? "," : "") + "\"" + axes[a] +
         "\":{\"lags_outside_99\":" + std::to_string(w.lags_outside) +
         ",\"lags\":" + std::to_string(w.autocorrelation.size()) +
         ",\"bound99\":" + num(w.bound99) + ",\"cross_correlation\":{";
    for (int j = 0; j < 6; ++j) {
      s += std::string(j ? "," : "") + "\"" + kSignals[j] +
           "\":{\"max_abs\":" + num(m.xcorr[a][j].max_abs) +
           ",\"lag\":" + std::to_string(m.xcorr[a][j].lag) + "}";
    }
    s += "}}";
  }
  return s + "}}";
}

std::string params_json(const std::vector<ParamEstimate>& ps) {
  std::string s = "[";
  for (std::size_t i = 0; i < ps.size(); ++i) {
    s += std::string(i ? "," : "") + "{\"name\":" + str(ps[i].name) +
         ",\"value\":" + num(ps[i].value) + ",\"ci95\":" + num(ps[i].ci95) +
         ",\"value_equation_error\":" + num(ps[i].value_equation_error) +
         ",\"identifiable\":" + (ps[i].identifiable ? "true" : "false") + "}";
  }
  return s + "]";
}

std::string score_json(const CandidateScore& c, int n_candidates, double alpha) {
  (void)alpha;
  return "{\"effect\":" + str(c.effect) + ",\"axis\":" + str(c.axis) +
         ",\"explained\":" + num(c.explained) + ",\"f\":" + num(c.f) + ",\"p\":" + num(c.p) +
         ",\"delta_bic\":" + num(c.delta_bic) + ",\"validation_change\":" + num(c.val_change) +
         ",\"validation_sim_change\":" + num(c.sim_change) +
         ",\"physical\":" + (c.physical ? "true" : "false") +
         ",\"significant\":" + (c.significant ? "true" : "false") +
         ",\"improves_validation\":" + (c.improves_validation ? "true" : "false") +
         ",\"candidates\":" + std::to_string(n_candidates) + "}";
}

std::vector<std::string> poorly_identified(const std::vector<ParamEstimate>& ps) {
  std::vector<std::string> out;
  for (const auto& p : ps) {
    if (!p.identifiable) out.push_back(p.name);
  }
  return out;
}

}  // namespace

std::string report_json(const SysidResult& r) {
  std::ostringstream s;
  const int n_last = static_cast<int>(r.last_round.size());
  s << "{\"input\":" << str(r.input) << ",\"samples\":" << r.samples
    << ",\"declared_model\":" << str(r.declared) << ",\"period_s\":" << num(r.period_s)
    << ",\"split_time_s\":" << num(r.t_split_s) << ",\"centres\":{\"estimation\":" << r.centres_est
    << ",\"validation\":" << r.centres_val << "}";
  if (r.as_given_sim_nrmse)
    s << ",\"as_given\":{\"sim_nrmse\":" << pair(*r.as_given_sim_nrmse) << "}";
  s << ",\"baseline\":" << metrics_json(r.baseline).substr(0, metrics_json(r.baseline).size() - 1)
    << ",\"params\":" << params_json(r.baseline_params) << "}";
  s << ",\"steps\":[";
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const Step& st = r.steps[i];
    s << (i ? "," : "") << "{\"effect\":" << str(st.effect.name)
      << ",\"axis\":" << str(st.effect.axis) << ",\"params\":{";
    bool first = true;
    for (const auto& [k, v] : st.effect.params) {
      s << (first ? "" : ",") << str(k) << ":" << num(v);
      first = false;
    }
    s << "},\"explained\":" << num(st.score.explained)
      << ",\"significance\":{\"test\":\"F (Bonferroni) and BIC\",\"f\":" << num(st.score.f)
      << ",\"p\":" << num(st.score.p) << ",\"delta_bic\":" << num(st.score.delta_bic)
      << ",\"validation_change\":" << num(st.score.val_change)
      << ",\"validation_sim_change\":" << num(st.score.sim_change) << "}"
      << ",\"sim_nrmse_after\":" << pair(st.after.sim_nrmse)
      << ",\"pred_nrmse_after\":" << pair(st.after.pred_nrmse)
      << ",\"whiteness_p_after\":" << pair(st.after.whiteness_p)
      << ",\"estimates\":" << params_json(st.estimates) << "}";
  }
  s << "],\"final\":" << metrics_json(r.final).substr(0, metrics_json(r.final).size() - 1)
    << ",\"params\":" << params_json(r.final_params) << "}";
  s << ",\"too_little_excitation\":[";
  const auto bad = poorly_identified(r.final_params);
  for (std::size_t i = 0; i < bad.size(); ++i) s << (i ? "," : "") << str(bad[i]);
  s << "],\"last_round\":[";
  for (int i = 0; i < n_last; ++i) s << (i ? "," : "") << score_json(r.last_round[i], n_last, 0);
  s << "],\"unexplained\":" << str(r.unexplained) << ",\"notes\":[";
  for (std::size_t i = 0; i < r.notes.size(); ++i) s << (i ? "," : "") << str(r.notes[i]);
  s << "],\"seconds\":" << num(r.seconds) << "}\n";
  return s.str();
}

std::string plant_pbtxt(const IdentifiedParams& p, const std::string& name,
                        const std::string& description, bool with_effects) {
  std::ostringstream s;
  s.precision(10);
  s << "# Written by aero_sysid. Schema: common/config/aero_config.proto (PlantConfig).\n"
    << "# x = (pitch, yaw, pitch_rate, yaw_rate), u = (V0, V1); effects: docs/SYSID.md.\n"
    << "name: " << str(name) << "\ndescription: " << str(description) << "\nlinear {\n"
    << "  a { rows: 4 cols: 4 source: \"aero_sysid, Eq. 156 structure\"\n      data: [";
  for (int i = 0; i < 16; ++i)
    s << (i ? (i % 4 ? ", " : ",\n             ") : "") << p.a(i / 4, i % 4);
  s << "] }\n  b { rows: 4 cols: 2 source: \"aero_sysid, Eq. 156 structure\"\n      data: [";
  for (int i = 0; i < 8; ++i)
    s << (i ? (i % 2 ? ", " : ",\n             ") : "") << p.b(i / 2, i % 2);
  s << "] }\n}\n";
  if (with_effects) {
    for (const auto& e : p.effects) {
      s << "effects { name: " << str(e.name) << " axis: " << str(e.axis);
      for (const auto& [k, v] : e.params)
        s << " params { key: " << str(k) << " value: " << v << " }";
      s << " }\n";
    }
  }
  return s.str();
}

std::string report_markdown(const SysidResult& r) {
  std::ostringstream s;
  s.precision(4);
  const auto fit = [](double n) { return 100.0 * (1.0 - n); };
  s << "# Identification report\n\nInput: `" << r.input << "`, " << r.samples << " samples at "
    << 1.0 / r.period_s << " Hz; declared model: " << r.declared
    << "; estimation until t = " << r.t_split_s << " s, validation after.\n\n"
    << "| model | sim NRMSE pitch | sim NRMSE yaw | fit% pitch | fit% yaw | pred NRMSE pitch | "
       "pred NRMSE yaw | whiteness p pitch | whiteness p yaw "
       "|\n|---|---|---|---|---|---|---|---|---|\n";
  if (r.as_given_sim_nrmse) {
    s << "| declared, as given | " << r.as_given_sim_nrmse->pitch << " | "
      << r.as_given_sim_nrmse->yaw << " | " << fit(r.as_given_sim_nrmse->pitch) << " | "
      << fit(r.as_given_sim_nrmse->yaw) << " | | | | |\n";
  }
  const auto row = [&](const std::string& name, const Metrics& m) {
    s << "| " << name << " | " << m.sim_nrmse.pitch << " | " << m.sim_nrmse.yaw << " | "
      << fit(m.sim_nrmse.pitch) << " | " << fit(m.sim_nrmse.yaw) << " | " << m.pred_nrmse.pitch
      << " | " << m.pred_nrmse.yaw << " | " << m.whiteness_p.pitch << " | " << m.whiteness_p.yaw
      << " |\n";
  };
  row("declared, refitted (baseline)", r.baseline);
  for (const auto& st : r.steps) row("+ " + st.effect.name + " (" + st.effect.axis + ")", st.after);
  s << "\n## Steps\n\n";
  if (r.steps.empty())
    s << "No candidate effect was significant and improved the held-out error.\n";
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const Step& st = r.steps[i];
    const EffectInfo& info = effect_info(st.effect.name);
    s << i + 1 << ". **" << st.effect.name << "** on " << st.effect.axis << ": " << info.physics
      << " (on the AERO: " << info.on_aero << "). " << info.param << " = "
      << st.effect.params.at(info.param) << " " << info.unit << "; explains "
      << 100.0 * st.score.explained << "% of the residual, F = " << st.score.f
      << ", p = " << st.score.p << ", dBIC = " << st.score.delta_bic
      << "; held-out change: equation error " << 100.0 * st.score.val_change << "%, free-run error "
      << 100.0 * st.score.sim_change << "%.\n";
  }
  s << "\n## Parameters (final; value after output-error refinement, interval of the "
       "equation-error fit)\n\n| parameter | value | equation-error value | ±95% | identifiable "
       "|\n|---|---|---|---|---|\n";
  for (const auto& p : r.final_params) {
    s << "| " << p.name << " | " << p.value << " | " << p.value_equation_error << " | " << p.ci95
      << " | " << (p.identifiable ? "yes" : "**no: too little excitation**") << " |\n";
  }
  s << "\n## What is left\n\n"
    << (r.unexplained.empty() ? "The residuals are white on both axes." : r.unexplained)
    << "\n\nPlots: fit_before_after.png, residual_autocorrelation.png, "
       "residual_vs_regressor_*.png.\n";
  return s.str();
}

void write_report(const SysidResult& r, const std::string& dir, const ReportOptions& o) {
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream f = open_output(dir + "/" + name);
    f << text;
    if (!f) throw std::runtime_error(dir + "/" + name + ": cannot write");
  };
  write("report.json", report_json(r));
  write("report.md", report_markdown(r));
  write("corrected_model.pbtxt",
        plant_pbtxt(r.corrected, "identified", "aero_sysid on " + r.input + ": Eq. 156 + effects",
                    true));
  write(
      "design_model.pbtxt",
      plant_pbtxt(r.baseline_model, "identified_linear",
                  "aero_sysid on " + r.input + ": Eq. 156 structure refitted (for design)", false));
  if (!o.plots) return;
  const std::size_t stride = std::max<std::size_t>(1, r.t_s.size() / 3000);
  const auto thin = [&](const std::vector<double>& v) {
    std::vector<double> out;
    for (std::size_t i = 0; i < v.size(); i += stride) out.push_back(v[i]);
    return out;
  };
  const auto t = thin(r.t_s);
  const auto tb = thin(r.baseline.t_sim_s), tf = thin(r.final.t_sim_s);
  plot_png(dir + "/fit_before_after.png", "Validation part: measured vs free-run simulation",
           {{"pitch",
             "t [s]",
             "rad",
             {{"measured", t, thin(r.pitch_rad)},
              {"baseline", tb, thin(r.baseline.sim_pitch)},
              {"final", tf, thin(r.final.sim_pitch)}}},
            {"yaw",
             "t [s]",
             "rad",
             {{"measured", t, thin(r.yaw_rad)},
              {"baseline", tb, thin(r.baseline.sim_yaw)},
              {"final", tf, thin(r.final.sim_yaw)}}}});
  std::vector<PlotPanel> ac;
  const char* axes[2] = {"pitch", "yaw"};
  for (int a = 0; a < 2; ++a) {
    const auto& wb = r.baseline.whiteness[a];
    const auto& wf = r.final.whiteness[a];
    std::vector<double> lags, lag_end = {0.0, static_cast<double>(wb.autocorrelation.size())};
    for (std::size_t k = 0; k < wb.autocorrelation.size(); ++k) lags.push_back(k + 1.0);
    ac.push_back({std::string(axes[a]) + " residual autocorrelation",
                  "lag [windows]",
                  "r",
                  {{"baseline", lags, wb.autocorrelation, "impulses lw 3"},
                   {"final", lags, wf.autocorrelation, "points pt 7"},
                   // Both bounds one style and one legend entry.
                   {"99% bounds (±)", lag_end, {wf.bound99, wf.bound99}, kBoundStyle},
                   {"", lag_end, {-wf.bound99, -wf.bound99}, kBoundStyle}}});
  }
  plot_png(dir + "/residual_autocorrelation.png", "Whiteness test (99% bounds)", ac);
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const Step& st = r.steps[i];
    plot_png(dir + "/residual_vs_regressor_" + std::to_string(i + 1) + ".png",
             "Step " + std::to_string(i + 1) + ": residual before adding " + st.effect.name + " (" +
                 st.effect.axis + ")",
             {{"estimation part",
               st.regressor_label,
               "acceleration residual [rad/s^2]",
               {{"residual", st.regressor, st.residual_before, "points pt 7 ps 0.4"}}}});
  }
}

}  // namespace aero::sysid
