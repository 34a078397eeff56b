#include "aero/sysid/metrics.h"

#include <algorithm>
#include <memory>
#include <optional>
#include <sstream>

#include "aero/sysid/simulate.h"
#include "aero/sysid/statistics.h"

namespace aero::sysid {

double AxisScore::mean() const {
  double s = 0.0;
  int n = 0;
  for (double v : {pitch, yaw}) {
    if (std::isfinite(v)) s += v, ++n;
  }
  return n > 0 ? s / n : kNotComputed;
}

std::string fmt(double v) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream o;
  o.precision(3);
  o << v;
  return o.str();
}

namespace {

std::size_t index_of(const Record& r, double t_s) {
  const double i = std::round((t_s - r.t_s[0]) / r.period_s);
  return static_cast<std::size_t>(std::clamp(i, 0.0, static_cast<double>(r.size() - 1)));
}

double ratio(double num, double den) { return den > 0.0 ? std::sqrt(num / den) : kNotComputed; }

// A model ready to predict a record: its own states over the record, from which each
// prediction starts where nothing is measured.
struct Runner {
  std::optional<PlantModel> model;
  std::vector<ModelState> own;
  Runner(const Record& r, const PlantParams* p, std::size_t end) {
    if (!p) return;
    model.emplace(record_model(*p, r));
    own = own_states(*model, r, end);
  }
};

// Predictions of both angles over [start, end) by one predictor from the measured state.
void predict(const Record& r, std::size_t start, std::size_t end, Predictor kind,
             const Runner& run, std::vector<double> out[2]) {
  const ModelState x0 =
      measured_state(r, start, run.own.empty() ? ModelState::Zero() : run.own[start]);
  if (kind == Predictor::kModel) {
    const Trajectory t = simulate(*run.model, r, start, end, x0);
    out[0] = t.pitch, out[1] = t.yaw;
    return;
  }
  for (int a = 0; a < 2; ++a) {
    out[a].resize(end - start);
    const double y0 = x0[a == 0 ? kPitch : kYaw], v0 = x0[a == 0 ? kPitchRate : kYawRate];
    for (std::size_t i = start; i < end; ++i) {
      const double dt = static_cast<double>(i - start) * r.period_s;
      out[a][i - start] = kind == Predictor::kHold ? y0 : y0 + v0 * dt;
    }
  }
}

AxisScore free_run_score(const Record& r, std::size_t start, std::size_t end, Predictor kind,
                         const Runner& run) {
  AxisScore s;
  if (end <= start + 2) return s;
  std::vector<double> h[2];
  predict(r, start, end, kind, run, h);
  double* out[2] = {&s.pitch, &s.yaw};
  for (int a = 0; a < 2; ++a) {
    if (!logged(r, a)) continue;
    const auto& y = r.angle(a);
    double mean = 0.0, den = 0.0, num = 0.0;
    for (std::size_t i = start; i < end; ++i) mean += y[i];
    mean /= static_cast<double>(end - start);
    for (std::size_t i = start; i < end; ++i) {
      den += (y[i] - mean) * (y[i] - mean);
      const double e = y[i] - h[a][i - start];
      num += std::isfinite(e) ? e * e : 1e30;
    }
    *out[a] = ratio(num, den);
  }
  return s;
}

// e(t0) = y(t0+h) − ŷ(t0+h) and Δy for every start; both axes.
struct KStep {
  std::vector<double> t0, e[2], dy[2];
};

KStep k_step(const Record& r, std::size_t start, std::size_t end, double horizon_s,
             double every_s, Predictor kind, const Runner& run) {
  KStep k;
  const std::size_t hn = static_cast<std::size_t>(std::lround(horizon_s / r.period_s));
  const std::size_t step =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(every_s / r.period_s)));
  for (std::size_t i0 = start; i0 + hn < end; i0 += step) {
    std::vector<double> h[2];
    predict(r, i0, i0 + hn + 1, kind, run, h);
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
      num += std::isfinite(k.e[a][i]) ? k.e[a][i] * k.e[a][i] : 1e30;
    }
    *out[a] = ratio(num, den);
  }
  return s;
}

bool excited(const Record& r, const std::vector<std::size_t>& events, std::size_t b,
             std::size_t e) {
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
}

}  // namespace

AxisScore free_run_nrmse(const Record& r, std::size_t start, std::size_t end, Predictor kind,
                         const PlantParams* model) {
  const Runner run(r, kind == Predictor::kModel ? model : nullptr, start + 1);
  return free_run_score(r, start, end, kind, run);
}

AxisScore k_step_nrmse(const Record& r, std::size_t start, std::size_t end, double horizon_s,
                       double every_s, Predictor kind, const PlantParams* model) {
  const Runner run(r, kind == Predictor::kModel ? model : nullptr, end);
  return k_step_score(k_step(r, start, end, horizon_s, every_s, kind, run));
}

KStepResidual k_step_residual(const Record& r, double horizon_s, double every_s,
                              const PlantParams& model) {
  const Runner run(r, &model, r.size());
  const KStep k = k_step(r, 0, r.size(), horizon_s, every_s, Predictor::kModel, run);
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

Segment step_window(const Record& r, double length_s) {
  for (std::size_t i = 1; i < r.size(); ++i) {
    if (std::abs(r.v0_v[i]) > 0.5 || std::abs(r.v1_v[i]) > 0.5) {
      const std::size_t n = static_cast<std::size_t>(std::lround(length_s / r.period_s));
      return {i - 1, std::min(r.size(), i - 1 + n)};
    }
  }
  return {};
}

Split validation_split(const Record& r, double fraction) {
  const std::size_t n = r.size();
  std::size_t split = static_cast<std::size_t>(fraction * static_cast<double>(n));
  std::vector<std::size_t> events;
  for (const Segment& s : transient_segments(r)) {
    if (s.begin > 0) events.push_back(s.begin);
  }
  Split out;
  std::ostringstream why;
  why.precision(4);
  why << "the first " << fraction * 100.0 << "% of the time (" << r.t_s[split] << " s)";
  if (!excited(r, events, split, n)) {
    // The record's motion ends before the fraction (a coast-down that stops): the fraction of
    // the span from the first input change to the last motion instead, so both parts hold some
    // of the coast-down. With no motion after the last input change: back to it.
    std::size_t back = 0;
    for (std::size_t ev : events) {
      if (ev < split) back = ev;
    }
    const std::size_t step = std::max<std::size_t>(1, static_cast<std::size_t>(0.1 / r.period_s));
    std::size_t last = split;
    while (last > back + step && !excited(r, events, last, n)) last -= step;
    const std::size_t first = events.empty() ? 0 : events.front();
    std::size_t at = back;
    if (last > back + step && last > first) {
      at = first + static_cast<std::size_t>(fraction * static_cast<double>(last - first));
      at = std::max(at, std::min(back + step, last));
    }
    why << " would leave a validation part without excitation (a static hold): moved back to "
        << (at == back ? "the last input change, " : "the same share of the motion, ") << r.t_s[at]
        << " s";
    split = at;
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
      // Mean square on each side (a changed plant makes the residual larger, not biased: a
      // stiffer pendulum errs both ways). Likelihood ratio of one Gaussian against two, with
      // the samples thinned by the overlap.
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
  // A persistent step in the residual's size: the ratio well above what a scan over a record
  // gives by chance (the maximum of χ²(1) over ~10-100 effective positions stays below ≈ 15).
  best.detected = best.statistic > 40.0;
  return best;
}

std::vector<Unexplained> unexplained(const Record& r, const PlantParams& model, double threshold) {
  std::vector<Unexplained> out;
  const Runner run(r, &model, r.size());
  const KStep k05 = k_step(r, 0, r.size(), 0.5, 0.1, Predictor::kModel, run);
  const AxisScore score = k_step_score(k05);
  for (int a = 0; a < 2; ++a) {
    if (!logged(r, a) || k05.e[a].size() < 20) continue;
    Unexplained u;
    u.record = r.name;
    u.axis = a == 0 ? "pitch" : "yaw";
    u.nrmse = a == 0 ? score.pitch : score.yaw;
    if (!(u.nrmse > threshold)) continue;
    const std::vector<double>& e = k05.e[a];
    std::vector<std::pair<std::string, std::vector<double>>> sig(4);
    sig[0].first = "v0", sig[1].first = "v1", sig[2].first = "pitch", sig[3].first = "yaw";
    for (double t : k05.t0) {
      const std::size_t i = index_of(r, t);
      sig[0].second.push_back(r.v0_v[i]);
      sig[1].second.push_back(r.v1_v[i]);
      sig[2].second.push_back(r.has_angle(0) ? r.pitch_rad[i] : 0.0);
      sig[3].second.push_back(r.has_angle(1) ? r.yaw_rad[i] : 0.0);
    }
    if (!r.has_angle(1)) sig.pop_back();
    if (!r.has_angle(0)) sig.erase(sig.begin() + 2);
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
      const double t0 = k05.t0[i], t1 = t0 + 0.5;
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
    txt << ". No part of the model's library explains it.";
    u.text = txt.str();
    out.push_back(u);
  }
  return out;
}

}  // namespace aero::sysid
