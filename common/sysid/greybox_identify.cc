#include "aero/sysid/greybox_identify.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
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

namespace {

AxisScore free_run_impl(const Record& r, std::size_t start, std::size_t end, Predictor kind,
                        const GreyBoxModel* model, const std::vector<GreyState>* own) {
  AxisScore s;
  if (end <= start + 2) return s;
  std::vector<double> h[2];
  predict(r, start, end, kind, model, own, h);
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

}  // namespace

AxisScore free_run_nrmse(const Record& r, std::size_t start, std::size_t end, Predictor kind,
                         const GreyBoxParams* params) {
  std::unique_ptr<GreyBoxModel> model;
  std::vector<GreyState> own;
  if (params) {
    model = std::make_unique<GreyBoxModel>(*params, r.held);
    own = own_states(*model, r, start + 1);
  }
  return free_run_impl(r, start, end, kind, model.get(), params ? &own : nullptr);
}

namespace {

// e(t0) = y(t0+h) − ŷ(t0+h) and Δy for every start; both axes.
struct KStep {
  std::vector<double> t0, e[2], dy[2];
};

// own: the model's own states over at least [0, end).
KStep k_step_impl(const Record& r, std::size_t start, std::size_t end, double horizon_s,
                  double every_s, Predictor kind, const GreyBoxModel* model,
                  const std::vector<GreyState>* own) {
  KStep k;
  const std::size_t hn = static_cast<std::size_t>(std::lround(horizon_s / r.period_s));
  const std::size_t step =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(every_s / r.period_s)));
  for (std::size_t i0 = start; i0 + hn < end; i0 += step) {
    std::vector<double> h[2];
    predict(r, i0, i0 + hn + 1, kind, model, own, h);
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

KStep k_step(const Record& r, std::size_t start, std::size_t end, double horizon_s, double every_s,
             Predictor kind, const GreyBoxParams* params) {
  std::unique_ptr<GreyBoxModel> model;
  std::vector<GreyState> own;
  if (params) {
    model = std::make_unique<GreyBoxModel>(*params, r.held);
    own = own_states(*model, r, end);
  }
  return k_step_impl(r, start, end, horizon_s, every_s, kind, model.get(), params ? &own : nullptr);
}

AxisScore k_step_score(const KStep& k) {
  AxisScore s;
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

KStepResidual residual_of(const KStep& k) {
  KStepResidual out;
  out.t0_s = k.t0;
  out.e[0] = k.e[0], out.e[1] = k.e[1];
  return out;
}

}  // namespace

AxisScore k_step_nrmse(const Record& r, std::size_t start, std::size_t end, double horizon_s,
                       double every_s, Predictor kind, const GreyBoxParams* params) {
  return k_step_score(k_step(r, start, end, horizon_s, every_s, kind, params));
}

KStepResidual k_step_residual(const Record& r, double horizon_s, double every_s,
                              const GreyBoxParams& params) {
  return residual_of(k_step(r, 0, r.size(), horizon_s, every_s, Predictor::kModel, &params));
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

std::vector<double> n_eff_of(const std::vector<ChannelError>& e) {
  std::vector<double> n;
  for (const ChannelError& c : e) n.push_back(c.n_eff);
  return n;
}

double total(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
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

// The whole-period delay of one motor that fits the estimation parts best (the others'
// values as they are).
int best_delay(GreyBoxParams p, int motor, const std::vector<FitSet>& sets, const FitOptions& fo,
               const std::vector<double>& n_eff, int max_periods) {
  int best = 0;
  double best_cost = INFINITY;
  for (int d = 0; d <= max_periods; ++d) {
    p.rotor[motor].delay_periods = d;
    const double c = neg2ll(channel_errors(p, sets, false, fo), n_eff);
    if (c < best_cost) best_cost = c, best = d;
  }
  return best;
}

// The parameters that act on one axis only (Eq. 18 or Eq. 19 alone); those of the motor lag
// and the delays act on both and are not among them.
std::vector<Param> axis_params(int axis) {
  if (axis == 0) {
    return {Param::kThrustGainV0, Param::kCrossGainV1, Param::kMassMoment,    Param::kCoulombPitch,
            Param::kDampingPitch, Param::kCentrifugal, Param::kRotorInertiaV1};
  }
  return {Param::kThrustGainV1, Param::kCrossGainV0,    Param::kCoulombYaw,
          Param::kDampingYaw,   Param::kDampingYawQuad, Param::kRotorInertiaV0};
}

// p with one axis's own parameters (and effects) as in `given`, and its input path as given:
// the values were found with the thrust that `given` has (the thesis': of the voltage), so
// with a lag or an inflow in front of them they describe another model.
GreyBoxParams axis_as_given(GreyBoxParams p, const GreyBoxParams& given, int axis) {
  for (Param q : axis_params(axis)) set_param(p, q, get_param(given, q));
  // The reaction of rotor 0 acts on the yaw, that of rotor 1 on the pitch.
  RotorParams& r = p.rotor[axis == 0 ? 1 : 0];
  r.reaction = given.rotor[axis == 0 ? 1 : 0].reaction;
  // `given` is the declared Eq. 18-19 (identify_greybox takes NonlinearParams): no rotor state.
  p.thrust_on_voltage[axis] = true;
  return p;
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
    const double free_cost = angle_cost(channel_errors(res.declared, one, false, quiet));
    (missing_pitch ? r.held.pitch : r.held.yaw) = true;
    const double held_cost = angle_cost(channel_errors(res.declared, one, false, quiet));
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

  // Selection sets: every record split again by excitation (the primary one within its
  // estimation part), so that an effect is judged on data its fit has not seen without
  // looking at the primary record's held-out part, which stays the final test.
  std::vector<Record> inner_records;
  inner_records.reserve(records.size());
  std::vector<FitSet> sel;
  for (std::size_t k = 0; k < records.size(); ++k) {
    inner_records.push_back(head(records[k], sets[k].est_end));
  }
  for (const Record& r : inner_records)
    sel.push_back({&r, validation_split(r, o.est_fraction).index});

  // 1. The declared structure, fitted on the selection sets.
  say(o, "sysid: fitting the declared model (Eq. 18-19, thesis values as priors)");
  // The selection's free runs step over the inputs' constant stretches (selection_step_s);
  // the final fit, the guard and every metric integrate at the model's own 2 ms.
  FitOptions coarse = quiet;
  coarse.max_step_s = o.selection_step_s;
  FitOptions cand = coarse;
  cand.posterior = false;
  // The selection compares fits at their optimum (LM until its step gains < 0.01 in L):
  // a base fit stopped early would let any candidate win by the extra iterations it gets.
  FitOptions converge = cand;
  converge.max_iterations = o.selection_max_iterations;
  FitResult cur = fit_greybox(res.declared, sel, converge);
  // n_c of the declared fit's residual for every comparison: the same for every model
  // compared (a better fit whitens its residual; counting that as more data would punish it).
  const std::vector<double> neff = n_eff_of(channel_errors(cur.params, sel, false, coarse));
  const double n_total = total(neff);
  double cur_ll = neg2ll(channel_errors(cur.params, sel, false, coarse), neff);
  double cur_val = angle_cost(channel_errors(cur.params, sel, true, coarse));

  // 2. The library, one effect at a time: each candidate warm-started from the current fit
  // (screened with a few iterations, then fitted to its optimum when promising); of those
  // whose BIC falls, whose validation cost falls by the margin and whose values are
  // physical, the one that lowers the validation cost most is added.
  std::vector<GreyEffect> library;
  for (int m = 0; m < 2; ++m) {
    library.push_back({"motor_lag", m});
    library.push_back({"rotor_reaction", m});
    library.push_back({"thrust_inflow", m});
    library.push_back({"input_delay", m});
  }
  const int max_delay =
      std::max(1, static_cast<int>(std::lround(o.max_delay_s / records[0].period_s)));
  // A fit of a candidate; a delay is searched again over the grid with the refitted
  // values (the fit may have absorbed part of the delay into them) and refitted, until
  // it stays.
  const auto fit_delay_searched = [&](const GreyBoxParams& start, const GreyEffect& e,
                                      const FitOptions& fit_o) {
    FitResult f = fit_greybox(start, sel, fit_o, neff);
    for (int pass = 0; pass < 3 && e.name == "input_delay"; ++pass) {
      GreyBoxParams again = f.params;
      again.rotor[e.motor].delay_periods = best_delay(again, e.motor, sel, coarse, neff, max_delay);
      if (again.rotor[e.motor].delay_periods == f.params.rotor[e.motor].delay_periods) break;
      f = fit_greybox(again, sel, fit_o, neff);
    }
    return f;
  };
  // The delay by its profile: on a coarse grid (every 10 ms) the other values are refitted
  // (two iterations) at each delay, so that a fit which has absorbed part of the delay into
  // them does not hold the search at a smaller one; the cost is compared at each point's
  // fit. The whole-period search and the refits around the best point follow.
  const auto profiled_delay = [&](const GreyBoxParams& p, int motor) -> GreyBoxParams {
    const int step = std::max(1, static_cast<int>(std::lround(0.01 / records[0].period_s)));
    FitOptions two = cand;
    two.max_iterations = 1;
    int best = 0;
    double best_ll = neg2ll(channel_errors(p, sel, false, coarse), neff);
    GreyBoxParams best_p = p;
    for (int d = step; d <= max_delay; d += step) {
      GreyBoxParams q = p;
      q.rotor[motor].delay_periods = d;
      const FitResult f = fit_greybox(q, sel, two, neff);
      const double ll = neg2ll(channel_errors(f.params, sel, false, coarse), neff);
      if (ll < best_ll) best_ll = ll, best = d, best_p = f.params;
    }
    best_p.rotor[motor].delay_periods =
        best == 0 ? 0 : best_delay(best_p, motor, sel, coarse, neff, max_delay);
    return best_p;
  };
  for (int round = 1; round <= o.max_steps; ++round) {
    int best_i = -1;
    FitResult best_fit;
    double best_val = INFINITY;
    for (std::size_t i = 0; i < library.size(); ++i) {
      const GreyEffect& e = library[i];
      if (has_effect(cur.params, e)) continue;
      if (e.name == "motor_lag" && cur.params.rotor[e.motor].reaction) continue;
      say(o, "sysid: round " + std::to_string(round) + ": trying " + effect_label(e));
      GreyBoxParams start = with_effect(cur.params, e);
      int added = static_cast<int>(free_params(start).size() - cur.free.size());
      if (e.name == "input_delay") {
        start = profiled_delay(start, e.motor);
        added = 1;
        if (start.rotor[e.motor].delay_periods == 0) {
          res.decisions.push_back(
              {effect_label(e), round, cur_ll, cur_val, 0.0, false, "the best delay is 0"});
          continue;
        }
      }
      // Screening: warm-started from the current fit, two iterations (the values the new
      // effect competes with have to move too: with them held, a delay or a reaction
      // is not found). Two iterations leave a fit short of its optimum by more than the
      // validation margin (at the noise floor a true 30 ms delay looked worse than none).
      FitOptions short_fit = cand;
      short_fit.max_iterations = 2;
      FitResult f = fit_delay_searched(start, e, short_fit);
      double ll = neg2ll(channel_errors(f.params, sel, false, coarse), neff);
      double dbic = ll - cur_ll + added * std::log(std::max(2.0, n_total));
      // Promising on either count (BIC falls, or the validation cost by the margin): fitted
      // on to the optimum, where both are judged. A short fit can be far from it either way.
      bool converged = false;
      const double val_screen = angle_cost(channel_errors(f.params, sel, true, coarse));
      if (dbic < 0.0 || val_screen < (1.0 - o.min_validation_gain) * cur_val) {
        f = fit_delay_searched(f.params, e, converge);
        ll = neg2ll(channel_errors(f.params, sel, false, coarse), neff);
        dbic = ll - cur_ll + added * std::log(std::max(2.0, n_total));
        converged = true;
      }
      const double val = angle_cost(channel_errors(f.params, sel, true, coarse));
      EffectDecision d{effect_label(e), round, ll, val, dbic, false, ""};
      std::vector<std::string> implausible;
      for (std::size_t j = 0; j < f.free.size(); ++j) {
        const ParamInfo& info = param_info(f.free[j]);
        const double v = get_param(f.params, f.free[j]);
        if (info.effect == e.name && (v < info.phys_lo || v > info.phys_hi)) {
          implausible.push_back(info.name + " = " + fmt(v) + " outside [" + fmt(info.phys_lo) +
                                ", " + fmt(info.phys_hi) + "]");
        }
      }
      // Both have to agree: the estimation part (BIC over the effective samples: the
      // effect pays for its values) and the validation part, which its fit has not seen:
      // there the effect has to remove a noticeable share (o.min_validation_gain) of what
      // is left, judged at the candidate's converged fit.
      const std::string at = converged ? "" : " at screening";
      if (dbic >= 0.0) {
        d.why = "BIC does not fall" + at + " (" + fmt(dbic) + "; validation " + fmt(cur_val) +
                " → " + fmt(val) + ")";
      } else if (!(val < (1.0 - o.min_validation_gain) * cur_val)) {
        d.why = "validation cost does not fall by " + fmt(o.min_validation_gain * 100.0) + "% (" +
                fmt(cur_val) + " → " + fmt(val) + "; ΔBIC " + fmt(dbic) + ")";
      } else if (!implausible.empty()) {
        d.why = "implausible: " + implausible.front();
      } else {
        d.why = "candidate (ΔBIC " + fmt(dbic) + ", validation " + fmt(cur_val) + " → " + fmt(val) +
                ")";
        // Of those both admit, the one that predicts the validation part best (it has not
        // seen it; all are compared at their optimum).
        if (val < best_val) best_i = static_cast<int>(i), best_fit = f, best_val = val;
      }
      if (e.name == "input_delay")
        d.why += "; delay " +
                 fmt(f.params.rotor[e.motor].delay_periods * records[0].period_s * 1e3) + " ms";
      res.decisions.push_back(d);
    }
    if (best_i < 0) break;
    const GreyEffect& e = library[static_cast<std::size_t>(best_i)];
    say(o, "sysid: adding " + effect_label(e));
    for (auto& d : res.decisions) {
      if (d.round == round && d.effect == effect_label(e))
        d.accepted = true, d.why = "added: " + d.why;
    }
    res.effects.push_back(effect_label(e));
    cur = best_fit;
    cur_ll = neg2ll(channel_errors(cur.params, sel, false, coarse), neff);
    cur_val = angle_cost(channel_errors(cur.params, sel, true, coarse));
  }

  // 3. The chosen structure on all estimation data (warm start), with its posterior.
  say(o, "sysid: fitting the chosen structure on all estimation data");
  cur = fit_greybox(cur.params, sets, fo);
  // The declared model as given, with the same n_c: how much the fit gained.
  res.est_cost_declared_fit =
      0.5 * neg2ll(channel_errors(res.declared, sets, false, quiet), cur.channel_n_eff);
  res.identified = cur.params;
  res.est_cost = cur.data_cost;
  res.val_cost = angle_cost(channel_errors(cur.params, sets, true, quiet));
  res.val_cost_as_given = angle_cost(channel_errors(res.declared, sets, true, quiet));

  // 4. Never worse on held-out data than the declared model as given, axis by axis (issue
  // 14): an axis the fit made worse gets its own parameters as given back and the rest is
  // refitted with them pinned; if that is still worse anywhere, the model as given is kept.
  // This looks at the held-out part, so the final model's held-out numbers are a check
  // that it is no worse, not an unbiased estimate of how much better it is.
  const Record& r0 = records[0];
  const std::size_t s0 = sets[0].est_end;
  const auto score = [&](const GreyBoxParams& p) {
    return free_run_nrmse(r0, s0, r0.size(), Predictor::kModel, &p);
  };
  const auto worse = [](double a, double b) {
    return std::isfinite(a) && std::isfinite(b) && a > b;
  };
  const AxisScore fit_sc = score(res.identified);
  const AxisScore given_sc = score(res.declared);
  const char* axis_name[2] = {"pitch", "yaw"};
  const bool bad[2] = {worse(fit_sc.pitch, given_sc.pitch), worse(fit_sc.yaw, given_sc.yaw)};
  FitResult table = cur;
  std::ostringstream why;
  const auto scores = [&](const AxisScore& a) { return fmt(a.pitch) + " / " + fmt(a.yaw); };
  why << "held-out free run of " << r0.name << " (pitch / yaw): identified " << scores(fit_sc)
      << ", as given " << scores(given_sc) << ": ";
  if (!bad[0] && !bad[1]) {
    res.written = res.identified;
    why << "the identified model is kept (no worse on either axis)";
  } else if (bad[0] && bad[1]) {
    res.written = res.declared;
    res.kept_as_given = true;
    why << "the declared model as given is kept: the identified one is worse on both axes";
  } else {
    const int a = bad[0] ? 0 : 1;
    say(o, std::string("sysid: ") + axis_name[a] +
               " worse than as given: refitting with its "
               "parameters as given");
    FitOptions pinned = fo;
    pinned.fixed = axis_params(a);
    const FitResult h = fit_greybox(axis_as_given(res.identified, res.declared, a), sets, pinned);
    const AxisScore h_sc = score(h.params);
    why << axis_name[a] << " is worse than as given, so its own parameters ("
        << (a == 0 ? "Eq. 18" : "Eq. 19")
        << " alone, its thrust terms on the voltage as in the thesis) were set as given and the "
           "rest refitted: "
        << scores(h_sc);
    if (!worse(h_sc.pitch, given_sc.pitch) && !worse(h_sc.yaw, given_sc.yaw)) {
      res.written = h.params;
      res.axis_as_given[a] = true;
      table = h;
      why << "; kept: the fit for " << axis_name[1 - a] << ", the thesis' values for "
          << axis_name[a]
          << " (the data of the estimation part cannot pin them better than the "
             "thesis' own tests did)";
    } else {
      res.written = res.declared;
      res.kept_as_given = true;
      why << "; still worse on an axis: the declared model as given is kept";
    }
  }
  res.kept_why = why.str();

  // Parameters against their physical ranges.
  for (std::size_t j = 0; j < table.free.size(); ++j) {
    const ParamInfo& info = param_info(table.free[j]);
    ParamReport p{info.name,
                  info.unit,
                  info.effect,
                  info.source,
                  info.prior,
                  info.prior_sd,
                  get_param(table.params, table.free[j]),
                  table.posterior_sd[j],
                  info.phys_lo,
                  info.phys_hi,
                  true,
                  true};
    p.plausible = p.value >= info.phys_lo && p.value <= info.phys_hi;
    p.identified = p.posterior_sd < 0.7 * p.prior_sd;
    for (int a = 0; a < 2; ++a) {
      const auto own = axis_params(a);
      if (res.axis_as_given[a] && std::find(own.begin(), own.end(), info.id) != own.end()) {
        p.source = std::string("as given: the ") + (a == 0 ? "pitch" : "yaw") +
                   " axis fitted was worse on held-out data";
        p.identified = false;
      }
    }
    res.params.push_back(p);
  }
  for (int m = 0; m < 2; ++m) {
    if (table.params.rotor[m].delay_periods > 0) {
      ParamReport p{std::string("delay_v") + (m == 0 ? "0" : "1") + "_s",
                    "s",
                    "input_delay",
                    "grid over whole periods",
                    0.0,
                    kNotComputed,
                    table.params.rotor[m].delay_periods * records[0].period_s,
                    kNotComputed,
                    0.0,
                    0.1,
                    true,
                    true};
      res.params.push_back(p);
    }
  }

  // 4. Metrics per record.
  say(o, "sysid: scoring (free run, k-step, segments, residuals)");
  for (std::size_t k = 0; k < records.size(); ++k) {
    const Record& r = records[k];
    RecordReport& rep = res.records[k];
    rep.notes = r.notes;
    const std::size_t s = sets[k].est_end < r.size() ? sets[k].est_end : 0;  // whole: from 0
    // Each model's own states over the whole record, once: every free run and k-step
    // prediction starts from the measured state with them where nothing is measured.
    const GreyBoxModel m_fit(res.identified, r.held), m_given(res.declared, r.held),
        m_final(res.written, r.held);
    const std::vector<GreyState> own_fit = own_states(m_fit, r, r.size()),
                                 own_given = own_states(m_given, r, r.size()),
                                 own_final = own_states(m_final, r, r.size());
    const struct {
      const char* name;
      Predictor kind;
      const GreyBoxModel* m;
      const std::vector<GreyState>* own;
    } preds[5] = {{"identified", Predictor::kModel, &m_fit, &own_fit},
                  {"as_given", Predictor::kModel, &m_given, &own_given},
                  {"hold", Predictor::kHold, nullptr, nullptr},
                  {"constant_velocity", Predictor::kConstantVelocity, nullptr, nullptr},
                  {"final", Predictor::kModel, &m_final, &own_final}};
    for (const auto& pr : preds) {
      PredictorRow row;
      row.name = pr.name;
      row.free_run = free_run_impl(r, s, r.size(), pr.kind, pr.m, pr.own);
      for (double h : o.horizons_s) {
        row.k_step.push_back(
            k_step_score(k_step_impl(r, s, r.size(), h, o.k_step_every_s, pr.kind, pr.m, pr.own)));
      }
      rep.rows.push_back(row);
    }
    for (const Segment& seg : transient_segments(r)) {
      SegmentRow sr;
      sr.t0_s = r.t_s[seg.begin];
      sr.t1_s = r.t_s[seg.end - 1];
      sr.held_out = k == 0 && seg.begin >= sets[0].est_end;
      for (const auto& pr : preds)
        sr.free_run.push_back(free_run_impl(r, seg.begin, seg.end, pr.kind, pr.m, pr.own));
      rep.segments.push_back(sr);
    }
    // Plain verdicts: the final model (model.pbtxt) against extrapolation.
    const PredictorRow& m = rep.rows[4];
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
                                 " s ahead: the final model (" + fmt(model) +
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
    const KStepResidual res1 = residual_of(
        k_step_impl(r, 0, r.size(), 1.0, 0.25, Predictor::kModel, &m_final, &own_final));
    rep.change = detect_plant_change(res1, 1.0, 0.25);
    const KStep k05 =
        k_step_impl(r, 0, r.size(), 0.5, 0.1, Predictor::kModel, &m_final, &own_final);
    const AxisScore k05_score = k_step_score(k05);
    const KStepResidual res05 = residual_of(k05);
    for (int a = 0; a < 2; ++a) {
      if (!logged(r, a) || res05.e[a].size() < 20) continue;
      Unexplained u;
      u.record = r.name;
      u.axis = a == 0 ? "pitch" : "yaw";
      u.nrmse = a == 0 ? k05_score.pitch : k05_score.yaw;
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
