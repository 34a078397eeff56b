#include "aero/sysid/change.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "aero/config/plant_loader.h"
#include "aero/sysid/search.h"
#include "aero/util/output_file.h"

namespace aero::sysid {

ChangeResult what_changed(std::vector<Record>& records, const PlantParams& baseline,
                          const std::map<std::string, double>& baseline_sd,
                          const ChangeOptions& o) {
  ChangeResult out;
  const auto say = [&](const std::string& s) {
    if (o.progress) o.progress(s);
  };
  // Runs of a few seconds from the measured state: from the baseline's values a free run of a
  // whole record is far from the new data (the yaw integrates every error), and its cost has
  // valleys a fit cannot leave; short runs keep it one valley.
  std::vector<FitSet> whole;
  for (const Record& r : records) whole.push_back({&r, r.size(), o.horizon_s});
  FitOptions fo;
  // 1. The baseline's own structure on the new records: which of its values moved.
  say("sysid: refitting the baseline's model on the new records");
  const FitResult refit = fit_model(baseline, baseline, whole, fo);
  out.refit = refit.params;
  for (std::size_t i = 0; i < refit.free.size(); ++i) {
    const FitParam& q = refit.free[i];
    ValueChange v;
    v.name = q.name, v.unit = q.unit, v.part = q.part;
    v.baseline = q.get(baseline), v.now = q.get(refit.params);
    v.sd_now = refit.posterior_sd[i];
    const auto it = baseline_sd.find(q.name);
    v.sd_baseline = it == baseline_sd.end() ? 0.0 : it->second;
    const double sd = std::sqrt(v.sd_now * v.sd_now + v.sd_baseline * v.sd_baseline);
    v.sigmas = sd > 0.0 ? std::abs(v.now - v.baseline) / sd : 0.0;
    v.moved = v.sigmas > o.k_sigma;
    out.values.push_back(v);
  }
  FitOptions quiet;
  out.cost_baseline = angle_cost(channel_errors(baseline, whole, false, quiet));
  out.cost_refit = angle_cost(channel_errors(refit.params, whole, false, quiet));
  // 2. A part the baseline lacks: the search from the refit, judged on the records' own
  // validation parts.
  std::vector<FitSet> sel;
  for (const Record& r : records) {
    sel.push_back({&r, validation_split(r, 0.6).index, o.horizon_s});
  }
  SysidOptions so;
  so.max_steps = o.max_new_parts;
  so.progress = o.progress;
  FitOptions start_fo;
  start_fo.max_step_s = so.selection_step_s;
  start_fo.posterior = false;
  const FitResult start = fit_model(refit.params, baseline, sel, start_fo);
  const SearchResult found = search_parts(start, baseline, sel, so, SearchStrategy::kFreeRun);
  out.new_parts = found.parts;
  // Moved and mattering: the refit predicts the new records better by the margin, and by more
  // than the encoders' resolution (the posterior σ of a fit to quantised angles is smaller
  // than what two records of one rig differ by).
  std::vector<FitSet> judged = whole;
  for (FitSet& s : judged) s.est_end = 0;  // quantisation_floor counts the parts judged
  const bool matters = out.cost_refit < (1.0 - o.min_gain) * out.cost_baseline &&
                       out.cost_baseline - out.cost_refit > 3.0 * quantisation_floor(judged);
  bool moved = !out.new_parts.empty();
  for (const ValueChange& v : out.values) moved = moved || v.moved;
  out.changed = moved && matters;
  if (!out.changed) {
    for (ValueChange& v : out.values) v.moved = false;
    out.new_parts.clear();
  }
  std::ostringstream s;
  if (!out.changed) {
    s << "nothing changed beyond its uncertainty";
    if (moved && !matters) s << " that matters (the refit predicts the new records no better)";
  } else {
    s << "changed:";
    for (const ValueChange& v : out.values) {
      if (!v.moved) continue;
      s << " " << v.name << " " << fmt(v.baseline) << " → " << fmt(v.now) << " " << v.unit << " ("
        << (v.now >= v.baseline ? "+" : "") << fmt(100.0 * (v.now - v.baseline) / v.baseline)
        << "%, " << fmt(v.sigmas) << " σ);";
    }
    for (const std::string& p : out.new_parts) s << " a new part: " << p << ";";
  }
  out.summary = s.str();
  return out;
}

std::string change_text(const ChangeResult& c, const std::string& baseline_path) {
  std::ostringstream o;
  o << "against " << baseline_path << ": " << c.summary << "\n";
  o << "free-run cost of the new records (NRMSE², both axes): baseline " << fmt(c.cost_baseline)
    << ", refitted " << fmt(c.cost_refit) << "\n";
  o << "  value                                   baseline      now      ±σ now  moved [σ]\n";
  for (const ValueChange& v : c.values) {
    char line[200];
    std::snprintf(line, sizeof line, "  %-38s %10.4g %10.4g %10.2g  %6.1f%s\n", v.name.c_str(),
                  v.baseline, v.now, v.sd_now, v.sigmas, v.moved ? "  MOVED" : "");
    o << line;
  }
  return o.str();
}

void write_change_report(const ChangeResult& c, const std::string& baseline_path,
                         const std::string& dir, const std::string& command_line) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  for (const char* n : {"change.md", "now.pbtxt"}) refuse_if_input((fs::path(dir) / n).string());
  {
    std::ofstream f = open_output((fs::path(dir) / "change.md").string());
    f << "# What changed (docs/SYSID.md)\n\n`" << command_line << "`\n\n```\n"
      << change_text(c, baseline_path) << "```\n";
    if (!f) throw std::runtime_error("cannot write " + (fs::path(dir) / "change.md").string());
  }
  std::ofstream f = open_output((fs::path(dir) / "now.pbtxt").string());
  f << config::plant_text(c.refit, "now", "the baseline " + baseline_path +
                                              " refitted on the new records");
  if (!f) throw std::runtime_error("cannot write " + (fs::path(dir) / "now.pbtxt").string());
}

}  // namespace aero::sysid
