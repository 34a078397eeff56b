#include "aero/sysid/greybox_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "aero/sysid/statistics.h"

namespace aero::sysid {

double delayed_input(const Record& r, int motor, std::size_t i, int delay) {
  if (i < static_cast<std::size_t>(delay)) return 0.0;
  return (motor == 0 ? r.v0_v : r.v1_v)[i - static_cast<std::size_t>(delay)];
}

int substeps_for(double period_s) {
  return std::max(1, static_cast<int>(std::ceil(period_s / 0.002 - 1e-9)));
}

namespace {

GreyState rest_state(const Record& r) {
  GreyState x = GreyState::Zero();
  if (r.has_angle(0) && !r.held.pitch) x[kGPitch] = r.pitch_rad[0];
  if (r.has_angle(1) && !r.held.yaw) x[kGYaw] = r.yaw_rad[0];
  return x;
}

}  // namespace

std::vector<GreyState> own_states(const GreyBoxModel& model, const Record& r, std::size_t end) {
  std::vector<GreyState> out;
  out.reserve(end);
  const int sub = substeps_for(r.period_s);
  const auto& p = model.params();
  GreyState x = rest_state(r);
  for (std::size_t i = 0; i < end; ++i) {
    out.push_back(x);
    x = model.advance(x, delayed_input(r, 0, i, p.rotor[0].delay_periods),
                      delayed_input(r, 1, i, p.rotor[1].delay_periods), r.period_s, sub);
  }
  return out;
}

Trajectory simulate(const GreyBoxModel& model, const Record& r, std::size_t start, std::size_t end,
                    const GreyState& x0) {
  Trajectory t;
  const std::size_t n = end > start ? end - start : 0;
  t.pitch.reserve(n), t.yaw.reserve(n), t.rotor[0].reserve(n), t.rotor[1].reserve(n);
  const int sub = substeps_for(r.period_s);
  const auto& p = model.params();
  GreyState x = x0;
  for (std::size_t i = start; i < end; ++i) {
    const double v0 = delayed_input(r, 0, i, p.rotor[0].delay_periods);
    const double v1 = delayed_input(r, 1, i, p.rotor[1].delay_periods);
    t.pitch.push_back(x[kGPitch]);
    t.yaw.push_back(x[kGYaw]);
    t.rotor[0].push_back(model.rotor_speed(x, 0, v0));
    t.rotor[1].push_back(model.rotor_speed(x, 1, v1));
    x = model.advance(x, v0, v1, r.period_s, sub);
  }
  return t;
}

Trajectory simulate_sampled(const GreyBoxModel& model, const Record& r, std::size_t start,
                            std::size_t end, const GreyState& x0, std::size_t stride,
                            double max_step_s, GreyState* x_end) {
  Trajectory t;
  stride = std::max<std::size_t>(1, stride);
  const std::size_t n = end > start ? (end - start + stride - 1) / stride : 0;
  t.pitch.reserve(n), t.yaw.reserve(n), t.rotor[0].reserve(n), t.rotor[1].reserve(n);
  const auto& p = model.params();
  const int d0 = p.rotor[0].delay_periods, d1 = p.rotor[1].delay_periods;
  // Periods per step where the input is constant, and RK4 steps per such block.
  const std::size_t max_block =
      static_cast<std::size_t>(std::max(1.0, std::floor(max_step_s / r.period_s + 1e-9)));
  const double step_s = std::max(max_step_s, 0.002);
  GreyState x = x0;
  std::size_t next_out = start;
  for (std::size_t i = start; i < end;) {
    const double v0 = delayed_input(r, 0, i, d0), v1 = delayed_input(r, 1, i, d1);
    if (i == next_out) {
      t.pitch.push_back(x[kGPitch]);
      t.yaw.push_back(x[kGYaw]);
      t.rotor[0].push_back(model.rotor_speed(x, 0, v0));
      t.rotor[1].push_back(model.rotor_speed(x, 1, v1));
      next_out += stride;
    }
    std::size_t len = 1;
    const std::size_t limit = std::min({max_block, end - i, next_out - i});
    while (len < limit && delayed_input(r, 0, i + len, d0) == v0 &&
           delayed_input(r, 1, i + len, d1) == v1)
      ++len;
    const double dt = static_cast<double>(len) * r.period_s;
    const int sub = std::max(1, static_cast<int>(std::ceil(dt / step_s - 1e-9)));
    x = model.advance(x, v0, v1, dt, sub);
    i += len;
  }
  if (x_end) *x_end = x;
  return t;
}

GreyState measured_state(const Record& r, std::size_t i, const GreyState& own) {
  GreyState x = own;
  const int m = std::max(3, static_cast<int>(std::lround(0.1 / r.period_s)));
  const std::size_t n = r.size();
  for (int a = 0; a < 2; ++a) {
    if (!r.has_angle(a) || (a == 0 ? r.held.pitch : r.held.yaw)) continue;
    const std::size_t c = std::clamp<std::size_t>(i, static_cast<std::size_t>(m),
                                                  n - 1 - static_cast<std::size_t>(m));
    const SgResult sg = savitzky_golay(r.angle(a), m, r.period_s, {c});
    // Centre moved off i near the ends: extrapolate the cubic's value with its slope.
    const double dt = (static_cast<double>(i) - static_cast<double>(c)) * r.period_s;
    x[a == 0 ? kGPitch : kGYaw] = sg.value[0] + sg.d1[0] * dt;
    x[a == 0 ? kGPitchRate : kGYawRate] = sg.d1[0];
  }
  for (int k = 0; k < 2; ++k) {
    if (r.has_rotor(k)) x[kGRotor0 + k] = r.rotor_rad_s[k][i];
  }
  return x;
}

namespace {

struct Channel {
  const Record* record;
  int kind;  // 0 pitch, 1 yaw, 2 rotor0, 3 rotor1
  double scale;
};

std::vector<Channel> channels(const std::vector<FitSet>& sets) {
  std::vector<Channel> out;
  for (const FitSet& s : sets) {
    const Record& r = *s.record;
    for (int k = 0; k < 4; ++k) {
      const std::vector<double>* y = nullptr;
      if (k < 2 && r.has_angle(k) && !(k == 0 ? r.held.pitch : r.held.yaw)) y = &r.angle(k);
      if (k >= 2 && r.has_rotor(k - 2)) y = &r.rotor_rad_s[k - 2];
      if (!y) continue;
      double mean = 0.0, var = 0.0;
      for (double v : *y) mean += v;
      mean /= static_cast<double>(y->size());
      for (double v : *y) var += (v - mean) * (v - mean);
      var /= static_cast<double>(y->size());
      const double floor = k < 2 ? 1e-3 : 1.0;
      out.push_back({&r, k, std::max(std::sqrt(var), floor)});
    }
  }
  return out;
}

const std::vector<double>& channel_data(const Channel& c) {
  return c.kind < 2 ? c.record->angle(c.kind) : c.record->rotor_rad_s[c.kind - 2];
}

const std::vector<double>& channel_sim(const Channel& c, const Trajectory& t) {
  return c.kind == 0 ? t.pitch : c.kind == 1 ? t.yaw : t.rotor[c.kind - 2];
}

// Normalised residuals (ŷ − y)/s of all channels, one block per channel in the order of
// channels(); begin[c] .. begin[c + 1] is channel c's block.
struct Residuals {
  std::vector<double> e;
  std::vector<std::size_t> begin;
  std::vector<ChannelError> err;
};

Residuals residuals(const GreyBoxParams& p, const std::vector<FitSet>& sets, bool validation,
                    const FitOptions& o) {
  Residuals out;
  const std::vector<Channel> chans = channels(sets);
  for (const FitSet& s : sets) {
    const Record& r = *s.record;
    const GreyBoxModel model(p, r.held);
    Trajectory t;
    std::size_t start = 0, end = s.est_end;
    const std::size_t stride =
        std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(o.sample_s / r.period_s)));
    if (validation) {
      start = s.est_end, end = r.size();
      if (end <= start + 1) continue;
      GreyState own = rest_state(r);
      simulate_sampled(model, r, 0, start, rest_state(r), start, o.max_step_s, &own);
      t = simulate_sampled(model, r, start, end, measured_state(r, start, own), stride,
                           o.max_step_s);
    } else {
      t = simulate_sampled(model, r, 0, end, rest_state(r), stride, o.max_step_s);
    }
    for (const Channel& c : chans) {
      if (c.record != &r) continue;
      const auto& y = channel_data(c);
      const auto& h = channel_sim(c, t);
      const std::size_t b = out.e.size();
      for (std::size_t i = start, k = 0; i < end; i += stride, ++k)
        out.e.push_back((h[k] - y[i]) / c.scale);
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

}  // namespace

std::vector<ChannelError> channel_errors(const GreyBoxParams& p, const std::vector<FitSet>& sets,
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

double neg2ll(const std::vector<ChannelError>& e, const std::vector<double>& n_eff) {
  if (n_eff.size() != e.size()) throw std::invalid_argument("neg2ll: channel count differs");
  double s = 0.0;
  for (std::size_t i = 0; i < e.size(); ++i) s += n_eff[i] * std::log(e[i].mse);
  return s;
}

FitResult fit_greybox(const GreyBoxParams& start, const std::vector<FitSet>& sets,
                      const FitOptions& o, const std::vector<double>& n_eff_in) {
  if (sets.empty()) throw std::invalid_argument("fit_greybox: no records");
  FitResult res;
  res.free = free_params(start);
  std::vector<Param> moving;
  for (Param q : res.free) {
    if (std::find(o.fixed.begin(), o.fixed.end(), q) == o.fixed.end()) moving.push_back(q);
  }
  const int np = static_cast<int>(moving.size());
  Eigen::VectorXd prior(np), sd(np), lo(np), hi(np), z(np);
  for (int i = 0; i < np; ++i) {
    const ParamInfo& info = param_info(moving[i]);
    prior[i] = info.prior, sd[i] = info.prior_sd;
    lo[i] = (info.lo - info.prior) / info.prior_sd, hi[i] = (info.hi - info.prior) / info.prior_sd;
    z[i] = std::clamp((get_param(start, moving[i]) - prior[i]) / sd[i], lo[i], hi[i]);
  }
  const auto params_of = [&](const Eigen::VectorXd& zz) {
    GreyBoxParams p = start;
    for (int i = 0; i < np; ++i) set_param(p, moving[i], prior[i] + sd[i] * zz[i]);
    return p;
  };
  const auto eval = [&](const Eigen::VectorXd& zz) {
    return residuals(params_of(zz), sets, false, o);
  };
  Residuals cur = eval(z);
  const std::size_t nc = cur.err.size();
  std::vector<double> n_eff = n_eff_in;
  if (n_eff.empty()) {
    for (const ChannelError& c : cur.err) n_eff.push_back(c.n_eff);
  }
  if (n_eff.size() != nc) throw std::invalid_argument("fit_greybox: n_eff per channel differs");
  // The model is for predicting the angles; the rotor speeds only help to pin the rotor's
  // values. Their first-order lag cannot follow the S-shaped spin-up, so their residual
  // is structure, not noise, and at n_c / mse_c it would outweigh all angles together and
  // bend the thrust's timing to the speed curve. So a rotor channel weighs at most as
  // much as the mean angle channel (at the start of the fit).
  double angle_w = 0.0;
  int angles = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    if (cur.err[c].kind < 2) angle_w += n_eff[c] / cur.err[c].mse, ++angles;
  }
  if (angles > 0) {
    angle_w /= angles;
    for (std::size_t c = 0; c < nc; ++c) {
      if (cur.err[c].kind >= 2) n_eff[c] = std::min(n_eff[c], angle_w * cur.err[c].mse);
    }
  }
  const auto objective = [&](const Residuals& r, const Eigen::VectorXd& zz) {
    return 0.5 * neg2ll(r.err, n_eff) + 0.5 * zz.squaredNorm();
  };
  // Rows of channel c scaled by sqrt(n_c / (N_c mse_c)) at the current point: then
  // ½‖r_w‖² has the gradient of ½ Σ n_c ln mse_c there, and J_wᵀJ_w is its Gauss-Newton
  // Hessian (the weights follow the fit: iteratively reweighted).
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
  const auto as_vector = [](const Residuals& r) {
    return Eigen::Map<const Eigen::VectorXd>(r.e.data(), static_cast<Eigen::Index>(r.e.size()));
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
    // The columns are independent free runs: one per thread (the same numbers either way).
    const int threads = std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, np);
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) {
      pool.emplace_back([&, t] {
        for (int i = t; i < np; i += threads) column(i);
      });
    }
    for (int i = 0; i < np; i += threads) column(i);
    for (std::thread& th : pool) th.join();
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
  // Laplace approximation: the covariance of z is the inverse Hessian of L.
  // Fixed (or not computed): the prior's σ, i.e. not identified.
  for (Param q : res.free) res.posterior_sd.push_back(param_info(q).prior_sd);
  if (np > 0 && o.posterior) {
    jacobian(z, cur);
    const Eigen::VectorXd w = row_weights(cur);
    const Eigen::MatrixXd jw = w.asDiagonal() * jac;
    Eigen::MatrixXd h = jw.transpose() * jw;
    h.diagonal().array() += 1.0;
    const Eigen::MatrixXd cov = h.ldlt().solve(Eigen::MatrixXd::Identity(np, np));
    for (int i = 0; i < np; ++i) {
      const auto at = std::find(res.free.begin(), res.free.end(), moving[i]) - res.free.begin();
      res.posterior_sd[static_cast<std::size_t>(at)] = sd[i] * std::sqrt(std::max(0.0, cov(i, i)));
    }
  }
  return res;
}

}  // namespace aero::sysid
