#include "aero/sysid/fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "aero/sysid/simulate.h"
#include "aero/util/parallel.h"

namespace aero::sysid {
namespace {

struct Channel {
  const Record* record;
  int kind;  // 0 pitch, 1 yaw, 2 rotor0, 3 rotor1
  double scale;
};

const std::vector<double>* channel_column(const Record& r, int kind) {
  if (kind < 2) return logged(r, kind) ? &r.angle(kind) : nullptr;
  return r.has_rotor(kind - 2) ? &r.rotor_rad_s[kind - 2] : nullptr;
}

std::vector<Channel> channels(const Record& r) {
  std::vector<Channel> out;
  for (int k = 0; k < 4; ++k) {
    const std::vector<double>* y = channel_column(r, k);
    if (!y) continue;
    double mean = 0.0, var = 0.0;
    for (double v : *y) mean += v;
    mean /= static_cast<double>(y->size());
    for (double v : *y) var += (v - mean) * (v - mean);
    var /= static_cast<double>(y->size());
    const double floor = k < 2 ? 1e-3 : 1.0;
    out.push_back({&r, k, std::max(std::sqrt(var), floor)});
  }
  return out;
}

const std::vector<double>& channel_sim(int kind, const Trajectory& t) {
  return kind == 0 ? t.pitch : kind == 1 ? t.yaw : t.rotor[kind - 2];
}

// The rotor speeds at the samples `at` (increasing), from the voltages alone: the lag is linear
// and no body state moves it, so each period is exact.
std::vector<ModelState> motor_states(const PlantModel& model, const Record& r,
                                     const std::vector<std::size_t>& at) {
  std::vector<ModelState> out;
  double w[2] = {0.0, 0.0};
  std::size_t i = 0;
  for (std::size_t target : at) {
    for (; i < target; ++i) {
      const InputVector v = delayed_inputs(r, model, i);
      for (int m = 0; m < 2; ++m) {
        const MotorParams& mp = model.params().motor[m];
        if (!mp.lag) continue;
        const double goal = mp.speed_gain_rad_s_v * v[m];
        w[m] = goal + (w[m] - goal) * std::exp(-r.period_s / mp.time_constant_s);
      }
    }
    ModelState s = rest_state(r);
    s[kRotor0] = w[0];
    s[kRotor1] = w[1];
    out.push_back(s);
  }
  return out;
}

// The model's runs over [start, end) sampled every stride: one free run from x_start, or runs
// of `horizon` samples each from the measured state (multiple shooting).
Trajectory runs(const PlantModel& model, const Record& r, std::size_t start, std::size_t end,
                const ModelState& x_start, std::size_t stride, double horizon_s,
                double max_step_s) {
  const std::size_t h =
      horizon_s > 0.0 ? static_cast<std::size_t>(std::lround(horizon_s / r.period_s)) : 0;
  if (h == 0 || end - start <= h) {
    return simulate_sampled(model, r, start, end, x_start, stride, max_step_s);
  }
  // Segment starts on the sampling grid, so the samples kept stay those of one free run.
  const std::size_t step = std::max<std::size_t>(stride, h / stride * stride);
  std::vector<std::size_t> starts;
  for (std::size_t b = start; b < end; b += step) starts.push_back(b);
  const std::vector<ModelState> own = motor_states(model, r, starts);
  Trajectory t;
  for (std::size_t s = 0; s < starts.size(); ++s) {
    const std::size_t b = starts[s], e = std::min(end, b + step);
    const ModelState x0 = b == start ? x_start : measured_state(r, b, own[s]);
    Trajectory part = simulate_sampled(model, r, b, e, x0, stride, max_step_s);
    for (int k = 0; k < 4; ++k) {
      auto& dst = k == 0 ? t.pitch : k == 1 ? t.yaw : t.rotor[k - 2];
      const auto& src = channel_sim(k, part);
      dst.insert(dst.end(), src.begin(), src.end());
    }
  }
  return t;
}

// Normalised residuals (ŷ − y)/s of all channels, one block per channel; begin[c] ..
// begin[c + 1] is channel c's block.
struct Residuals {
  std::vector<double> e;
  std::vector<std::size_t> begin;
  std::vector<ChannelError> err;
};

Residuals residuals(const PlantParams& p, const std::vector<FitSet>& sets, bool validation,
                    const FitOptions& o) {
  Residuals out;
  for (const FitSet& s : sets) {
    const Record& r = *s.record;
    const PlantModel model = record_model(p, r);
    const std::size_t stride =
        std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(o.sample_s / r.period_s)));
    std::size_t start = 0, end = s.est_end;
    Trajectory t;
    if (validation) {
      start = s.est_end, end = r.size();
      if (end <= start + 1) continue;
      ModelState own = rest_state(r);
      simulate_sampled(model, r, 0, start, rest_state(r), start, o.max_step_s, &own);
      t = runs(model, r, start, end, measured_state(r, start, own), stride, s.horizon_s,
               o.max_step_s);
    } else {
      t = runs(model, r, 0, end, rest_state(r), stride, s.horizon_s, o.max_step_s);
    }
    for (const Channel& c : channels(r)) {
      const auto& y = *channel_column(r, c.kind);
      const auto& h = channel_sim(c.kind, t);
      const std::size_t b = out.e.size();
      for (std::size_t i = start, k = 0; i < end && k < h.size(); i += stride, ++k) {
        const double e = (h[k] - y[i]) / c.scale;
        out.e.push_back(std::isfinite(e) ? e : 1e3);
      }
      const std::size_t n = out.e.size() - b;
      if (n == 0) continue;
      double ss = 0.0, lag1 = 0.0;
      for (std::size_t k = b; k < out.e.size(); ++k) {
        ss += out.e[k] * out.e[k];
        if (k > b) lag1 += out.e[k] * out.e[k - 1];
      }
      // Effective independent samples of a free-run residual (AR(1) approximation).
      const double rho = ss > 0.0 ? std::clamp(lag1 / ss, 0.0, 0.999) : 0.0;
      const double n_eff = std::max(1.0, static_cast<double>(n) * (1.0 - rho) / (1.0 + rho));
      out.begin.push_back(b);
      out.err.push_back({&r, c.kind, std::max(ss / static_cast<double>(n), 1e-14), n_eff});
    }
  }
  out.begin.push_back(out.e.size());
  return out;
}

Eigen::Map<const Eigen::VectorXd> as_vector(const Residuals& r) {
  return Eigen::Map<const Eigen::VectorXd>(r.e.data(), static_cast<Eigen::Index>(r.e.size()));
}

// The model is for predicting the angles; the rotor speeds only help to pin the rotor's
// values. Their first-order lag cannot follow the S-shaped spin-up, so their residual is
// structure, not noise, and at n_c / mse_c it would outweigh all angles together and bend
// the thrust's timing to the speed curve. So a rotor channel weighs at most as much as the
// mean angle channel (at the model the errors are of).
std::vector<double> capped(const std::vector<ChannelError>& e, std::vector<double> n_eff) {
  double angle_w = 0.0;
  int angles = 0;
  for (std::size_t c = 0; c < e.size(); ++c) {
    if (e[c].kind < 2) angle_w += n_eff[c] / e[c].mse, ++angles;
  }
  if (angles == 0) return n_eff;
  angle_w /= angles;
  for (std::size_t c = 0; c < e.size(); ++c) {
    if (e[c].kind >= 2) n_eff[c] = std::min(n_eff[c], angle_w * e[c].mse);
  }
  return n_eff;
}

}  // namespace

std::vector<double> fit_weights(const std::vector<ChannelError>& e) {
  return capped(e, n_eff_of(e));
}

std::vector<ChannelError> channel_errors(const PlantParams& p, const std::vector<FitSet>& sets,
                                         bool validation, const FitOptions& o) {
  return residuals(p, sets, validation, o).err;
}

double angle_cost(const std::vector<ChannelError>& e) {
  double s = 0.0;
  for (const ChannelError& c : e) {
    if (c.kind < 2) s += c.mse;
  }
  return s;
}

double quantisation_floor(const std::vector<FitSet>& sets) {
  double floor = 0.0;
  for (const FitSet& s : sets) {
    const Record& r = *s.record;
    if (s.est_end + 1 >= r.size()) continue;
    for (const Channel& c : channels(r)) {
      if (c.kind >= 2) continue;
      const CountGrid g = count_grid(r.angle(c.kind));
      const double counts = g.on_grid ? g.counts_per_rev : (c.kind == 0 ? 2048.0 : 4096.0);
      const double q = 2.0 * kPi / counts;
      floor += q * q / 12.0 / (c.scale * c.scale);
    }
  }
  return floor;
}

double neg2ll(const std::vector<ChannelError>& e, const std::vector<double>& n_eff) {
  if (n_eff.size() != e.size()) throw std::invalid_argument("neg2ll: channel count differs");
  double s = 0.0;
  for (std::size_t i = 0; i < e.size(); ++i) s += n_eff[i] * std::log(e[i].mse);
  return s;
}

std::vector<double> n_eff_of(const std::vector<ChannelError>& e) {
  std::vector<double> n;
  for (const ChannelError& c : e) n.push_back(c.n_eff);
  return n;
}

FitResult fit_model(const PlantParams& start, const PlantParams& declared,
                    const std::vector<FitSet>& sets, const FitOptions& o,
                    const std::vector<double>& n_eff_in) {
  if (sets.empty()) throw std::invalid_argument("fit_model: no records");
  FitResult res;
  res.free = fit_params(start, declared);
  std::vector<const FitParam*> moving;
  for (const FitParam& q : res.free) {
    if (std::find(o.fixed.begin(), o.fixed.end(), q.name) == o.fixed.end()) moving.push_back(&q);
  }
  const int np = static_cast<int>(moving.size());
  Eigen::VectorXd prior(np), sd(np), lo(np), hi(np), z(np);
  for (int i = 0; i < np; ++i) {
    const FitParam& q = *moving[i];
    prior[i] = q.prior, sd[i] = q.prior_sd;
    lo[i] = (q.lo - q.prior) / q.prior_sd, hi[i] = (q.hi - q.prior) / q.prior_sd;
    z[i] = std::clamp((q.get(start) - prior[i]) / sd[i], lo[i], hi[i]);
  }
  const auto params_of = [&](const Eigen::VectorXd& zz) {
    PlantParams p = start;
    for (int i = 0; i < np; ++i) moving[i]->set(p, prior[i] + sd[i] * zz[i]);
    return p;
  };
  const auto eval = [&](const Eigen::VectorXd& zz) {
    return residuals(params_of(zz), sets, false, o);
  };
  Residuals cur = eval(z);
  const std::size_t nc = cur.err.size();
  std::vector<double> n_eff = n_eff_in;
  if (n_eff.empty()) n_eff = n_eff_of(cur.err);
  if (n_eff.size() != nc) throw std::invalid_argument("fit_model: n_eff per channel differs");
  if (!o.weights_given) n_eff = capped(cur.err, n_eff);
  const auto objective = [&](const Residuals& r, const Eigen::VectorXd& zz) {
    return 0.5 * neg2ll(r.err, n_eff) + 0.5 * zz.squaredNorm();
  };
  // Rows of channel c scaled by sqrt(n_c / (N_c mse_c)) at the current point: then ½‖r_w‖² has
  // the gradient of ½ Σ n_c ln mse_c there, and J_wᵀJ_w is its Gauss-Newton Hessian (the
  // weights follow the fit: iteratively reweighted).
  const auto row_weights = [&](const Residuals& r) {
    Eigen::VectorXd w(static_cast<Eigen::Index>(r.e.size()));
    for (std::size_t c = 0; c < nc; ++c) {
      const double n = static_cast<double>(r.begin[c + 1] - r.begin[c]);
      w.segment(static_cast<Eigen::Index>(r.begin[c]),
                static_cast<Eigen::Index>(r.begin[c + 1] - r.begin[c]))
          .setConstant(std::sqrt(n_eff[c] / (n * r.err[c].mse)));
    }
    return w;
  };
  double cost = objective(cur, z), lambda = 1e-2;
  Eigen::MatrixXd jac(static_cast<Eigen::Index>(cur.e.size()), np);
  const auto jacobian = [&](const Eigen::VectorXd& zz, const Residuals& r0) {
    const Eigen::VectorXd e0 = as_vector(r0);
    const auto column = [&](int i) {
      // 0.02 σ: wide enough to step over the stick/slip switching of a free run.
      double h = 0.02;
      if (zz[i] + h > hi[i]) h = -h;
      Eigen::VectorXd zp = zz;
      zp[i] += h;
      const Residuals rp = eval(zp);
      jac.col(i) = (as_vector(rp) - e0) / h;
    };
    // The columns are independent runs: one per thread (the same numbers either way).
    util::parallel_for(np, util::cores(), column);
  };
  for (int it = 0; it < o.max_iterations && np > 0; ++it) {
    jacobian(z, cur);
    const Eigen::VectorXd w = row_weights(cur);
    const Eigen::MatrixXd jw = w.asDiagonal() * jac;
    Eigen::MatrixXd jtj = jw.transpose() * jw;
    jtj.diagonal().array() += 1.0;  // the prior's ½‖z‖²
    const Eigen::VectorXd g = jw.transpose() * w.cwiseProduct(as_vector(cur)) + z;
    bool accepted = false;
    for (int tries = 0; tries < 6 && !accepted; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() += lambda * (jtj.diagonal().array() + 1e-9).matrix();
      Eigen::VectorXd zn = z - a.ldlt().solve(g);
      for (int i = 0; i < np; ++i) zn[i] = std::clamp(zn[i], lo[i], hi[i]);
      Residuals rn = eval(zn);
      const double cn = objective(rn, zn);
      if (cn < cost) {
        const double gain = cost - cn;
        z = zn, cur = std::move(rn), cost = cn, lambda = std::max(1e-6, lambda / 3.0);
        accepted = true;
        res.iterations = it + 1;
        if (o.progress) {
          std::ostringstream line;
          line << "  iteration " << it + 1 << ": cost " << cost;
          o.progress(line.str());
        }
        // Converged: L is a log-likelihood, so a gain of 0.01 is 1% in likelihood.
        if (gain < 1e-2) it = o.max_iterations;
      } else {
        lambda *= 5.0;
      }
    }
    if (!accepted) break;
  }
  res.params = params_of(z);
  res.cost = cost;
  res.prior_cost = 0.5 * z.squaredNorm();
  res.data_cost = cost - res.prior_cost;
  res.channel_n_eff = n_eff;
  for (const ChannelError& c : cur.err) res.channel_mse.push_back(c.mse);
  for (double n : n_eff) res.n_eff += n;
  // Laplace approximation: the covariance of z is the inverse Hessian of L. Fixed (or not
  // computed): the prior's σ, i.e. not identified.
  for (const FitParam& q : res.free) res.posterior_sd.push_back(q.prior_sd);
  if (np > 0 && o.posterior) {
    jacobian(z, cur);
    const Eigen::VectorXd w = row_weights(cur);
    const Eigen::MatrixXd jw = w.asDiagonal() * jac;
    Eigen::MatrixXd h = jw.transpose() * jw;
    h.diagonal().array() += 1.0;
    const Eigen::MatrixXd cov = h.ldlt().solve(Eigen::MatrixXd::Identity(np, np));
    for (int i = 0; i < np; ++i) {
      const auto at = static_cast<std::size_t>(moving[i] - res.free.data());
      res.posterior_sd[at] = sd[i] * std::sqrt(std::max(0.0, cov(i, i)));
    }
  }
  return res;
}

}  // namespace aero::sysid
