#include "aero/sysid/identify.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "aero/sysid/equation_error.h"
#include "aero/sysid/search.h"
#include "aero/sysid/simulate.h"

namespace aero::sysid {
namespace {

void say(const SysidOptions& o, const std::string& s) {
  if (o.progress) o.progress(s);
}

std::string grid_text(const Record& r, int a) {
  if (!r.has_angle(a)) return "not logged";
  const CountGrid g = count_grid(r.angle(a));
  if (g.on_grid)
    return "raw encoder readings (" + std::to_string(g.counts_per_rev) + " counts/rev)";
  std::ostringstream o;
  o.precision(3);
  o << "not on a count grid (" << g.off_grid_share * 100.0
    << "% of samples off the 16384-count grid): filtered, resampled or converted readings";
  return o.str();
}

// The first n samples of a record (its columns that were logged).
Record head(const Record& r, std::size_t n) {
  Record h = r;
  const auto cut = [n](std::vector<double>& v) {
    if (v.size() > n) v.resize(n);
  };
  for (auto* v : {&h.t_s, &h.v0_v, &h.v1_v, &h.pitch_rad, &h.yaw_rad, &h.pitch_rate_rad_s,
                  &h.yaw_rate_rad_s, &h.rotor_rad_s[0], &h.rotor_rad_s[1]})
    cut(*v);
  return h;
}

// Held or free for an axis a record does not log: whichever the declared model fits better.
void choose_held_axes(std::vector<Record>& records, const PlantParams& declared,
                      const FitOptions& quiet) {
  for (Record& r : records) {
    if (r.has_angle(0) == r.has_angle(1) || r.held.pitch || r.held.yaw) continue;
    const bool missing_pitch = !r.has_angle(0);
    const std::vector<FitSet> one = {{&r, r.size(), 0.0}};
    const double free_cost = angle_cost(channel_errors(declared, one, false, quiet));
    (missing_pitch ? r.held.pitch : r.held.yaw) = true;
    const double held_cost = angle_cost(channel_errors(declared, one, false, quiet));
    const bool held = held_cost < free_cost;
    if (!held) (missing_pitch ? r.held.pitch : r.held.yaw) = false;
    std::ostringstream note;
    note << (missing_pitch ? "pitch" : "yaw") << " not logged: simulated "
         << (held ? "held at 0 (a locked joint)" : "free") << ", which the declared model fits "
         << "better (cost " << fmt(std::min(held_cost, free_cost)) << " against "
         << fmt(std::max(held_cost, free_cost)) << ")";
    r.notes.push_back(note.str());
  }
}

// The values of a fit against their physical ranges.
std::vector<ParamReport> param_reports(const FitResult& f, const PlantParams& p) {
  std::vector<ParamReport> out;
  for (std::size_t j = 0; j < f.free.size(); ++j) {
    const FitParam& q = f.free[j];
    ParamReport r{
        q.name,    q.unit,     q.part,   q.source,
        q.prior,   q.prior_sd, q.get(p), f.posterior_sd.empty() ? q.prior_sd : f.posterior_sd[j],
        q.phys_lo, q.phys_hi,  true,     true};
    r.plausible = r.value >= q.phys_lo && r.value <= q.phys_hi;
    r.identified = r.posterior_sd < 0.7 * r.prior_sd;
    out.push_back(r);
  }
  for (int m = 0; m < 2; ++m) {
    if (p.motor[m].delay_s <= 0.0) continue;
    const std::string part = part_label({"input_delay", m});
    out.push_back({part + " delay_s", "s", part, "grid over whole periods", 0.0, kNotComputed,
                   p.motor[m].delay_s, kNotComputed, 0.0, 0.1, true, true});
  }
  return out;
}

// The model's and the trivial predictors' scores over [start, end) of a record.
std::vector<PredictorRow> predictor_rows(
    const Record& r, std::size_t start, std::size_t end,
    const std::vector<std::pair<std::string, const PlantParams*>>& models, const SysidOptions& o) {
  std::vector<PredictorRow> rows;
  const auto add = [&](const std::string& name, Predictor kind, const PlantParams* p) {
    PredictorRow row;
    row.name = name;
    row.free_run = free_run_nrmse(r, start, end, kind, p);
    for (double h : o.horizons_s) {
      row.k_step.push_back(k_step_nrmse(r, start, end, h, o.k_step_every_s, kind, p));
    }
    rows.push_back(row);
  };
  for (const auto& [name, p] : models) add(name, Predictor::kModel, p);
  add("hold", Predictor::kHold, nullptr);
  add("constant_velocity", Predictor::kConstantVelocity, nullptr);
  return rows;
}

WindowRow window_row(const Record& r, const std::string& what, std::size_t b, std::size_t e,
                     bool held_out,
                     const std::vector<std::pair<std::string, const PlantParams*>>& models) {
  WindowRow w;
  w.what = what;
  w.t0_s = r.t_s[b];
  w.t1_s = r.t_s[e - 1];
  w.held_out = held_out;
  for (const auto& [name, p] : models) {
    w.free_run.push_back({name, free_run_nrmse(r, b, e, Predictor::kModel, p)});
  }
  w.free_run.push_back({"hold", free_run_nrmse(r, b, e, Predictor::kHold, nullptr)});
  w.free_run.push_back(
      {"constant_velocity", free_run_nrmse(r, b, e, Predictor::kConstantVelocity, nullptr)});
  return w;
}

// Plain sentences: the final model against extrapolation.
std::vector<std::string> verdicts(const RecordReport& rep, const SysidOptions& o) {
  std::vector<std::string> out;
  const auto row = [&](const std::string& name) -> const PredictorRow* {
    for (const PredictorRow& r : rep.rows) {
      if (r.name == name) return &r;
    }
    return nullptr;
  };
  const PredictorRow *m = row("final"), *hold = row("hold"), *cv = row("constant_velocity");
  if (!m || !hold || !cv) return out;
  for (int a = 0; a < 2; ++a) {
    const char* axis = a == 0 ? "pitch" : "yaw";
    const auto get = [a](const AxisScore& x) { return a == 0 ? x.pitch : x.yaw; };
    if (!std::isfinite(get(m->free_run))) continue;
    for (std::size_t h = 0; h < o.horizons_s.size(); ++h) {
      const double model = get(m->k_step[h]);
      const double trivial = std::min(get(hold->k_step[h]), get(cv->k_step[h]));
      if (std::isfinite(model) && model >= trivial) {
        out.push_back(std::string(axis) + ", " + fmt(o.horizons_s[h]) +
                      " s ahead: the final model (" + fmt(model) +
                      ") is no better than extrapolating (" + fmt(trivial) + ")");
      }
    }
    const double fr = get(m->free_run);
    const double trivial = std::min(get(hold->free_run), get(cv->free_run));
    out.push_back(std::string(axis) + " free run: " + fmt(fr) +
                  (fr < trivial ? " beats" : " is no better than") + " extrapolating (" +
                  fmt(trivial) + ")");
  }
  return out;
}

// The chosen structure at its priors: the declared values, each part the search added turned
// on and set to its prior (a delay as the search found it: it has no prior).
PlantParams prior_start(const PlantParams& declared, const SearchResult& found) {
  PlantParams p = declared;
  const std::vector<Candidate> library = candidates(declared.body);
  for (const std::string& label : found.parts) {
    const Candidate* c = find_candidate(library, label);
    if (!c) continue;
    c->turn_on(p);
    if (c->delay) p.motor[c->motor].delay_s = found.fit.params.motor[c->motor].delay_s;
  }
  for (const FitParam& q : fit_params(p, declared)) {
    if (!q.part.empty()) q.set(p, q.prior);
  }
  return p;
}

// The records split by excitation (the estimation part is fitted, the held-out part judges),
// each with its report's header filled in.
std::vector<FitSet> split_records(std::vector<Record>& records, const SysidOptions& o,
                                  std::vector<RecordReport>& reports) {
  std::vector<FitSet> sets;
  for (std::size_t k = 0; k < records.size(); ++k) {
    Record& r = records[k];
    if (r.size() < 100) throw std::invalid_argument(r.name + ": fewer than 100 samples");
    RecordReport rep;
    rep.name = r.name;
    rep.primary = k == 0;
    rep.feedback = is_feedback(r);
    rep.samples = r.size();
    rep.period_s = r.period_s;
    rep.held = r.held;
    for (int a = 0; a < 2; ++a) rep.grid[a] = grid_text(r, a);
    const Split s = validation_split(r, o.est_fraction);
    rep.t_split_s = r.t_s[s.index];
    rep.split_why = s.why;
    // A feedback run is fitted in runs from the measured state: its voltages hold the rig where
    // it is, which a free run of the whole hold would not follow.
    sets.push_back({&r, s.index, rep.feedback ? o.closed_loop_horizon_s : 0.0});
    reports.push_back(rep);
  }
  return sets;
}

// The declared structure fitted on the selection sets: the search's start.
FitResult fit_declared(const PlantParams& declared, const std::vector<FitSet>& sel,
                       const SysidOptions& o, const FitOptions& quiet) {
  // A linear structure is a regression: its equation-error fit is the least-squares optimum of
  // its values, the start the output-error fit refines (from Quanser's values as given, a free
  // run of a closed-loop record is far off and its fit can stop at a yaw that diverges).
  PlantParams first = declared;
  if (declared.body == BodyKind::kLinear) {
    try {
      first = EquationError(sel).fit(declared, declared, 8);
    } catch (const std::invalid_argument&) {
      // No record logs both angles: the output-error fit alone.
    }
  }
  FitOptions converge = quiet;
  converge.max_step_s = o.selection_step_s;
  converge.posterior = false;
  converge.max_iterations = o.selection_max_iterations;
  return fit_model(first, declared, sel, converge);
}

// The chosen structure on every estimation part, with its posterior. Two starts, the lower
// cost kept: stick and slip make the cost rough, and the search's fit (warm) and the priors
// (cold) end in different valleys.
FitResult fit_chosen(const PlantParams& declared, const SearchResult& found,
                     const std::vector<FitSet>& sets, const std::vector<double>& weights,
                     const SysidOptions& o, const FitOptions& final_fit) {
  FitResult fit = fit_model(found.fit.params, declared, sets, final_fit, weights);
  FitOptions cold_fit = final_fit;
  cold_fit.progress = nullptr;
  const FitResult cold = fit_model(prior_start(declared, found), declared, sets, cold_fit, weights);
  std::ostringstream line;
  line << "sysid: from the search's values cost " << fmt(fit.cost) << ", from the priors "
       << fmt(cold.cost) << ": " << (cold.cost < fit.cost ? "the priors'" : "the search's")
       << " kept";
  say(o, line.str());
  if (cold.cost < fit.cost) fit = cold;
  if (o.fit.posterior) {
    FitOptions at = final_fit;
    at.max_iterations = 0;
    at.posterior = true;
    at.progress = nullptr;
    fit = fit_model(fit.params, declared, sets, at, weights);
  }
  return fit;
}

// Each closed-loop record left out in turn: the chosen structure refitted on the others.
using LeftOut = std::vector<std::pair<std::size_t, PlantParams>>;
LeftOut leave_each_out(const SysidResult& res, const std::vector<Record>& records,
                       const std::vector<FitSet>& sets, const std::vector<ChannelError>& weigh_at,
                       const std::vector<double>& weights, const SysidOptions& o,
                       const FitOptions& quiet_final) {
  LeftOut left_out;
  if (!o.leave_one_out || records.size() < 2) return left_out;
  for (std::size_t k = 0; k < records.size(); ++k) {
    if (!res.records[k].feedback) continue;
    say(o, "sysid: refitting without " + records[k].name);
    std::vector<FitSet> others;
    for (std::size_t j = 0; j < sets.size(); ++j) {
      if (j != k) others.push_back(sets[j]);
    }
    std::vector<double> w;
    for (std::size_t c = 0; c < weigh_at.size(); ++c) {
      if (weigh_at[c].record != &records[k]) w.push_back(weights[c]);
    }
    left_out.push_back({k, fit_model(res.identified, res.declared, others, quiet_final, w).params});
  }
  return left_out;
}

const PlantParams* left_out_model(const LeftOut& left_out, std::size_t k) {
  for (const auto& [j, p] : left_out) {
    if (j == k) return &p;
  }
  return nullptr;
}

// Never worse than the model as given: the mean over the records of both axes' free-run NRMSE
// on data the fit has not seen: an open-loop record's held-out part, a closed-loop record's
// step from the fit without it (its held-out part is the hold, where the rig barely moves).
// The held-out parts are used here, so the final numbers are a check that the model is no
// worse, not an unbiased estimate of how much better it is. Sets res.written and why.
void keep_no_worse(SysidResult& res, const std::vector<Record>& records,
                   const std::vector<FitSet>& sets, const LeftOut& left_out,
                   const SysidOptions& o) {
  double sum_fit = 0.0, sum_given = 0.0;
  int n = 0;
  std::ostringstream why;
  why << "free-run NRMSE on unseen data, mean of both axes:";
  for (std::size_t k = 0; k < records.size(); ++k) {
    const Record& r = records[k];
    std::size_t b = sets[k].est_end, e = r.size();
    const PlantParams* fitted = &res.identified;
    std::string what = "held out";
    if (const PlantParams* p = left_out_model(left_out, k)) {
      const Segment w = step_window(r, o.step_window_s);
      if (w.end > w.begin + 2) b = w.begin, e = w.end, fitted = p, what = "step, left out";
    }
    if (b + 2 >= e) continue;
    const double f = free_run_nrmse(r, b, e, Predictor::kModel, fitted).mean();
    const double g = free_run_nrmse(r, b, e, Predictor::kModel, &res.declared).mean();
    if (!std::isfinite(f) || !std::isfinite(g)) continue;
    sum_fit += f, sum_given += g, ++n;
    why << " " << r.name << " (" << what << ") " << fmt(f) << " (as given " << fmt(g) << ");";
  }
  res.guard_identified = n > 0 ? sum_fit / n : kNotComputed;
  res.guard_as_given = n > 0 ? sum_given / n : kNotComputed;
  why << " over the records: identified " << fmt(res.guard_identified) << ", as given "
      << fmt(res.guard_as_given) << ": ";
  if (n == 0 || res.guard_identified <= res.guard_as_given) {
    res.written = res.identified;
    why << (n == 0 ? "no unseen data to judge by; the identified model is kept"
                   : "the identified model is kept (no worse than the model as given)");
  } else {
    res.written = res.declared;
    res.kept_as_given = true;
    why << "the model as given is kept (the identified one predicts unseen data worse)";
  }
  res.kept_why = why.str();
}

// Every record's scores: free run, k-step, windows, verdicts, plant change and residuals.
void score_records(SysidResult& res, const std::vector<Record>& records,
                   const std::vector<FitSet>& sets, const LeftOut& left_out,
                   const SysidOptions& o) {
  for (std::size_t k = 0; k < records.size(); ++k) {
    const Record& r = records[k];
    RecordReport& rep = res.records[k];
    rep.notes = r.notes;
    std::vector<std::pair<std::string, const PlantParams*>> models = {
        {"identified", &res.identified},
        {"refitted", &res.refitted},
        {"as_given", &res.declared},
        {"final", &res.written}};
    if (const PlantParams* p = left_out_model(left_out, k)) models.push_back({"left_out", p});
    const std::size_t b = sets[k].est_end < r.size() ? sets[k].est_end : 0;
    rep.rows = predictor_rows(r, b, r.size(), models, o);
    if (rep.feedback) {
      const Segment w = step_window(r, o.step_window_s);
      if (w.end > w.begin + 2) {
        rep.windows.push_back(window_row(r, "step", w.begin, w.end, false, models));
      }
      rep.windows.push_back(window_row(r, "whole record", 0, r.size(), false, models));
    } else {
      for (const Segment& seg : transient_segments(r)) {
        rep.windows.push_back(
            window_row(r, "segment", seg.begin, seg.end, seg.begin >= sets[k].est_end, models));
      }
    }
    rep.verdicts = verdicts(rep, o);
    rep.change = detect_plant_change(k_step_residual(r, 1.0, 0.25, res.written), 1.0, 0.25);
    for (Unexplained& u : unexplained(r, res.written, o.unexplained_nrmse)) {
      res.unexplained.push_back(std::move(u));
    }
  }
}

}  // namespace

bool is_feedback(const Record& r) {
  if (!r.has_inputs() || r.size() < 10) return false;
  // An open-loop record's voltages step a handful of times; a controller's move in a good
  // share of its periods once it has begun (a PD law on quantised angles holds between
  // encoder counts: a third of them, measured on the AERO's).
  std::size_t first = 0, changes = 0;
  for (std::size_t i = 1; i < r.size(); ++i) {
    if (std::abs(r.v0_v[i] - r.v0_v[i - 1]) > 1e-3 || std::abs(r.v1_v[i] - r.v1_v[i - 1]) > 1e-3) {
      if (changes++ == 0) first = i;
    }
  }
  return changes > 0 && changes > (r.size() - first) / 20;
}

SysidResult identify(std::vector<Record>& records, const PlantParams& declared,
                     const std::string& declared_name, const SysidOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  if (records.empty()) throw std::invalid_argument("identify: no records");
  if (!(o.est_fraction > 0.1 && o.est_fraction < 0.95)) {
    throw std::invalid_argument("the estimation fraction must be in (0.1, 0.95)");
  }
  SysidResult res;
  res.declared_name = declared_name;
  res.horizons_s = o.horizons_s;
  res.declared = declared;
  FitOptions quiet = o.fit;
  quiet.progress = nullptr;
  choose_held_axes(records, declared, quiet);
  const std::vector<FitSet> sets = split_records(records, o, res.records);

  // Selection sets: every record's estimation part split again, so that a part is judged on
  // data its fit has not seen without looking at any held-out part.
  std::vector<Record> inner;
  inner.reserve(records.size());
  for (std::size_t k = 0; k < records.size(); ++k)
    inner.push_back(head(records[k], sets[k].est_end));
  std::vector<FitSet> sel;
  for (std::size_t k = 0; k < inner.size(); ++k) {
    sel.push_back({&inner[k], validation_split(inner[k], o.est_fraction).index, sets[k].horizon_s});
  }

  // 1. The declared structure, fitted on the selection sets.
  say(o, "sysid: fitting the declared model (" + declared_name + ", its values as priors)");
  const FitResult start = fit_declared(declared, sel, o, quiet);

  // 2. The search over the library.
  SearchStrategy strategy = o.search;
  if (strategy == SearchStrategy::kAuto) {
    strategy = declared.body == BodyKind::kRigid ? SearchStrategy::kFreeRun
                                                 : SearchStrategy::kEquationError;
  }
  res.search = strategy == SearchStrategy::kFreeRun ? "free run" : "equation error";
  const SearchResult found = search_parts(start, declared, sel, o, strategy);
  res.decisions = found.decisions;
  res.parts = found.parts;

  // 3. The chosen structure on every estimation part. One cost for every fit from here on:
  // the channels weighed as the declared structure's residual says, fixed (a fit's own start
  // would otherwise set them, and fits from different starts would minimise different costs).
  say(o, "sysid: fitting the chosen structure on all estimation data");
  const std::vector<ChannelError> weigh_at = channel_errors(start.params, sets, false, quiet);
  const std::vector<double> weights = fit_weights(weigh_at);
  FitOptions final_fit = o.fit;
  final_fit.weights_given = true;
  final_fit.posterior = false;
  const FitResult fit = fit_chosen(declared, found, sets, weights, o, final_fit);
  res.identified = fit.params;
  res.params = param_reports(fit, fit.params);
  // The declared structure on the same data, for the error before the parts were added.
  FitOptions quiet_final = final_fit;
  quiet_final.progress = nullptr;
  res.refitted = res.parts.empty()
                     ? res.identified
                     : fit_model(start.params, declared, sets, quiet_final, weights).params;

  // 4. Closed-loop records left out in turn; 5. never worse than the model as given.
  const LeftOut left_out = leave_each_out(res, records, sets, weigh_at, weights, o, quiet_final);
  keep_no_worse(res, records, sets, left_out, o);

  // 6. Metrics per record.
  say(o, "sysid: scoring (free run, k-step, windows, residuals)");
  score_records(res, records, sets, left_out, o);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return res;
}

}  // namespace aero::sysid
