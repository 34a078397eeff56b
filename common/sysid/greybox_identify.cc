#include "aero/sysid/greybox_identify.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "aero/sysid/statistics.h"

namespace aero::sysid {
namespace {

bool logged(const Record& r, int a) {
  return r.has_angle(a) && !(a == 0 ? r.held.pitch : r.held.yaw);
}

std::size_t index_of(const Record& r, double t_s) {
  const double i = std::round((t_s - r.t_s[0]) / r.period_s);
  return static_cast<std::size_t>(std::clamp(i, 0.0, static_cast<double>(r.size() - 1)));
}

// Predictions of both angles over [start, end) by one predictor from the measured state.
void predict(const Record& r, std::size_t start, std::size_t end, Predictor kind,
             const GreyBoxModel* model, const std::vector<GreyState>* own,
             std::vector<double> out[2]) {
  const GreyState x0 = measured_state(r, start, own ? (*own)[start] : GreyState::Zero());
  if (kind == Predictor::kModel) {
    const Trajectory t = simulate(*model, r, start, end, x0);
    out[0] = t.pitch, out[1] = t.yaw;
    return;
  }
  for (int a = 0; a < 2; ++a) {
    out[a].resize(end - start);
    const double y0 = x0[a == 0 ? kGPitch : kGYaw], v0 = x0[a == 0 ? kGPitchRate : kGYawRate];
    for (std::size_t i = start; i < end; ++i) {
      const double dt = static_cast<double>(i - start) * r.period_s;
      out[a][i - start] = kind == Predictor::kHold ? y0 : y0 + v0 * dt;
    }
  }
}

double ratio(double num, double den) { return den > 0.0 ? std::sqrt(num / den) : kNotComputed; }

}  // namespace

AxisScore free_run_nrmse(const Record& r, std::size_t start, std::size_t end, Predictor kind,
                         const GreyBoxParams* params) {
  AxisScore s;
  if (end <= start + 2) return s;
  std::unique_ptr<GreyBoxModel> model;
  std::vector<GreyState> own;
  if (params) {
    model = std::make_unique<GreyBoxModel>(*params, r.held);
    own = own_states(*model, r, start + 1);
  }
  std::vector<double> h[2];
  predict(r, start, end, kind, model.get(), params ? &own : nullptr, h);
  double* out[2] = {&s.pitch, &s.yaw};
  for (int a = 0; a < 2; ++a) {
    if (!logged(r, a)) continue;
    const std::vector<double> y(r.angle(a).begin() + start, r.angle(a).begin() + end);
    double mean = 0.0, den = 0.0, num = 0.0;
    for (double v : y) mean += v;
    mean /= static_cast<double>(y.size());
    for (std::size_t i = 0; i < y.size(); ++i) {
      den += (y[i] - mean) * (y[i] - mean);
      num += (y[i] - h[a][i]) * (y[i] - h[a][i]);
    }
    *out[a] = ratio(num, den);
  }
  return s;
}

namespace {

// e(t0) = y(t0+h) − ŷ(t0+h) and Δy for every start; both axes.
struct KStep {
  std::vector<double> t0, e[2], dy[2];
};

KStep k_step(const Record& r, std::size_t start, std::size_t end, double horizon_s, double every_s,
             Predictor kind, const GreyBoxParams* params) {
  KStep k;
  const std::size_t hn = static_cast<std::size_t>(std::lround(horizon_s / r.period_s));
  const std::size_t step =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(every_s / r.period_s)));
  std::unique_ptr<GreyBoxModel> model;
  std::vector<GreyState> own;
  if (params) {
    model = std::make_unique<GreyBoxModel>(*params, r.held);
    own = own_states(*model, r, end);
  }
  for (std::size_t i0 = start; i0 + hn < end; i0 += step) {
    std::vector<double> h[2];
    predict(r, i0, i0 + hn + 1, kind, model.get(), params ? &own : nullptr, h);
    k.t0.push_back(r.t_s[i0]);
    for (int a = 0; a < 2; ++a) {
      if (!logged(r, a)) continue;
      const auto& y = r.angle(a);
      k.e[a].push_back(y[i0 + hn] - h[a][hn]);
      k.dy[a].push_back(y[i0 + hn] - y[i0]);
    }
  }
  return k;
}

}  // namespace

AxisScore k_step_nrmse(const Record& r, std::size_t start, std::size_t end, double horizon_s,
                       double every_s, Predictor kind, const GreyBoxParams* params) {
  AxisScore s;
  const KStep k = k_step(r, start, end, horizon_s, every_s, kind, params);
  double* out[2] = {&s.pitch, &s.yaw};
  for (int a = 0; a < 2; ++a) {
    if (k.e[a].size() < 3) continue;
    double mean = 0.0, den = 0.0, num = 0.0;
    for (double v : k.dy[a]) mean += v;
    mean /= static_cast<double>(k.dy[a].size());
    for (std::size_t i = 0; i < k.e[a].size(); ++i) {
      den += (k.dy[a][i] - mean) * (k.dy[a][i] - mean);
      num += k.e[a][i] * k.e[a][i];
    }
    *out[a] = ratio(num, den);
  }
  return s;
}

KStepResidual k_step_residual(const Record& r, double horizon_s, double every_s,
                              const GreyBoxParams& params) {
  const KStep k = k_step(r, 0, r.size(), horizon_s, every_s, Predictor::kModel, &params);
  KStepResidual out;
  out.t0_s = k.t0;
  out.e[0] = k.e[0], out.e[1] = k.e[1];
  return out;
}

std::vector<Segment> transient_segments(const Record& r) {
  std::vector<std::size_t> cuts = {0};
  for (std::size_t i = 1; i < r.size(); ++i) {
    if (std::abs(r.v0_v[i] - r.v0_v[i - 1]) > 0.5 || std::abs(r.v1_v[i] - r.v1_v[i - 1]) > 0.5) {
      const std::size_t min_len = static_cast<std::size_t>(0.5 / r.period_s);
      if (i - cuts.back() >= min_len) cuts.push_back(i);
    }
  }
  std::vector<Segment> out;
  for (std::size_t k = 0; k < cuts.size(); ++k) {
    out.push_back({cuts[k], k + 1 < cuts.size() ? cuts[k + 1] : r.size()});
  }
  return out;
}

Split validation_split(const Record& r, double fraction) {
  const std::size_t n = r.size();
  std::size_t split = static_cast<std::size_t>(fraction * static_cast<double>(n));
  std::vector<std::size_t> events;
  for (const Segment& s : transient_segments(r)) {
    if (s.begin > 0) events.push_back(s.begin);
  }
  const auto excited = [&](std::size_t b, std::size_t e) {
    for (std::size_t ev : events) {
      if (ev >= b && ev < e) return true;
    }
    for (int a = 0; a < 2; ++a) {
      if (!logged(r, a) || e <= b) continue;
      const auto [lo, hi] = std::minmax_element(r.angle(a).begin() + b, r.angle(a).begin() + e);
      const double count = 2.0 * kPi / (a == 0 ? 2048.0 : 4096.0);
      if (*hi - *lo > 10.0 * count) return true;
    }
    return false;
  };
  Split out;
  std::ostringstream why;
  why.precision(4);
  why << "the first " << fraction * 100.0 << "% of the time (" << r.t_s[split] << " s)";
  if (!excited(split, n)) {
    std::size_t back = 0;
    for (std::size_t ev : events) {
      if (ev < split) back = ev;
    }
    why << " would leave a validation part without excitation (a static hold): moved back to "
           "the last input change, "
        << r.t_s[back] << " s";
    split = back;
  } else {
    bool input_before = false;
    for (std::size_t ev : events) input_before |= ev < split;
    if (!input_before && !events.empty()) {
      split = std::min(n - 1, events.front() + static_cast<std::size_t>(1.0 / r.period_s));
      why << " would leave no input change to estimate from: moved to 1 s after the first, "
          << r.t_s[split] << " s";
    } else {
      why << ": both parts hold excitation";
    }
  }
  out.index = split;
  out.why = why.str();
  return out;
}

PlantChange detect_plant_change(const KStepResidual& res, double horizon_s, double every_s) {
  PlantChange best;
  // Overlapping horizons: about horizon/every consecutive residuals share their error.
  const double overlap = std::max(1.0, horizon_s / every_s);
  for (int a = 0; a < 2; ++a) {
    const auto& e = res.e[a];
    const std::size_t n = e.size();
    const std::size_t min_side = static_cast<std::size_t>(std::ceil(4.0 * overlap * 2.0));
    if (n < 2 * min_side + 2) continue;
    std::vector<double> cum(n + 1, 0.0), cum2(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      cum[i + 1] = cum[i] + e[i], cum2[i + 1] = cum2[i] + e[i] * e[i];
    for (std::size_t c = min_side; c + min_side <= n; ++c) {
      const double n1 = static_cast<double>(c), n2 = static_cast<double>(n - c);
      const double m1 = cum[c] / n1, m2 = (cum[n] - cum[c]) / n2;
      // Mean square on each side (a changed plant makes the residual larger, not biased:
      // a stiffer pendulum errs both ways). Likelihood ratio of one Gaussian against two,
      // with the samples thinned by the overlap.
      const double ms1 = std::max(1e-18, cum2[c] / n1);
      const double ms2 = std::max(1e-18, (cum2[n] - cum2[c]) / n2);
      const double ms = std::max(1e-18, cum2[n] / (n1 + n2));
      const double t2 = (n * std::log(ms) - n1 * std::log(ms1) - n2 * std::log(ms2)) / overlap;
      if (t2 > best.statistic) {
        best.statistic = t2;
        best.axis = a == 0 ? "pitch" : "yaw";
        best.t_s = res.t0_s[c] + horizon_s;  // the first residual that sees the new plant
        best.mean_before = m1, best.mean_after = m2;
      }
    }
  }
  // A persistent step in the residual's size: the ratio well above what a scan over a
  // record gives by chance (the maximum of χ²(1) over ~10-100 effective positions stays
  // below ≈ 15).
  best.detected = best.statistic > 40.0;
  return best;
}

namespace {

GreyBoxParams with_effect(GreyBoxParams p, const GreyEffect& e) {
  add_effect(p, e);
  return p;
}

void say(const GreyOptions& o, const std::string& s) {
  if (o.progress) o.progress(s);
}

// Σ_c n_eff,c ln(mse_c) (twice the negative log-likelihood up to constants). n_eff of each
// channel is that of the current model's residual, the same for every model compared
// (a better fit whitens its residual; counting that as more data would punish it).
double neg2ll(const GreyBoxParams& p, const std::vector<FitSet>& sets, const FitOptions& fo,
              std::vector<double>* neff_fixed, double* n_total) {
  std::vector<double> mse, neff;
  data_cost(p, sets, false, fo, &mse, &neff);
  if (neff_fixed->empty()) *neff_fixed = neff;
  neff = *neff_fixed;
  double s = 0.0;
  *n_total = 0.0;
  for (std::size_t i = 0; i < mse.size(); ++i) {
    s += neff[i] * std::log(std::max(mse[i], 1e-14));
    *n_total += neff[i];
  }
  return s;
}

int best_delay(GreyBoxParams p, int motor, const std::vector<FitSet>& sets, const FitOptions& fo,
               int max_periods) {
  int best = 0;
  double best_cost = INFINITY;
  for (int d = 0; d <= max_periods; ++d) {
    p.rotor[motor].delay_periods = d;
    const double c = data_cost(p, sets, false, fo);
    if (c < best_cost) best_cost = c, best = d;
  }
  return best;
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

std::string fmt(double v) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream o;
  o.precision(3);
  o << v;
  return o.str();
}

}  // namespace

GreyResult identify_greybox(std::vector<Record>& records, const NonlinearParams& declared,
                            const GreyOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  if (records.empty()) throw std::invalid_argument("identify_greybox: no records");
  GreyResult res;
  res.horizons_s = o.horizons_s;
  res.declared = thesis_prior(declared);
  const FitOptions& fo = o.fit;
  FitOptions quiet = fo;
  quiet.progress = nullptr;

  // Held or free for an axis a record does not log: whichever the declared model fits better.
  for (Record& r : records) {
    if (r.has_angle(0) == r.has_angle(1) || r.held.pitch || r.held.yaw) continue;
    const bool missing_pitch = !r.has_angle(0);
    std::vector<FitSet> one = {{&r, r.size()}};
    const double free_cost = data_cost(res.declared, one, false, quiet);
    (missing_pitch ? r.held.pitch : r.held.yaw) = true;
    const double held_cost = data_cost(res.declared, one, false, quiet);
    const bool held = held_cost < free_cost;
    if (!held) (missing_pitch ? r.held.pitch : r.held.yaw) = false;
    std::ostringstream note;
    note << (missing_pitch ? "pitch" : "yaw") << " not logged: simulated "
         << (held ? "held at 0 (a locked joint)" : "free") << ", which the declared model fits "
         << "better (cost " << fmt(std::min(held_cost, free_cost)) << " against "
         << fmt(std::max(held_cost, free_cost)) << ")";
    r.notes.push_back(note.str());
  }

  std::vector<FitSet> sets;
  for (std::size_t k = 0; k < records.size(); ++k) {
    Record& r = records[k];
    if (r.size() < 100) throw std::invalid_argument(r.name + ": fewer than 100 samples");
    RecordReport rep;
    rep.name = r.name;
    rep.primary = k == 0;
    rep.samples = r.size();
    rep.period_s = r.period_s;
    rep.held = r.held;
    for (int a = 0; a < 2; ++a) rep.grid[a] = grid_text(r, a);
    std::size_t est_end = r.size();
    if (k == 0) {
      const Split s = validation_split(r, o.est_fraction);
      est_end = s.index;
      rep.t_split_s = r.t_s[s.index];
      rep.split_why = s.why;
    } else {
      rep.split_why = "fitted whole: it helps pin down what the primary record cannot";
    }
    sets.push_back({&r, est_end});
    res.records.push_back(rep);
  }

  // 1. The declared structure, fitted.
  say(o, "sysid: fitting the declared model (Eq. 18-19, thesis values as priors)");
  FitResult cur = fit_greybox(res.declared, sets, fo);
  res.est_cost_declared_fit = cur.data_cost;
  double n_total = 0.0;
  std::vector<double> neff;
  double cur_ll = neg2ll(cur.params, sets, quiet, &neff, &n_total);
  double cur_val = data_cost(cur.params, sets, true, quiet);

  // 2. The library, one effect at a time.
  std::vector<GreyEffect> library;
  for (int m = 0; m < 2; ++m) {
    library.push_back({"motor_lag", m});
    library.push_back({"rotor_reaction", m});
    library.push_back({"thrust_inflow", m});
    library.push_back({"input_delay", m});
  }
  const int max_delay =
      std::max(1, static_cast<int>(std::lround(o.max_delay_s / records[0].period_s)));
  for (int round = 1; round <= o.max_steps; ++round) {
    double best_bic = 0.0;
    int best_i = -1;
    FitResult best_fit;
    double best_val = 0.0, best_ll = 0.0;
    for (std::size_t i = 0; i < library.size(); ++i) {
      const GreyEffect& e = library[i];
      if (has_effect(cur.params, e)) continue;
      if (e.name == "motor_lag" && cur.params.rotor[e.motor].reaction) continue;
      say(o, "sysid: round " + std::to_string(round) + ": trying " + effect_label(e));
      GreyBoxParams start = with_effect(cur.params, e);
      int added = static_cast<int>(free_params(start).size() - cur.free.size());
      if (e.name == "input_delay") {
        start.rotor[e.motor].delay_periods = best_delay(start, e.motor, sets, quiet, max_delay);
        added = 1;
        if (start.rotor[e.motor].delay_periods == 0) {
          res.decisions.push_back(
              {effect_label(e), round, cur.data_cost, cur_val, 0.0, false, "the best delay is 0"});
          continue;
        }
      }
      FitOptions short_fit = quiet;
      short_fit.max_iterations = 5;
      FitResult f = fit_greybox(start, sets, short_fit);
      for (int pass = 0; pass < 3 && e.name == "input_delay"; ++pass) {
        // The declared fit absorbed part of the delay into other values: search again with
        // the refitted ones, then refit, until the delay stays.
        GreyBoxParams again = f.params;
        again.rotor[e.motor].delay_periods = best_delay(again, e.motor, sets, quiet, max_delay);
        if (again.rotor[e.motor].delay_periods == f.params.rotor[e.motor].delay_periods) break;
        f = fit_greybox(again, sets, short_fit);
      }
      double n2 = 0.0;
      const double ll = neg2ll(f.params, sets, quiet, &neff, &n2);
      const double dbic = ll - cur_ll + added * std::log(std::max(2.0, n_total));
      const double val = data_cost(f.params, sets, true, quiet);
      EffectDecision d{effect_label(e), round, f.data_cost, val, dbic, false, ""};
      std::vector<std::string> implausible;
      for (std::size_t j = 0; j < f.free.size(); ++j) {
        const ParamInfo& info = param_info(f.free[j]);
        const double v = get_param(f.params, f.free[j]);
        if (info.effect == e.name && (v < info.phys_lo || v > info.phys_hi)) {
          implausible.push_back(info.name + " = " + fmt(v) + " outside [" + fmt(info.phys_lo) +
                                ", " + fmt(info.phys_hi) + "]");
        }
      }
      if (dbic >= 0.0) {
        d.why = "BIC does not fall (" + fmt(dbic) + ")";
      } else if (val > cur_val) {
        d.why = "held-out cost rises (" + fmt(cur_val) + " → " + fmt(val) + ")";
      } else if (!implausible.empty()) {
        d.why = "implausible: " + implausible.front();
      } else {
        d.why =
            "candidate (ΔBIC " + fmt(dbic) + ", held-out " + fmt(cur_val) + " → " + fmt(val) + ")";
        if (dbic < best_bic)
          best_bic = dbic, best_i = static_cast<int>(i), best_fit = f, best_val = val, best_ll = ll;
      }
      res.decisions.push_back(d);
    }
    if (best_i < 0) break;
    const GreyEffect& e = library[static_cast<std::size_t>(best_i)];
    say(o, "sysid: adding " + effect_label(e) + ", refitting");
    for (auto& d : res.decisions) {
      if (d.round == round && d.effect == effect_label(e))
        d.accepted = true, d.why = "added: " + d.why;
    }
    res.effects.push_back(effect_label(e));
    cur = fit_greybox(best_fit.params, sets, fo);
    neff.clear();
    cur_ll = neg2ll(cur.params, sets, quiet, &neff, &n_total);
    cur_val = data_cost(cur.params, sets, true, quiet);
    (void)best_val, (void)best_ll;
  }
  res.identified = cur.params;
  res.est_cost = cur.data_cost;
  res.val_cost = cur_val;
  res.val_cost_as_given = data_cost(res.declared, sets, true, quiet);

  // Parameters against their physical ranges.
  for (std::size_t j = 0; j < cur.free.size(); ++j) {
    const ParamInfo& info = param_info(cur.free[j]);
    ParamReport p{info.name,
                  info.unit,
                  info.effect,
                  info.source,
                  info.prior,
                  info.prior_sd,
                  get_param(cur.params, cur.free[j]),
                  cur.posterior_sd[j],
                  info.phys_lo,
                  info.phys_hi,
                  true,
                  true};
    p.plausible = p.value >= info.phys_lo && p.value <= info.phys_hi;
    p.identified = p.posterior_sd < 0.7 * p.prior_sd;
    res.params.push_back(p);
  }
  for (int m = 0; m < 2; ++m) {
    if (cur.params.rotor[m].delay_periods > 0) {
      ParamReport p{std::string("delay_v") + (m == 0 ? "0" : "1") + "_s",
                    "s",
                    "input_delay",
                    "grid over whole periods",
                    0.0,
                    kNotComputed,
                    cur.params.rotor[m].delay_periods * records[0].period_s,
                    kNotComputed,
                    0.0,
                    0.1,
                    true,
                    true};
      res.params.push_back(p);
    }
  }

  // 3. Kept only if no worse on held-out data than the declared model as given.
  const Record& r0 = records[0];
  const std::size_t s0 = sets[0].est_end;
  const AxisScore fit_sc = free_run_nrmse(r0, s0, r0.size(), Predictor::kModel, &res.identified);
  const AxisScore given_sc = free_run_nrmse(r0, s0, r0.size(), Predictor::kModel, &res.declared);
  const auto sq = [](double v) { return std::isfinite(v) ? v * v : 0.0; };
  const double fit_sum = sq(fit_sc.pitch) + sq(fit_sc.yaw);
  const double given_sum = sq(given_sc.pitch) + sq(given_sc.yaw);
  std::ostringstream why;
  if (fit_sum <= given_sum && res.val_cost <= res.val_cost_as_given) {
    res.written = res.identified;
    why << "identified model kept: held-out free run of " << r0.name << " " << fmt(fit_sc.pitch)
        << " / " << fmt(fit_sc.yaw) << " (pitch / yaw) against " << fmt(given_sc.pitch) << " / "
        << fmt(given_sc.yaw) << " as given; held-out cost of all records " << fmt(res.val_cost)
        << " against " << fmt(res.val_cost_as_given);
    if (fit_sc.pitch > given_sc.pitch) why << "; but pitch is worse than as given";
    if (fit_sc.yaw > given_sc.yaw) why << "; but yaw is worse than as given";
  } else {
    res.written = res.declared;
    res.kept_as_given = true;
    why << "the declared model as given is kept: the identified one is worse on held-out data ("
        << fmt(fit_sc.pitch) << " / " << fmt(fit_sc.yaw) << " against " << fmt(given_sc.pitch)
        << " / " << fmt(given_sc.yaw) << "; all records " << fmt(res.val_cost) << " against "
        << fmt(res.val_cost_as_given) << ")";
  }
  res.kept_why = why.str();

  // 4. Metrics per record.
  say(o, "sysid: scoring (free run, k-step, segments, residuals)");
  for (std::size_t k = 0; k < records.size(); ++k) {
    const Record& r = records[k];
    RecordReport& rep = res.records[k];
    rep.notes = r.notes;
    const std::size_t s = sets[k].est_end < r.size() ? sets[k].est_end : 0;  // whole: from 0
    const struct {
      const char* name;
      Predictor kind;
      const GreyBoxParams* p;
    } preds[4] = {{"identified", Predictor::kModel, &res.identified},
                  {"as_given", Predictor::kModel, &res.declared},
                  {"hold", Predictor::kHold, nullptr},
                  {"constant_velocity", Predictor::kConstantVelocity, nullptr}};
    for (const auto& pr : preds) {
      PredictorRow row;
      row.name = pr.name;
      row.free_run = free_run_nrmse(r, s, r.size(), pr.kind, pr.p);
      for (double h : o.horizons_s) {
        row.k_step.push_back(k_step_nrmse(r, s, r.size(), h, o.k_step_every_s, pr.kind, pr.p));
      }
      rep.rows.push_back(row);
    }
    for (const Segment& seg : transient_segments(r)) {
      SegmentRow sr;
      sr.t0_s = r.t_s[seg.begin];
      sr.t1_s = r.t_s[seg.end - 1];
      sr.held_out = k == 0 && seg.begin >= sets[0].est_end;
      for (const auto& pr : preds)
        sr.free_run.push_back(free_run_nrmse(r, seg.begin, seg.end, pr.kind, pr.p));
      rep.segments.push_back(sr);
    }
    // Plain verdicts: the identified model against extrapolation.
    const PredictorRow& m = rep.rows[0];
    for (int a = 0; a < 2; ++a) {
      const char* axis = a == 0 ? "pitch" : "yaw";
      const auto get = [a](const AxisScore& x) { return a == 0 ? x.pitch : x.yaw; };
      if (!std::isfinite(get(m.free_run))) continue;
      for (std::size_t h = 0; h < o.horizons_s.size(); ++h) {
        const double model = get(m.k_step[h]);
        const double best_trivial =
            std::min(get(rep.rows[2].k_step[h]), get(rep.rows[3].k_step[h]));
        if (std::isfinite(model) && model >= best_trivial) {
          rep.verdicts.push_back(std::string(axis) + ", " + fmt(o.horizons_s[h]) +
                                 " s ahead: the identified model (" + fmt(model) +
                                 ") is no better than extrapolating (" + fmt(best_trivial) + ")");
        }
      }
      const double fr = get(m.free_run);
      const double trivial = std::min(get(rep.rows[2].free_run), get(rep.rows[3].free_run));
      rep.verdicts.push_back(std::string(axis) + " free run: " + fmt(fr) +
                             (fr < trivial ? " beats" : " is no better than") + " extrapolating (" +
                             fmt(trivial) + ")");
    }
    // Plant change and what is left, from the 1 s and 0.5 s k-step residuals.
    const KStepResidual res1 = k_step_residual(r, 1.0, 0.25, res.identified);
    rep.change = detect_plant_change(res1, 1.0, 0.25);
    const KStepResidual res05 = k_step_residual(r, 0.5, 0.1, res.identified);
    for (int a = 0; a < 2; ++a) {
      if (!logged(r, a) || res05.e[a].size() < 20) continue;
      Unexplained u;
      u.record = r.name;
      u.axis = a == 0 ? "pitch" : "yaw";
      u.nrmse =
          a == 0 ? k_step_nrmse(r, 0, r.size(), 0.5, 0.1, Predictor::kModel, &res.identified).pitch
                 : k_step_nrmse(r, 0, r.size(), 0.5, 0.1, Predictor::kModel, &res.identified).yaw;
      if (!(u.nrmse > o.unexplained_nrmse)) continue;
      // Signals at the residual's start times.
      const std::vector<double>& e = res05.e[a];
      std::vector<std::pair<std::string, std::vector<double>>> sig(4);
      sig[0].first = "v0", sig[1].first = "v1", sig[2].first = "pitch", sig[3].first = "yaw";
      for (double t : res05.t0_s) {
        const std::size_t i = index_of(r, t);
        sig[0].second.push_back(r.v0_v[i]);
        sig[1].second.push_back(r.v1_v[i]);
        sig[2].second.push_back(r.has_angle(0) ? r.pitch_rad[i] : 0.0);
        sig[3].second.push_back(r.has_angle(1) ? r.yaw_rad[i] : 0.0);
      }
      if (!r.has_angle(0)) sig.erase(sig.begin() + 2);
      if (!r.has_angle(1)) sig.pop_back();
      const int max_lag = 20;  // ±2 s
      for (const auto& [name, s] : sig) {
        const CrossCorrelation c = cross_correlation(e, s, max_lag);
        u.bound99 = c.bound99 * std::sqrt(5.0);  // overlapping 0.5 s windows every 0.1 s
        if (c.max_abs > u.bound99 && c.max_abs > std::abs(u.correlation)) {
          u.signal = name, u.correlation = c.max_abs, u.lag_s = c.lag * 0.1;
        }
      }
      double rms = 0.0;
      for (double v : e) rms += v * v;
      rms = std::sqrt(rms / static_cast<double>(e.size()));
      for (std::size_t i = 0; i < e.size(); ++i) {
        if (std::abs(e[i]) < 2.0 * rms) continue;
        const double t0 = res05.t0_s[i], t1 = t0 + 0.5;
        if (!u.windows_s.empty() && t0 <= u.windows_s.back().second + 0.2) {
          u.windows_s.back().second = t1;
        } else {
          u.windows_s.push_back({t0, t1});
        }
      }
      std::ostringstream txt;
      txt << r.name << ", " << u.axis << ": the model misses " << fmt(u.nrmse * 100.0)
          << "% of the motion 0.5 s ahead; ";
      if (u.signal.empty()) {
        txt << "the residual correlates with none of v0, v1, pitch, yaw beyond the 99% bound";
      } else {
        txt << "it correlates most with " << u.signal << " (r = " << fmt(u.correlation)
            << " at a lag of " << fmt(u.lag_s) << " s)";
      }
      txt << "; largest at";
      for (std::size_t w = 0; w < u.windows_s.size() && w < 6; ++w) {
        txt << (w ? "," : "") << " " << fmt(u.windows_s[w].first) << "-"
            << fmt(u.windows_s[w].second) << " s";
      }
      if (u.windows_s.size() > 6) txt << " and " << u.windows_s.size() - 6 << " more";
      txt << ". No effect in the library explains it.";
      u.text = txt.str();
      res.unexplained.push_back(u);
    }
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return res;
}

}  // namespace aero::sysid
