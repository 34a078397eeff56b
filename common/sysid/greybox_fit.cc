#include "aero/sysid/greybox_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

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
  double scale, weight;
};

std::vector<Channel> channels(const std::vector<FitSet>& sets, const FitOptions& o) {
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
      out.push_back({&r, k, std::max(std::sqrt(var), floor), k < 2 ? 1.0 : o.rotor_weight});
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

// Normalised residuals of all channels, appended to `out` (weights included so that each
// channel sums to weight × mean square); per channel its mse and lag-1 n_eff.
void residuals(const GreyBoxParams& p, const std::vector<FitSet>& sets, bool validation,
               const FitOptions& o, std::vector<double>* out, std::vector<double>* mse,
               std::vector<double>* n_eff) {
  const std::vector<Channel> chans = channels(sets, o);
  for (const FitSet& s : sets) {
    const Record& r = *s.record;
    const GreyBoxModel model(p, r.held);
    Trajectory t;
    std::size_t start = 0, end = s.est_end;
    if (validation) {
      start = s.est_end, end = r.size();
      if (end <= start + 1) continue;
      const std::vector<GreyState> own = own_states(model, r, start + 1);
      t = simulate(model, r, start, end, measured_state(r, start, own.back()));
    } else {
      t = simulate(model, r, 0, end, own_states(model, r, 1)[0]);
    }
    const std::size_t stride =
        std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(o.sample_s / r.period_s)));
    for (const Channel& c : chans) {
      if (c.record != &r) continue;
      const auto& y = channel_data(c);
      const auto& h = channel_sim(c, t);
      std::vector<double> e;
      for (std::size_t i = start; i < end; i += stride)
        e.push_back((h[i - start] - y[i]) / c.scale);
      if (e.empty()) continue;
      const double w = std::sqrt(c.weight / static_cast<double>(e.size()));
      double ss = 0.0, lag1 = 0.0;
      for (std::size_t k = 0; k < e.size(); ++k) {
        out->push_back(w * e[k]);
        ss += e[k] * e[k];
        if (k > 0) lag1 += e[k] * e[k - 1];
      }
      if (mse) mse->push_back(ss / static_cast<double>(e.size()));
      if (n_eff) {
        const double rho = ss > 0.0 ? std::clamp(lag1 / ss, 0.0, 0.999) : 0.0;
        n_eff->push_back(std::max(1.0, static_cast<double>(e.size()) * (1.0 - rho) / (1.0 + rho)));
      }
    }
  }
}

}  // namespace

double data_cost(const GreyBoxParams& p, const std::vector<FitSet>& sets, bool validation,
                 const FitOptions& o, std::vector<double>* mse, std::vector<double>* n_eff) {
  std::vector<double> r;
  residuals(p, sets, validation, o, &r, mse, n_eff);
  double j = 0.0;
  for (double v : r) j += v * v;
  return j;
}

FitResult fit_greybox(const GreyBoxParams& start, const std::vector<FitSet>& sets,
                      const FitOptions& o) {
  if (sets.empty()) throw std::invalid_argument("fit_greybox: no records");
  FitResult res;
  res.free = free_params(start);
  const int np = static_cast<int>(res.free.size());
  Eigen::VectorXd prior(np), sd(np), lo(np), hi(np), z(np);
  for (int i = 0; i < np; ++i) {
    const ParamInfo& info = param_info(res.free[i]);
    prior[i] = info.prior, sd[i] = info.prior_sd;
    lo[i] = (info.lo - info.prior) / info.prior_sd, hi[i] = (info.hi - info.prior) / info.prior_sd;
    z[i] = std::clamp((get_param(start, res.free[i]) - prior[i]) / sd[i], lo[i], hi[i]);
  }
  const double sw = std::sqrt(o.prior_weight);
  const auto params_of = [&](const Eigen::VectorXd& zz) {
    GreyBoxParams p = start;
    for (int i = 0; i < np; ++i) set_param(p, res.free[i], prior[i] + sd[i] * zz[i]);
    return p;
  };
  const auto resid = [&](const Eigen::VectorXd& zz) {
    std::vector<double> r;
    residuals(params_of(zz), sets, false, o, &r, nullptr, nullptr);
    Eigen::VectorXd out(static_cast<Eigen::Index>(r.size()) + np);
    for (std::size_t k = 0; k < r.size(); ++k) out[static_cast<Eigen::Index>(k)] = r[k];
    out.tail(np) = sw * zz;
    return out;
  };
  Eigen::VectorXd r = resid(z);
  double cost = r.squaredNorm(), lambda = 1e-2;
  Eigen::MatrixXd jac(r.size(), np);
  const auto jacobian = [&](const Eigen::VectorXd& zz, const Eigen::VectorXd& r0) {
    for (int i = 0; i < np; ++i) {
      // 0.02 σ: wide enough to step over the stick/slip switching of a free run.
      double h = 0.02;
      if (zz[i] + h > hi[i]) h = -h;
      Eigen::VectorXd zp = zz;
      zp[i] += h;
      jac.col(i) = (resid(zp) - r0) / h;
    }
  };
  for (int it = 0; it < o.max_iterations; ++it) {
    jacobian(z, r);
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd g = jac.transpose() * r;
    bool accepted = false;
    for (int tries = 0; tries < 6 && !accepted; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() += lambda * (jtj.diagonal().array() + 1e-9).matrix();
      Eigen::VectorXd zn = z - a.ldlt().solve(g);
      for (int i = 0; i < np; ++i) zn[i] = std::clamp(zn[i], lo[i], hi[i]);
      const Eigen::VectorXd rn = resid(zn);
      const double cn = rn.squaredNorm();
      if (cn < cost) {
        const double gain = (cost - cn) / cost;
        z = zn, r = rn, cost = cn, lambda = std::max(1e-6, lambda / 3.0), accepted = true;
        res.iterations = it + 1;
        if (o.progress) {
          std::ostringstream line;
          line << "  iteration " << it + 1 << ": cost " << cost;
          o.progress(line.str());
        }
        if (gain < 1e-4) it = o.max_iterations;  // converged
      } else {
        lambda *= 5.0;
      }
    }
    if (!accepted) break;
  }
  res.params = params_of(z);
  res.cost = cost;
  res.prior_cost = o.prior_weight * z.squaredNorm();
  std::vector<double> n_eff;
  res.data_cost = data_cost(res.params, sets, false, o, &res.channel_mse, &n_eff);
  for (double n : n_eff) res.n_eff += n;
  // Laplace approximation: each channel's data as n_eff samples of variance mse; in z the
  // prior's precision is 1. H = Σ_c (n_eff,c / (w_c mse_c)) J_cᵀ J_c / n_c-weighted rows ≈
  // scale the data Hessian by the average n_eff / mse (one factor: keeps it short).
  jacobian(z, r);
  const Eigen::Index nd = r.size() - np;
  double mean_mse = 0.0;
  for (double m : res.channel_mse) mean_mse += m;
  mean_mse = std::max(1e-12, mean_mse / std::max<std::size_t>(1, res.channel_mse.size()));
  const double chans = static_cast<double>(std::max<std::size_t>(1, res.channel_mse.size()));
  const Eigen::MatrixXd jd = jac.topRows(nd);
  // Rows are scaled by 1/sqrt(n_c): Σ rows² is the mean square; times n_eff/channels/mse.
  Eigen::MatrixXd h = jd.transpose() * jd * (res.n_eff / chans / mean_mse);
  h.diagonal().array() += 1.0;
  const Eigen::MatrixXd cov = h.ldlt().solve(Eigen::MatrixXd::Identity(np, np));
  res.posterior_sd.resize(np);
  for (int i = 0; i < np; ++i) res.posterior_sd[i] = sd[i] * std::sqrt(std::max(0.0, cov(i, i)));
  return res;
}

}  // namespace aero::sysid
