#include "table_report.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <ostream>
#include <utility>

#include "aero/config/table.pb.h"
#include "aero/report/json.h"

namespace aero::table {
namespace {

// The thesis' Tables 5 and 6 (nonlinear Test 2 was not run there).
std::map<std::string, std::map<std::string, double>> thesis_values() {
  return {{"cascade", {{"linear_test1", 6}, {"nonlinear_test1", 79}, {"linear_test2", 6}}},
          {"lqr", {{"linear_test1", 74}, {"nonlinear_test1", 78}, {"linear_test2", 167}}},
          {"mpc", {{"linear_test1", 27}, {"nonlinear_test1", 71}, {"linear_test2", 108}}},
          {"mrac", {{"linear_test1", 16}, {"nonlinear_test1", 75}, {"linear_test2", 11}}}};
}

// The table's numbers by row and case; NAN where there is none.
class Lookup {
 public:
  explicit Lookup(const Results& res) : res_(res), thesis_(thesis_values()) {}
  double bound(const std::string& cname) const {
    const auto it = res_.bounds.find(cname);
    return it == res_.bounds.end() ? NAN : it->second.pi;
  }
  double pi(const std::string& ctrl, const std::string& cname) const {
    const Cell* c = cell(ctrl, cname);
    return c ? c->pi : NAN;
  }
  double settled(const std::string& ctrl, const std::string& cname) const {
    const Cell* c = cell(ctrl, cname);
    return c ? c->settled_error_deg : NAN;
  }
  double thesis(const std::string& ctrl, const std::string& cname) const {
    const auto it = thesis_.find(ctrl);
    if (it == thesis_.end()) return NAN;
    const auto jt = it->second.find(cname);
    return jt == it->second.end() ? NAN : double(jt->second);
  }

 private:
  const Cell* cell(const std::string& ctrl, const std::string& cname) const {
    for (const Cell& c : res_.cells) {
      if (c.controller == ctrl && c.plant + "_" + c.test == cname) return &c;
    }
    return nullptr;
  }
  const Results& res_;
  std::map<std::string, std::map<std::string, double>> thesis_;
};

// Ranking and degradation against the thesis, computed from the numbers of the table.
void md_comparison(std::ostream& md, const Lookup& look) {
  auto ranking = [&](const std::string& cname, const std::vector<std::string>& ctrls) {
    std::vector<std::pair<double, std::string>> v;
    for (const auto& c : ctrls) {
      const double p = look.pi(c, cname);
      if (std::isfinite(p)) v.emplace_back(p, c);
    }
    std::sort(v.begin(), v.end());
    std::string s;
    for (const auto& [p, c] : v) s += (s.empty() ? "" : " < ") + c;
    return s;
  };
  const std::vector<std::string> four = {"cascade", "lqr", "mpc", "mrac"};
  md << "## Comparison with the thesis\n\n"
     << "- Ranking, linear Test 1: ours " << ranking("linear_test1", four)
     << "; thesis cascade < mrac < mpc < lqr.\n"
     << "- Ranking, nonlinear Test 1: ours " << ranking("nonlinear_test1", four)
     << "; thesis mpc < mrac < lqr < cascade, all within 11 %.\n- Test 2 / Test 1 on the "
     << "linear model (thesis: cascade 1.0, lqr 2.3, mpc 4.0, mrac 0.7): ours";
  for (const auto& c : four) {
    md << " " << c << " " << fmt(look.pi(c, "linear_test2") / look.pi(c, "linear_test1"), 2);
  }
  md << ".\n- Test 2 / Test 1 on the nonlinear model (not run in the thesis; its AERO rig: "
     << "cascade 1.7, lqr 1.7, mpc 1.4, mrac 2.6): ours";
  for (const auto& c : four) {
    md << " " << c << " " << fmt(look.pi(c, "nonlinear_test2") / look.pi(c, "nonlinear_test1"), 2);
  }
  md << ".\n- MRAC before/after the sec. 9 fix (outer integral), nonlinear Test 2: mrac "
     << fmt(look.pi("mrac", "nonlinear_test2"), 2) << " → mrac_fixed "
     << fmt(look.pi("mrac_fixed", "nonlinear_test2"), 2)
     << "; edited Test 1: " << fmt(look.pi("mrac", "nonlinear_test1_edited"), 2) << " → "
     << fmt(look.pi("mrac_fixed", "nonlinear_test1_edited"), 2)
     << "; settled error, nonlinear Test 2: " << fmt(look.settled("mrac", "nonlinear_test2"), 2)
     << "° → " << fmt(look.settled("mrac_fixed", "nonlinear_test2"), 2) << "°.\n";
}

}  // namespace

std::string fmt(double v, int digits) {
  if (!std::isfinite(v)) return "—";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string bound_text(const CaseBound& b, int digits) {
  if (!std::isfinite(b.pi)) return "n/a";
  return fmt(b.pi, digits) + (b.exact ? "" : "*") + (b.converged ? "" : "†");
}

// DIR/table.md: the thesis' Tables 5-6, the settled error, the comparison with the thesis.
void write_markdown(const Request& q, const Results& res) {
  const std::vector<Cell>& cells = res.cells;
  const std::map<std::string, CaseBound>& bounds = res.bounds;
  const std::vector<Case>& cases = q.cases;
  const Lookup look(res);
  std::ofstream md(q.out_dir + "/table.md");
  const std::string noise_text = q.seed_used ? ", seed " + std::to_string(q.seed_used) +
                                                   " (the same noise stream in every cell)"
                                             : " (no noise)";
  md << "# Controller performance (in-process, sensors: " << q.sensors_name
     << ", estimator: " << q.estimator_name << ")\n\n"
     << "Sensors `" << q.sensors_name << "`" << noise_text << ", estimator `" << q.estimator_name
     << "`: the controllers see the estimate, the index is scored on the true angles. "
     << "Default `--sensors aero --estimator kalman` (the rig's sensors); `--sensors ideal "
     << "--estimator passthrough` gives the noise-free table.\n\n"
     << "Performance index PI = ∫(e_pitch² + e_yaw²) dt [rad² s] (Eq. 159), lower is better. "
     << "In brackets: the thesis' value (Tables 5-6; its command signal is not published as "
     << "numbers, so absolute values differ). Test 2 = actuator damage, controllers not "
     << "re-tuned.\n\n"
     << "Beside each PI: its ratio to the bound of that case, the best a controller without "
     << "preview of set-point changes could reach on the plant itself under ±24 V (`tools/aero "
     << "bound`, docs/CONTROLLERS.md): each segment from where the case's best row stood at "
     << "the change, so no row is below it; n/a when not computed (`--no-bound`). * marks an "
     << "upper estimate: on a nonlinear plant the optimiser finds a local optimum, the true "
     << "one may be lower, and then every ratio beside it would be higher. † marks one whose "
     << "optimiser did not converge (table.json: its relative gap, the decrease it still "
     << "predicted).\n\n";
  struct Table {
    std::string title;
    std::vector<std::string> cols, rows;
  };
  std::vector<Table> tables = {
      {"Test 1 (Table 5)", {"linear_test1", "nonlinear_test1"}, q.controllers},
      {"Test 2, actuator damage (Table 6)", {"linear_test2", "nonlinear_test2"}, q.controllers},
      {"Edited Test 1 (sec. 6.5.4: pitch ±30°, yaw ±90°, together)",
       {"linear_test1_edited", "nonlinear_test1_edited"},
       q.controllers}};
  if (!q.identified.empty()) {
    // The thesis' designs beside the same tunings re-designed on the identified plant.
    std::vector<std::string> rows;
    for (const Cell& c : cells) {
      if (c.plant == "identified" &&
          std::find(rows.begin(), rows.end(), c.controller) == rows.end()) {
        rows.push_back(c.controller);
      }
    }
    tables.push_back({"On the identified plant (" + q.identified +
                          "): the thesis' designs and LQR, MPC re-designed on it",
                      {"identified_test1", "identified_test1_edited"},
                      rows});
  }
  for (const auto& [title, cols, rows] : tables) {
    md << "## " << title << "\n\n| controller |";
    for (const auto& c : cols) md << " " << c << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < cols.size(); ++i) md << "---|";
    md << "\n| **bound** |";
    for (const auto& c : cols) {
      const auto it = bounds.find(c);
      md << " " << (it == bounds.end() ? "n/a" : bound_text(it->second, 2)) << " |";
    }
    md << "\n";
    for (const std::string& ctrl : rows) {
      md << "| " << ctrl << " |";
      for (const auto& c : cols) {
        const double ratio = look.pi(ctrl, c) / look.bound(c);
        md << " " << fmt(look.pi(ctrl, c), 2) << " ("
           << (std::isfinite(ratio) ? fmt(ratio, 3) + "×" : std::string("n/a")) << ")";
        const double t = look.thesis(ctrl, c);
        if (std::isfinite(t)) md << " (" << fmt(t, 0) << ")";
        md << " |";
      }
      md << "\n";
    }
    md << "\n";
  }
  md << "## Settled error (RMS over the last 2 s of every hold, deg) — sec. 9\n\n"
     << "| controller |";
  for (const Case& c : cases) md << " " << c.name() << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < cases.size(); ++i) md << "---|";
  md << "\n";
  for (const std::string& ctrl : q.controllers) {
    md << "| " << ctrl << " |";
    for (const Case& c : cases) md << " " << fmt(look.settled(ctrl, c.name()), 2) << " |";
    md << "\n";
  }
  md << "\n";
  md_comparison(md, look);
  md << "\nSee docs/CONTROLLERS.md for why the numbers differ from the thesis.\n";
}

// DIR/table.json, from its schema (table.proto).
void write_table_json(const Request& q, const Results& res) {
  const auto& bounds = res.bounds;
  const Lookup look(res);
  aero::report::Table js;
  for (const Case& c : q.cases) {
    aero::report::CaseBound& b = (*js.mutable_bounds())[c.name()];
    const auto it = bounds.find(c.name());
    if (it == bounds.end()) continue;
    b.set_performance_index(it->second.pi);
    b.set_converged(it->second.converged);
    b.set_exact(it->second.exact);
    b.set_relative_gap(it->second.relative_gap);
    b.set_anchor(it->second.anchor);
  }
  js.set_sensors(q.sensors_name);
  js.set_sensor_seed(q.seed_used);
  js.set_estimator(q.estimator_name);
  for (const Cell& c : res.cells) {
    aero::report::TableCell* row = js.add_cells();
    row->set_controller(c.controller);
    row->set_plant(c.plant);
    row->set_test(c.test);
    row->set_performance_index(c.pi);
    row->set_ratio_to_bound(c.pi / look.bound(c.plant + "_" + c.test));
    row->set_thesis_performance_index(look.thesis(c.controller, c.plant + "_" + c.test));
    row->set_max_abs_pitch_deg(c.max_pitch_deg);
    row->set_saturated_fraction(c.saturated_fraction);
    row->set_settled_error_deg(c.settled_error_deg);
    row->set_run_seconds(c.seconds);
  }
  aero::report::write_json(q.out_dir + "/table.json", js);
}

}  // namespace aero::table
