#include "aero/sysid/equation_error.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <thread>

#include "aero/sysid/metrics.h"
#include "aero/sysid/simulate.h"
#include "aero/sysid/statistics.h"
#include "aero/util/parallel.h"

namespace aero::sysid {
namespace {

// Candidates that act on one joint name it; a motor's act on both axes.
bool affects(const Candidate& c, int axis) {
  const bool pitch = c.label.size() > 6 && c.label.compare(c.label.size() - 6, 6, " pitch") == 0;
  const bool yaw = c.label.size() > 4 && c.label.compare(c.label.size() - 4, 4, " yaw") == 0;
  if (!pitch && !yaw) return true;
  return axis == 0 ? pitch : yaw;
}

// Where a shape value's cost is searched before its fit (the ranges a rig can have).
struct ShapeGrid {
  double lo, hi;
  bool log;
  int points;
};
const ShapeGrid* shape_grid(const std::string& label) {
  static const std::map<std::string, ShapeGrid> kGrids = {
      {"dead_zone", {0.05, 6.0, false, 21}},
      {"quadratic_thrust", {-0.02, 0.1, false, 21}},
      {"thrust_asymmetry", {0.1, 2.5, false, 21}},
      {"motor_lag", {0.004, 0.4, true, 21}},
      {"yaw_inertia_pitch", {-2.0, 4.0, false, 21}}};
  const auto it = kGrids.find(label.substr(0, label.find(' ')));
  return it == kGrids.end() ? nullptr : &it->second;
}

}  // namespace

EquationError::EquationError(const std::vector<FitSet>& sets, double window_s) {
  for (const FitSet& s : sets) {
    const Record& r = *s.record;
    if (!logged(r, 0) || !logged(r, 1) || !r.has_inputs()) continue;
    Prepared d;
    d.record = &r;
    d.est_end = s.est_end;
    const double T = r.period_s;
    d.m = std::max(3, static_cast<int>(std::lround(0.5 * window_s / T)));
    const std::size_t n = r.size(), w = 2 * static_cast<std::size_t>(d.m) + 1;
    if (n < 40 * w) {
      throw std::invalid_argument(r.name + ": " + std::to_string(n) +
                                  " samples are too few for a " + fmt(window_s) +
                                  " s window (need at least 40 windows)");
    }
    // Windows that touch the pitch stop are left out: the stop is not a part to fit.
    const double stop_rad = 0.95 * 60.0 * kPi / 180.0;
    std::vector<std::size_t> est, val;
    for (std::size_t c = d.m + 1; c + d.m + 1 < n; c += w) {
      bool on_stop = false;
      for (std::size_t i = c - d.m; i <= c + d.m && !on_stop; ++i) {
        on_stop = std::abs(r.pitch_rad[i]) >= stop_rad;
      }
      if (on_stop) continue;
      (c + d.m < s.est_end ? est : val).push_back(c);
    }
    d.n_est = est.size();
    d.centres = est;
    d.centres.insert(d.centres.end(), val.begin(), val.end());
    d.g = sg_acceleration_kernel(d.m);
    // The state at every sample: lightly smoothed angles and their rates (the logged rates
    // where there are: a gyro's are better than an encoder's difference).
    const int ms = std::max(2, static_cast<int>(std::lround(0.025 / T)));
    std::vector<std::size_t> all(n);
    for (std::size_t i = 0; i < n; ++i) all[i] = std::clamp<std::size_t>(i, ms, n - 1 - ms);
    for (int a = 0; a < 2; ++a) {
      const auto& y = r.angle(a);
      const SgResult sg = savitzky_golay(y, ms, T, all);
      d.th[a] = sg.value;
      const auto& rates = a == 0 ? r.pitch_rate_rad_s : r.yaw_rate_rad_s;
      d.w[a] = rates.size() == n ? rates : sg.d1;
      std::vector<double> d2(n, 0.0);
      for (std::size_t i = 1; i + 1 < n; ++i) d2[i] = (y[i + 1] - 2.0 * y[i] + y[i - 1]) / (T * T);
      d.acc[a] = filter_at(d2, d.g, d.centres);
    }
    data_.push_back(std::move(d));
  }
  if (data_.empty()) {
    throw std::invalid_argument(
        "the equation-error search needs a record that logs both angles with no joint held");
  }
}

void EquationError::model_acc(const Prepared& d, const PlantParams& p,
                              std::vector<double> out[2]) const {
  const Record& r = *d.record;
  const PlantModel model = record_model(p, r);
  const std::size_t n = r.size();
  const std::size_t last =
      d.centres.empty() ? 0 : *std::max_element(d.centres.begin(), d.centres.end()) + d.m + 1;
  std::vector<double> a[2] = {std::vector<double>(std::min(n, last + 1), 0.0),
                              std::vector<double>(std::min(n, last + 1), 0.0)};
  double w[2] = {0.0, 0.0};
  InputVector prev = InputVector::Zero();
  for (std::size_t i = 0; i < a[0].size(); ++i) {
    const InputVector v = delayed_inputs(r, model, i);
    ModelState s;
    s << d.th[0][i], d.th[1][i], d.w[0][i], d.w[1][i], w[0], w[1];
    const ModelState f0 = model.derivative(s, prev), f1 = model.derivative(s, v);
    a[0][i] = 0.5 * (f0[kPitchRate] + f1[kPitchRate]);
    a[1][i] = 0.5 * (f0[kYawRate] + f1[kYawRate]);
    // The rotor speeds through the period (the lag is linear in the held voltage).
    for (int m = 0; m < 2; ++m) {
      const MotorParams& mp = p.motor[m];
      if (!mp.lag) continue;
      const double goal = mp.speed_gain_rad_s_v * v[m];
      w[m] = goal + (w[m] - goal) * std::exp(-r.period_s / mp.time_constant_s);
    }
    prev = v;
  }
  for (int k = 0; k < 2; ++k) out[k] = filter_at(a[k], d.g, d.centres);
}

std::vector<double> EquationError::residual(const PlantParams& p, bool estimation) const {
  std::vector<double> e;
  for (const Prepared& d : data_) {
    std::vector<double> h[2];
    model_acc(d, p, h);
    const std::size_t b = estimation ? 0 : d.n_est, end = estimation ? d.n_est : d.centres.size();
    for (int a = 0; a < 2; ++a) {
      for (std::size_t k = b; k < end; ++k) {
        const double v = (d.acc[a][k] - h[a][k]) / sigma_[a];
        e.push_back(std::isfinite(v) ? v : 1e6);
      }
    }
  }
  return e;
}

EquationError::Cost EquationError::cost(const PlantParams& p) const {
  Cost c;
  for (const Prepared& d : data_) {
    std::vector<double> h[2];
    model_acc(d, p, h);
    for (int a = 0; a < 2; ++a) {
      for (std::size_t k = 0; k < d.n_est; ++k) {
        const double e = d.acc[a][k] - h[a][k];
        c.rss[a] += std::isfinite(e) ? e * e : 1e12;
      }
      c.n[a] += static_cast<int>(d.n_est);
    }
  }
  return c;
}

PlantParams EquationError::fit(const PlantParams& start, const PlantParams& declared,
                               int iterations) const {
  const std::vector<FitParam> free = fit_params(start, declared);
  const int np = static_cast<int>(free.size());
  if (np == 0) return start;
  Eigen::VectorXd z(np), lo(np), hi(np);
  for (int i = 0; i < np; ++i) {
    z[i] = free[i].get(start) / free[i].prior_sd;
    lo[i] = free[i].lo / free[i].prior_sd, hi[i] = free[i].hi / free[i].prior_sd;
  }
  const auto params_of = [&](const Eigen::VectorXd& zz) {
    PlantParams p = start;
    for (int i = 0; i < np; ++i) free[i].set(p, std::clamp(zz[i], lo[i], hi[i]) * free[i].prior_sd);
    return p;
  };
  const auto res = [&](const Eigen::VectorXd& zz) {
    const std::vector<double> e = residual(params_of(zz), true);
    return Eigen::VectorXd(
        Eigen::Map<const Eigen::VectorXd>(e.data(), static_cast<Eigen::Index>(e.size())));
  };
  Eigen::VectorXd r = res(z);
  double cost = r.squaredNorm(), lambda = 1e-3;
  Eigen::MatrixXd jac(r.size(), np);
  for (int it = 0; it < iterations; ++it) {
    const auto column = [&](int i) {
      const double h = 1e-4 * std::max(1.0, std::abs(z[i]));
      Eigen::VectorXd zp = z;
      zp[i] += (zp[i] + h > hi[i]) ? -h : h;
      jac.col(i) = (res(zp) - r) / (zp[i] - z[i]);
    };
    util::parallel_for(np, util::cores(), column);
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd g = jac.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 6 && !improved; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() += lambda * (jtj.diagonal().array() + 1e-12).matrix();
      Eigen::VectorXd zn = z - a.ldlt().solve(g);
      for (int i = 0; i < np; ++i) zn[i] = std::clamp(zn[i], lo[i], hi[i]);
      const Eigen::VectorXd rn = res(zn);
      if (rn.squaredNorm() < cost) {
        const double gain = cost - rn.squaredNorm();
        z = zn, r = rn, cost = rn.squaredNorm(), lambda = std::max(1e-9, lambda / 10.0);
        improved = true;
        if (gain < 1e-9 * cost) it = iterations;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return params_of(z);
}

std::vector<EeScore> EquationError::screen(const PlantParams& current, const PlantParams& declared,
                                           const std::vector<Candidate>& library,
                                           const std::vector<std::size_t>& order, int max_delay,
                                           int n_candidates, double alpha) {
  // Each axis weighs by its own residual: the current structure's equation-error fit.
  sigma_[0] = sigma_[1] = 1.0;
  const PlantParams base = fit(current, declared, 6);
  const Cost c0 = cost(base);
  for (int a = 0; a < 2; ++a) {
    sigma_[a] = std::sqrt(std::max(c0.rss[a] / std::max(1, c0.n[a]), 1e-300));
  }
  const int k_base = static_cast<int>(fit_params(base, declared).size());
  const double period_s = data_.front().record->period_s;
  std::vector<EeScore> out;
  for (std::size_t i : order) {
    const Candidate& cand = library[i];
    PlantParams start = base;
    cand.turn_on(start);
    const int q = std::max(1, static_cast<int>(fit_params(start, declared).size()) - k_base);
    if (cand.delay) {
      double best = INFINITY;
      int best_d = 1;
      for (int d = 1; d <= max_delay; ++d) {
        start.motor[cand.motor].delay_s = d * period_s;
        const Cost c = cost(start);
        const double j = c.rss[0] / (sigma_[0] * sigma_[0]) + c.rss[1] / (sigma_[1] * sigma_[1]);
        if (j < best) best = j, best_d = d;
      }
      start.motor[cand.motor].delay_s = best_d * period_s;
    } else if (const ShapeGrid* g = shape_grid(cand.label)) {
      // A grid over a shape value (a dead zone, a lag, an exponent, a curvature, an asymmetry):
      // its equation-error cost is not convex there, and the fit starts from the best point.
      const std::vector<FitParam> fp = fit_params(start, declared);
      for (const FitParam& f : fp) {
        if (f.part != cand.label) continue;
        double best = INFINITY, best_v = f.get(start);
        for (int k = 0; k < g->points; ++k) {
          const double u = static_cast<double>(k) / (g->points - 1);
          const double v =
              g->log ? g->lo * std::pow(g->hi / g->lo, u) : g->lo + u * (g->hi - g->lo);
          PlantParams t = start;
          f.set(t, v);
          const Cost c = cost(t);
          const double j = c.rss[0] / (sigma_[0] * sigma_[0]) + c.rss[1] / (sigma_[1] * sigma_[1]);
          if (j < best) best = j, best_v = v;
        }
        f.set(start, best_v);
        break;
      }
    }
    EeScore s;
    s.candidate = i;
    s.params = fit(start, declared, 6);
    const Cost c1 = cost(s.params);
    double j0 = 0.0, j1 = 0.0;
    int n = 0;
    for (int a = 0; a < 2; ++a) {
      if (!affects(cand, a)) continue;
      j0 += c0.rss[a] / (sigma_[a] * sigma_[a]);
      j1 += c1.rss[a] / (sigma_[a] * sigma_[a]);
      n += c1.n[a];
    }
    const int k = k_base;
    s.explained = j0 > 0.0 ? (j0 - j1) / j0 : 0.0;
    s.delta_j = j0 - j1;
    s.f = j1 > 0.0 ? ((j0 - j1) / q) / (j1 / std::max(1, n - k - q)) : 0.0;
    s.p = s.f > 0.0 ? f_test_p_value(s.f, q, std::max(1, n - k - q)) : 1.0;
    s.delta_bic =
        j0 > 0.0 && j1 > 0.0 ? n * std::log(j1 / j0) + q * std::log(static_cast<double>(n)) : 0.0;
    s.significant = s.p < alpha / std::max(1, n_candidates) && s.delta_bic < 0.0 && j1 < j0;
    s.why = "explains " + fmt(100.0 * s.explained) + "% (F = " + fmt(s.f) + ", p = " + fmt(s.p) +
            ", ΔBIC " + fmt(s.delta_bic) + ")" + (s.significant ? "" : ": not significant");
    out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end(),
            [](const EeScore& a, const EeScore& b) { return a.delta_j > b.delta_j; });
  return out;
}

}  // namespace aero::sysid
