#include "aero/sysid/search.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "aero/sysid/equation_error.h"

namespace aero::sysid {
namespace {

void say(const SysidOptions& o, const std::string& s) {
  if (o.progress) o.progress(s);
}

double total(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
}

int free_count(const PlantParams& p, const PlantParams& declared) {
  return static_cast<int>(fit_params(p, declared).size());
}

// Shared by both screens: the selection sets, their options and the current fit.
struct Search {
  const PlantParams& declared;
  const std::vector<FitSet>& sel;
  const SysidOptions& o;
  FitOptions coarse, cand, converge;
  std::vector<double> neff;
  double n_total = 0.0;
  double floor = 0.0;  // the validation cost no model can go below (encoder quantisation)
  int max_delay = 1;
  double period_s = 0.002;

  // The same records split the other way round (the estimation share of the validation's):
  // a part that predicts its validation part by chance, fitting a disturbance's phase, does
  // not predict this one's as well.
  std::vector<FitSet> sel2;
  double floor2 = 0.0;

  Search(const PlantParams& d, const std::vector<FitSet>& s, const SysidOptions& opt)
      : declared(d), sel(s), o(opt) {
    for (const FitSet& f : sel) {
      sel2.push_back({f.record, validation_split(*f.record, 1.0 - o.est_fraction).index, f.horizon_s});
    }
    floor2 = quantisation_floor(sel2);
    coarse = o.fit;
    coarse.progress = nullptr;
    coarse.max_step_s = o.selection_step_s;
    cand = coarse;
    cand.posterior = false;
    converge = cand;
    converge.max_iterations = o.selection_max_iterations;
    period_s = sel.front().record->period_s;
    floor = quantisation_floor(sel);
    max_delay = std::max(1, static_cast<int>(std::lround(o.max_delay_s / period_s)));
  }
  double ll(const PlantParams& p) const { return neg2ll(channel_errors(p, sel, false, coarse), neff); }
  double val(const PlantParams& p) const { return angle_cost(channel_errors(p, sel, true, coarse)); }
  double val2(const PlantParams& p) const {
    return angle_cost(channel_errors(p, sel2, true, coarse));
  }
  FitResult fit2(const PlantParams& start) const {
    return fit_model(start, declared, sel2, converge);
  }
  FitResult fit(const PlantParams& start, const FitOptions& fo) const {
    return fit_model(start, declared, sel, fo, neff);
  }

  // The whole-period delay of one motor that fits the estimation parts best (the other values
  // as they are).
  int best_delay(PlantParams p, int motor) const {
    int best = 0;
    double best_cost = INFINITY;
    for (int d = 0; d <= max_delay; ++d) {
      p.motor[motor].delay_s = d * period_s;
      const double c = ll(p);
      if (c < best_cost) best_cost = c, best = d;
    }
    return best;
  }

  // The delay by its profile: on a 10 ms grid the other values are refitted (one iteration) at
  // each delay, so that a fit which has absorbed part of the delay into them does not hold the
  // search at a smaller one; the cost is compared at each point's fit. Then the whole-period
  // search around the best point.
  PlantParams profiled_delay(const PlantParams& p, int motor) const {
    const int step = std::max(1, static_cast<int>(std::lround(0.01 / period_s)));
    FitOptions one = cand;
    one.max_iterations = 1;
    int best = 0;
    double best_ll = ll(p);
    PlantParams best_p = p;
    for (int d = step; d <= max_delay; d += step) {
      PlantParams q = p;
      q.motor[motor].delay_s = d * period_s;
      const FitResult f = fit(q, one);
      const double c = ll(f.params);
      if (c < best_ll) best_ll = c, best = d, best_p = f.params;
    }
    best_p.motor[motor].delay_s = best == 0 ? 0.0 : best_delay(best_p, motor) * period_s;
    return best_p;
  }

  // A candidate's fit; a delay is searched again over the grid with the refitted values (the
  // fit may have absorbed part of it) and refitted, until it stays.
  // First the new values alone (the others held where the current fit has them), then all:
  // a part that starts where it does nothing can then only gain, and the values it competes
  // with move once it has found its own.
  FitResult fit_candidate(const PlantParams& current, const PlantParams& start, const Candidate& c,
                          const FitOptions& fo) const {
    FitOptions alone = fo;
    alone.max_iterations = 3;
    for (const FitParam& q : fit_params(current, declared)) alone.fixed.push_back(q.name);
    FitResult f = fit(fit(start, alone).params, fo);
    for (int pass = 0; pass < 3 && c.delay; ++pass) {
      PlantParams again = f.params;
      again.motor[c.motor].delay_s = best_delay(again, c.motor) * period_s;
      if (again.motor[c.motor].delay_s == f.params.motor[c.motor].delay_s) break;
      f = fit(again, fo);
    }
    return f;
  }

  // How far the part's main value is from where the part does nothing, in its posterior σ: a
  // part whose value the data cannot tell from doing nothing is not one the rig has.
  double effect_sigmas(const FitResult& f, const Candidate& c) const {
    FitOptions at = cand;
    at.max_iterations = 0;
    at.posterior = true;
    const FitResult post = fit_model(f.params, declared, sel, at, neff);
    for (std::size_t i = 0; i < post.free.size(); ++i) {
      const FitParam& q = post.free[i];
      if (q.part != c.label) continue;
      const double v = q.get(post.params);
      double neutral = 0.0;
      if (c.label.rfind("stribeck_friction", 0) == 0) {
        neutral = post.params.friction[c.label.find("yaw") != std::string::npos ? 1 : 0].coulomb;
      } else if (c.label.rfind("thrust_asymmetry", 0) == 0) {
        neutral = post.params.body == BodyKind::kRigid
                      ? post.params.motor[c.motor].thrust_gain_positive
                      : 1.0;
      }
      const double sd = post.posterior_sd[i];
      return sd > 0.0 ? std::abs(v - neutral) / sd : INFINITY;
    }
    return INFINITY;  // a delay: its profile decided
  }

  std::vector<std::string> implausible(const FitResult& f, const Candidate& c) const {
    std::vector<std::string> out;
    for (const FitParam& q : f.free) {
      if (q.part != c.label) continue;
      const double v = q.get(f.params);
      if (v < q.phys_lo || v > q.phys_hi) {
        out.push_back(q.name + " = " + fmt(v) + " outside [" + fmt(q.phys_lo) + ", " +
                      fmt(q.phys_hi) + "]");
      }
    }
    return out;
  }
};

// One candidate judged at its fit: BIC on the estimation part, the validation cost, physical
// values. Returns the decision; `admitted` when all three hold.
PartDecision judge(const Search& s, const Candidate& c, const FitResult& f, int round, int added,
                   double cur_ll, double cur_val, bool converged, bool* admitted, double* val_out) {
  const double ll = s.ll(f.params);
  const double dbic = ll - cur_ll + added * std::log(std::max(2.0, s.n_total));
  const double val = s.val(f.params);
  PartDecision d{c.label, round, ll, val, dbic, false, ""};
  const std::vector<std::string> bad = s.implausible(f, c);
  const std::string at = converged ? "" : " at screening";
  *admitted = false;
  if (dbic >= 0.0) {
    d.why = "BIC does not fall" + at + " (" + fmt(dbic) + "; validation " + fmt(cur_val) + " → " +
            fmt(val) + ")";
  } else if (!(val < (1.0 - s.o.min_validation_gain) * cur_val)) {
    d.why = "validation cost does not fall by " + fmt(s.o.min_validation_gain * 100.0) + "% (" +
            fmt(cur_val) + " → " + fmt(val) + "; ΔBIC " + fmt(dbic) + ")";
  } else if (!(cur_val - val > 3.0 * s.floor)) {
    // What is left is the encoders' own resolution: no part explains a count's rounding, and a
    // part that gains there fits the integration of stick and slip, not the rig.
    d.why = "validation cost falls by less than 3 × the encoders' quantisation (" + fmt(cur_val) +
            " → " + fmt(val) + ", quantisation " + fmt(s.floor) + ")";
  } else if (!bad.empty()) {
    d.why = "implausible: " + bad.front();
  } else {
    d.why = "candidate (ΔBIC " + fmt(dbic) + ", validation " + fmt(cur_val) + " → " + fmt(val) + ")";
    *admitted = true;
  }
  if (c.delay) d.why += "; delay " + fmt(f.params.motor[c.motor].delay_s * 1e3) + " ms";
  *val_out = val;
  return d;
}

}  // namespace

SearchResult search_parts(const FitResult& declared_fit, const PlantParams& declared,
                          const std::vector<FitSet>& selection, const SysidOptions& o,
                          SearchStrategy strategy) {
  Search s(declared, selection, o);
  SearchResult out;
  out.fit = declared_fit;
  // n_c of the declared fit's residual for every comparison: the same for every model compared
  // (a better fit whitens its residual; counting that as more data would punish it).
  s.neff = n_eff_of(channel_errors(out.fit.params, selection, false, s.coarse));
  s.n_total = total(s.neff);
  double cur_ll = s.ll(out.fit.params), cur_val = s.val(out.fit.params);
  std::vector<Candidate> library;
  for (const Candidate& c : candidates(declared.body)) {
    const bool named = std::find(o.library.begin(), o.library.end(), c.label) != o.library.end();
    if (o.library.empty() ? !c.opt_in : named) library.push_back(c);
  }
  std::unique_ptr<EquationError> ee;
  if (strategy == SearchStrategy::kEquationError) ee = std::make_unique<EquationError>(selection);

  for (int round = 1; round <= o.max_steps; ++round) {
    int best_i = -1;
    FitResult best_fit;
    double best_val = INFINITY;
    // The candidates of this round in the order they are fitted by free runs: all of them, or
    // (equation error) the significant ones by the residual they explain.
    std::vector<std::size_t> order;
    std::vector<PlantParams> starts(library.size());
    double cur_val2 = -1.0;  // the current structure on the other split, when first needed
    for (std::size_t i = 0; i < library.size(); ++i) {
      const Candidate& c = library[i];
      if (c.is_on(out.fit.params)) continue;
      if (c.label.rfind("motor_lag", 0) == 0 && out.fit.params.motor[c.motor].reaction) continue;
      starts[i] = out.fit.params;
      c.turn_on(starts[i]);
      order.push_back(i);
    }
    if (ee) {
      const std::vector<EeScore> scores = ee->screen(out.fit.params, declared, library, order,
                                                     s.max_delay, static_cast<int>(order.size()));
      order.clear();
      for (const EeScore& sc : scores) {
        if (sc.significant) {
          order.push_back(sc.candidate);
          starts[sc.candidate] = sc.params;
        } else {
          out.decisions.push_back({library[sc.candidate].label, round, 0.0, 0.0, sc.delta_bic,
                                   false, "equation error: " + sc.why});
        }
      }
    }
    for (std::size_t i : order) {
      const Candidate& c = library[i];
      say(o, "sysid: round " + std::to_string(round) + ": trying " + c.label);
      PlantParams start = starts[i];
      int added = free_count(start, declared) - free_count(out.fit.params, declared);
      if (c.delay) {
        added = 1;
        if (!ee) start = s.profiled_delay(start, c.motor);
        if (start.motor[c.motor].delay_s == 0.0) {
          out.decisions.push_back({c.label, round, cur_ll, cur_val, 0.0, false, "the best delay is 0"});
          continue;
        }
      }
      // Screening: warm-started from the current fit, two iterations (the values the new part
      // competes with have to move too: with them held, a delay or a reaction is not found).
      // Promising on either count (BIC falls, or the validation cost by the margin): fitted on
      // to the optimum, where both are judged. A short fit can be far from it either way.
      FitOptions short_fit = s.cand;
      short_fit.max_iterations = 2;
      FitResult f = s.fit_candidate(out.fit.params, start, c, short_fit);
      const double dbic0 = s.ll(f.params) - cur_ll + added * std::log(std::max(2.0, s.n_total));
      const double val0 = s.val(f.params);
      bool converged = false;
      if (dbic0 < 0.0 || val0 < (1.0 - o.min_validation_gain) * cur_val) {
        f = s.fit(f.params, s.converge);
        converged = true;
      }
      bool admitted = false;
      double val = INFINITY;
      PartDecision d = judge(s, c, f, round, added, cur_ll, cur_val, converged, &admitted, &val);
      if (admitted) {
        const double sigmas = s.effect_sigmas(f, c);
        if (!(sigmas > 2.0)) {
          admitted = false;
          d.why = "its value is " + fmt(sigmas) +
                  " σ from where it does nothing (2 needed): " + d.why;
        }
      }
      if (admitted) {
        if (cur_val2 < 0.0) cur_val2 = s.val2(s.fit2(out.fit.params).params);
        const double val2 = s.val2(s.fit2(f.params).params);
        if (!(val2 < (1.0 - o.min_validation_gain) * cur_val2 && cur_val2 - val2 > 3.0 * s.floor2)) {
          admitted = false;
          d.why = "does not predict the other split's validation part (" + fmt(cur_val2) + " → " +
                  fmt(val2) + "): " + d.why;
        }
      }
      // Of those admitted, the one that predicts the validation part best (it has not seen it;
      // all are compared at their optimum). The equation-error screen takes the first admitted
      // in its order, as the effect search always has.
      if (admitted && val < best_val) best_i = static_cast<int>(i), best_fit = f, best_val = val;
      out.decisions.push_back(d);
      if (admitted && ee) break;
    }
    if (best_i < 0) break;
    const Candidate& c = library[static_cast<std::size_t>(best_i)];
    say(o, "sysid: adding " + c.label);
    for (auto& d : out.decisions) {
      if (d.round == round && d.part == c.label) d.accepted = true, d.why = "added: " + d.why;
    }
    out.parts.push_back(c.label);
    out.fit = best_fit;
    cur_ll = s.ll(out.fit.params);
    cur_val = s.val(out.fit.params);
  }
  return out;
}

}  // namespace aero::sysid
