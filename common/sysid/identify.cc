#include "aero/sysid/identify.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "aero/config/plant_loader.h"
#include "aero/model/integrator.h"
#include "aero/sim/closed_loop.h"

namespace aero::sysid {
namespace {

// One effect in the structure being fitted; `shape` is its nonlinear parameter.
struct Term {
  std::string name, axis;
  double shape = 0.0;
  bool declared = false;
};
using Structure = std::vector<Term>;

bool has_shape(const std::string& n) {
  return n == "dead_zone" || n == "quadratic_thrust" || n == "thrust_asymmetry" ||
         n == "input_delay" || n == "motor_lag" || n == "yaw_inertia_pitch";
}

struct ShapeRange {
  double lo, hi;
  bool log = false, integer = false;
};

struct Prepared {
  const IdData* data = nullptr;
  int m = 0;
  double period = 0.0;
  std::vector<std::size_t> centres;
  std::size_t n_est = 0;
  std::vector<double> acc[2], th[2], w[2], u_smooth[2];    // at centres (th, w: SG values)
  std::vector<double> g;                                   // sg_acceleration_kernel
  std::vector<double> fth, fw[2];                          // g-filtered linear regressors
  std::map<std::string, std::vector<double>> state_terms;  // g-filtered nonlinear terms
  int max_delay = 1;
  std::unordered_map<std::string, std::vector<double>> column_cache;
};

ShapeRange shape_range(const std::string& n, const Prepared& p) {
  if (n == "dead_zone") return {0.05, 6.0};
  if (n == "quadratic_thrust") return {-0.02, 0.1};
  if (n == "thrust_asymmetry") return {0.1, 2.5};
  if (n == "input_delay") return {1.0, static_cast<double>(p.max_delay), false, true};
  if (n == "motor_lag") return {p.period, 0.4, true};
  return {-2.0, 4.0};  // yaw_inertia_pitch exponent
}

int motor_of(const Term& t) { return t.axis == "v1" ? 1 : 0; }

std::vector<EffectTerm> static_terms(const Structure& s, int motor) {
  std::vector<EffectTerm> out;
  for (const auto& t : s) {
    if ((t.axis != "v0" && t.axis != "v1") || motor_of(t) != motor) continue;
    if (t.name == "dead_zone") out.push_back({t.name, t.axis, {{"dead_zone_v", t.shape}}});
    if (t.name == "thrust_asymmetry") out.push_back({t.name, t.axis, {{"negative_gain", t.shape}}});
    if (t.name == "quadratic_thrust") out.push_back({t.name, t.axis, {{"quad_gain_1_v", t.shape}}});
  }
  return out;
}

// Full-rate effective input of one motor (delay → lag → static map), smoothed at the centres.
const std::vector<double>& input_column(Prepared& p, const Structure& s, int motor) {
  std::ostringstream key;
  key.precision(17);
  key << motor;
  int delay = 0;
  double tau = 0.0;
  for (const auto& t : s) {
    if ((t.axis == "v0" || t.axis == "v1") && motor_of(t) == motor) {
      key << '|' << t.name << '=' << t.shape;
      if (t.name == "input_delay") delay = static_cast<int>(std::lround(t.shape));
      if (t.name == "motor_lag") tau = t.shape;
    }
  }
  auto it = p.column_cache.find(key.str());
  if (it != p.column_cache.end()) return it->second;
  const auto& u = motor == 0 ? p.data->v0_v : p.data->v1_v;
  const StaticInputMap st = static_input_map(static_terms(s, motor), motor);
  const bool identity = st.identity();
  const double alpha = tau > 0.0 ? 1.0 - std::exp(-p.period / tau) : 1.0;
  std::vector<double> full(u.size());
  double lag = 0.0, prev = 0.0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    const double delayed = i >= static_cast<std::size_t>(delay) ? u[i - delay] : 0.0;
    lag += alpha * (delayed - lag);
    const double ue = identity ? lag : st(lag);
    // Δ²θ(i) integrates the acceleration over [t(i−1), t(i+1)] with a triangle: half of the
    // input held from t(i−1), half of the one from t(i).
    full[i] = 0.5 * (prev + ue);
    prev = ue;
  }
  if (p.column_cache.size() > 4000) p.column_cache.clear();
  return p.column_cache[key.str()] = filter_at(full, p.g, p.centres);
}

struct AxisFit {
  LsFit ls;
  std::vector<std::string> names;
  Eigen::MatrixXd phi;  // all centres
  Eigen::VectorXd y;
  double rss_val = 0.0;
};

struct Fit {
  AxisFit ax[2];
  double j_est = 0.0, j_val = 0.0;
};

void build_axis(Prepared& p, const Structure& s, int axis, AxisFit* out) {
  const std::size_t n = p.centres.size();
  const auto& u0 = input_column(p, s, 0);
  const auto& u1 = input_column(p, s, 1);
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
  const auto add = [&](const std::string& name, std::vector<double> c) {
    names.push_back(name);
    cols.push_back(std::move(c));
  };
  const auto& th = p.th[0];
  if (axis == 0) {
    add("a_k", p.fth);
    add("a_d", p.fw[0]);
  } else {
    add("a_y", p.fw[1]);
  }
  add(axis == 0 ? "b_pp" : "b_yp", u0);
  add(axis == 0 ? "b_py" : "b_yy", u1);
  double n_inertia = 0.0;
  for (const auto& t : s) {
    if (t.name == "yaw_inertia_pitch") n_inertia = t.shape;
    if (t.axis != (axis == 0 ? "pitch" : "yaw")) continue;
    if (t.name != "yaw_inertia_pitch") add(t.name, p.state_terms.at(t.name + "." + t.axis));
  }
  out->names = names;
  out->phi.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(cols.size()));
  out->y.resize(static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) {
    const double scale =
        axis == 1 && n_inertia != 0.0 ? std::pow(std::max(std::cos(th[k]), 0.1), -n_inertia) : 1.0;
    for (std::size_t j = 0; j < cols.size(); ++j) out->phi(k, j) = cols[j][k] * scale;
    out->y[k] = p.acc[axis][k];
  }
}

// Full-rate signals filtered by g at the centres: the target Δ²θ/T², the linear regressors
// (θ, and ω as the central difference, which is what Δ²θ sees of it) and the nonlinear state
// terms, evaluated on a lightly smoothed full-rate state (0.05 s cubic Savitzky-Golay, or the
// logged rates when there are).
void prepare_regressors(Prepared& p, const IdData& d) {
  const std::size_t n = d.size();
  const double T = p.period;
  p.g = sg_acceleration_kernel(p.m);
  const int ms = std::max(2, static_cast<int>(std::lround(0.025 / T)));
  std::vector<std::size_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = std::clamp<std::size_t>(i, ms, n - 1 - ms);
  std::vector<double> th_hat[2], w_hat[2];
  const std::vector<double>* angle[2] = {&d.pitch_rad, &d.yaw_rad};
  for (int a = 0; a < 2; ++a) {
    const SgResult sg = savitzky_golay(*angle[a], ms, T, all);
    th_hat[a] = sg.value;
    w_hat[a] = sg.d1;
    if (d.has_rates()) w_hat[a] = a == 0 ? d.pitch_rate_rad_s : d.yaw_rate_rad_s;
    const auto& y = *angle[a];
    std::vector<double> d2(n, 0.0), cd(n, 0.0);
    for (std::size_t i = 1; i + 1 < n; ++i) {
      d2[i] = (y[i + 1] - 2.0 * y[i] + y[i - 1]) / (T * T);
      cd[i] = (y[i + 1] - y[i - 1]) / (2.0 * T);
    }
    p.acc[a] = filter_at(d2, p.g, p.centres);
    p.fw[a] = filter_at(d.has_rates() ? w_hat[a] : cd, p.g, p.centres);
  }
  p.fth = filter_at(d.pitch_rad, p.g, p.centres);
  std::map<std::string, std::vector<double>> full;
  const char* axes[2] = {"pitch", "yaw"};
  for (int a = 0; a < 2; ++a) {
    auto& coul = full[std::string("coulomb_friction.") + axes[a]];
    auto& quad = full[std::string("quadratic_damping.") + axes[a]];
    coul.resize(n), quad.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      coul[i] = -std::tanh(w_hat[a][i] / kCoulombVelocityScale_rad_s);
      quad[i] = -w_hat[a][i] * std::abs(w_hat[a][i]);
    }
  }
  auto& grav = full["gravity_sine.pitch"];
  auto& cent = full["centrifugal.pitch"];
  auto& off = full["sensor_offset.pitch"];
  grav.resize(n), cent.resize(n), off.assign(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double th = th_hat[0][i], wy = w_hat[1][i];
    grav[i] = th - std::sin(th);
    cent[i] = -wy * wy * std::sin(th) * std::cos(th);
  }
  for (const auto& [name, sig] : full) p.state_terms[name] = filter_at(sig, p.g, p.centres);
  p.u_smooth[0] = filter_at(d.v0_v, p.g, p.centres);
  p.u_smooth[1] = filter_at(d.v1_v, p.g, p.centres);
}

Fit fit(Prepared& p, const Structure& s, const double sigma2[2]) {
  Fit f;
  const auto ne = static_cast<Eigen::Index>(p.n_est);
  const auto nv = static_cast<Eigen::Index>(p.centres.size() - p.n_est);
  for (int a = 0; a < 2; ++a) {
    AxisFit& ax = f.ax[a];
    build_axis(p, s, a, &ax);
    ax.ls = least_squares(ax.phi.topRows(ne), ax.y.head(ne));
    ax.rss_val = (ax.y.tail(nv) - ax.phi.bottomRows(nv) * ax.ls.beta).squaredNorm();
    f.j_est += ax.ls.rss / sigma2[a];
    f.j_val += ax.rss_val / sigma2[a];
  }
  return f;
}

double golden(const std::function<double(double)>& cost, double lo, double hi, bool log_scale,
              int iterations) {
  const auto to = [&](double v) { return log_scale ? std::log(v) : v; };
  const auto from = [&](double v) { return log_scale ? std::exp(v) : v; };
  double a = to(lo), b = to(hi);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = cost(from(c)), fd = cost(from(d));
  for (int i = 0; i < iterations; ++i) {
    if (fc < fd) {
      b = d, d = c, fd = fc, c = b - g * (b - a), fc = cost(from(c));
    } else {
      a = c, c = d, fc = fd, d = a + g * (b - a), fd = cost(from(d));
    }
  }
  return from(fc < fd ? c : d);
}

// Minimises the estimation cost over term i's shape; `local` searches near its value.
void search_shape(Prepared& p, Structure& s, std::size_t i, const double sigma2[2], bool local) {
  const ShapeRange r = shape_range(s[i].name, p);
  const auto cost = [&](double v) {
    s[i].shape = v;
    return fit(p, s, sigma2).j_est;
  };
  if (r.integer) {
    const int lo = local ? std::max(1, static_cast<int>(s[i].shape) - 3) : 1;
    const int hi = local ? std::min(p.max_delay, static_cast<int>(s[i].shape) + 3) : p.max_delay;
    double best = INFINITY, arg = lo;
    for (int v = lo; v <= hi; ++v) {
      const double c = cost(v);
      if (c < best) best = c, arg = v;
    }
    s[i].shape = arg;
    return;
  }
  double lo = r.lo, hi = r.hi;
  if (local) {
    const double span = 0.15 * (r.log ? std::log(r.hi / r.lo) : r.hi - r.lo);
    lo = r.log ? std::max(r.lo, s[i].shape * std::exp(-span)) : std::max(r.lo, s[i].shape - span);
    hi = r.log ? std::min(r.hi, s[i].shape * std::exp(span)) : std::min(r.hi, s[i].shape + span);
  } else {
    const int n = 21;
    double best = INFINITY, best_v = lo;
    std::vector<double> grid(n);
    for (int k = 0; k < n; ++k) {
      const double f = static_cast<double>(k) / (n - 1);
      grid[k] = r.log ? r.lo * std::pow(r.hi / r.lo, f) : r.lo + f * (r.hi - r.lo);
    }
    int kb = 0;
    for (int k = 0; k < n; ++k) {
      const double c = cost(grid[k]);
      if (c < best) best = c, best_v = grid[k], kb = k;
    }
    lo = grid[std::max(0, kb - 1)];
    hi = grid[std::min(n - 1, kb + 1)];
    (void)best_v;
  }
  s[i].shape = golden(cost, lo, hi, r.log, 24);
}

void refine_all(Prepared& p, Structure& s, const double sigma2[2]) {
  for (int sweep = 0; sweep < 2; ++sweep) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (has_shape(s[i].name)) search_shape(p, s, i, sigma2, true);
    }
  }
}

double coef(const AxisFit& ax, const std::string& name) {
  for (std::size_t j = 0; j < ax.names.size(); ++j) {
    if (ax.names[j] == name) return ax.ls.beta[static_cast<Eigen::Index>(j)];
  }
  return 0.0;
}

IdentifiedParams to_params(const Prepared& p, const Structure& s, const Fit& f) {
  IdentifiedParams out;
  out.a(kPitch, kPitchRate) = 1.0;
  out.a(kYaw, kYawRate) = 1.0;
  out.a(kPitchRate, kPitch) = coef(f.ax[0], "a_k");
  out.a(kPitchRate, kPitchRate) = coef(f.ax[0], "a_d");
  out.a(kYawRate, kYawRate) = coef(f.ax[1], "a_y");
  out.b(kPitchRate, kV0) = coef(f.ax[0], "b_pp");
  out.b(kPitchRate, kV1) = coef(f.ax[0], "b_py");
  out.b(kYawRate, kV0) = coef(f.ax[1], "b_yp");
  out.b(kYawRate, kV1) = coef(f.ax[1], "b_yy");
  for (const auto& t : s) {
    const EffectInfo& info = effect_info(t.name);
    double v = t.shape;
    if (!has_shape(t.name)) v = coef(f.ax[t.axis == "yaw" ? 1 : 0], t.name);
    if (t.name == "sensor_offset") v = -v / out.a(kPitchRate, kPitch);
    if (t.name == "input_delay") v = t.shape * p.period;
    out.effects.push_back({t.name, t.axis, {{info.param, v}}});
  }
  return out;
}

// The structure (with shapes) and the regression coefficients of a parameter set.
Structure structure_of(const IdentifiedParams& q, double period) {
  Structure s;
  for (const auto& e : q.effects) {
    Term t{e.name, e.axis, 0.0, false};
    if (has_shape(e.name)) t.shape = e.params.at(effect_info(e.name).param);
    if (e.name == "input_delay") t.shape = std::round(t.shape / period);
    s.push_back(t);
  }
  return s;
}

Eigen::VectorXd beta_of(const std::vector<std::string>& names, const IdentifiedParams& q,
                        int axis) {
  Eigen::VectorXd b(static_cast<Eigen::Index>(names.size()));
  const std::string axis_name = axis == 0 ? "pitch" : "yaw";
  for (std::size_t j = 0; j < names.size(); ++j) {
    const std::string& n = names[j];
    double v = 0.0;
    if (n == "a_k")
      v = q.a(kPitchRate, kPitch);
    else if (n == "a_d")
      v = q.a(kPitchRate, kPitchRate);
    else if (n == "b_pp")
      v = q.b(kPitchRate, kV0);
    else if (n == "b_py")
      v = q.b(kPitchRate, kV1);
    else if (n == "a_y")
      v = q.a(kYawRate, kYawRate);
    else if (n == "b_yp")
      v = q.b(kYawRate, kV0);
    else if (n == "b_yy")
      v = q.b(kYawRate, kV1);
    for (const auto& e : q.effects) {
      if (e.name != n || e.axis != axis_name) continue;
      v = e.params.at(effect_info(e.name).param);
      if (n == "sensor_offset") v = -v * q.a(kPitchRate, kPitch);
    }
    b[static_cast<Eigen::Index>(j)] = v;
  }
  return b;
}

}  // namespace

void free_run(const IdentifiedParams& params, const IdData& data, std::size_t start,
              std::size_t end, const StateVector& x0, std::vector<double>* pitch,
              std::vector<double>* yaw, int substeps) {
  auto model = std::make_shared<IdentifiedModel>(params);
  PlantSimulator sim(model, substeps > 0 ? substeps : integration_substeps(data.period_s));
  ActuatorStage act(params.effects, data.period_s);
  StateVector x = x0;
  for (std::size_t i = 0; i < end; ++i) {
    const InputVector u = act.step(InputVector(data.v0_v[i], data.v1_v[i]));
    if (i < start) continue;
    pitch->push_back(x[kPitch]);
    yaw->push_back(x[kYaw]);
    x = sim.advance(x, u, data.period_s);
  }
}

namespace {

const char* const kSignalNames[6] = {"v0", "v1", "pitch", "yaw", "pitch_rate", "yaw_rate"};

Metrics metrics(Prepared& p, const Structure& s, const Fit& f, const SysidOptions& o,
                const IdentifiedParams* sim_params = nullptr) {
  Metrics m;
  const auto ne = static_cast<Eigen::Index>(p.n_est);
  const auto nv = static_cast<Eigen::Index>(p.centres.size() - p.n_est);
  const std::vector<double>* signals[6] = {&p.u_smooth[0], &p.u_smooth[1], &p.th[0],
                                           &p.th[1],       &p.w[0],        &p.w[1]};
  double* pred[2] = {&m.pred_nrmse.pitch, &m.pred_nrmse.yaw};
  double* white[2] = {&m.whiteness_p.pitch, &m.whiteness_p.yaw};
  for (int a = 0; a < 2; ++a) {
    // The equation error of the model that is reported: the refined one when there is one.
    AxisFit refined;
    Eigen::VectorXd beta = f.ax[a].ls.beta;
    if (sim_params) {
      build_axis(p, structure_of(*sim_params, p.period), a, &refined);
      beta = beta_of(refined.names, *sim_params, a);
    }
    const AxisFit& ax = sim_params ? refined : f.ax[a];
    const Eigen::VectorXd yv = ax.y.tail(nv), yh = ax.phi.bottomRows(nv) * beta;
    const std::vector<double> y(yv.data(), yv.data() + nv), h(yh.data(), yh.data() + nv);
    *pred[a] = nrmse(y, h);
    m.residual[a].resize(static_cast<std::size_t>(nv));
    for (Eigen::Index k = 0; k < nv; ++k) m.residual[a][k] = y[k] - h[k];
    m.whiteness[a] = whiteness_test(m.residual[a], o.max_lag);
    *white[a] = m.whiteness[a].ljung_box_p;
    for (int j = 0; j < 6; ++j) {
      const std::vector<double> sig(signals[j]->begin() + ne, signals[j]->end());
      m.xcorr[a][j] = cross_correlation(m.residual[a], sig, o.max_lag);
    }
  }
  // Free run over the validation part from the smoothed state at its first centre,
  // restarted every horizon when one is set.
  const IdentifiedParams params = sim_params ? *sim_params : to_params(p, s, f);
  const IdData& d = *p.data;
  const std::size_t first = p.centres[p.n_est];
  const std::size_t horizon =
      o.sim_horizon_s > 0.0 ? static_cast<std::size_t>(o.sim_horizon_s / p.period) : d.size();
  for (std::size_t k = p.n_est; k < p.centres.size();) {
    const std::size_t start = p.centres[k];
    std::size_t next = k + 1;
    while (next < p.centres.size() && p.centres[next] < start + horizon) ++next;
    const std::size_t end = next < p.centres.size() ? p.centres[next] : d.size();
    const StateVector x0(p.th[0][k], p.th[1][k], p.w[0][k], p.w[1][k]);
    free_run(params, d, start, end, x0, &m.sim_pitch, &m.sim_yaw);
    k = next;
  }
  m.t_sim_s.assign(d.t_s.begin() + first, d.t_s.begin() + first + m.sim_pitch.size());
  const std::vector<double> yp(d.pitch_rad.begin() + first,
                               d.pitch_rad.begin() + first + m.sim_pitch.size());
  const std::vector<double> yy(d.yaw_rad.begin() + first,
                               d.yaw_rad.begin() + first + m.sim_yaw.size());
  // A model that diverges in the free run has an infinite error, not a NaN one.
  m.sim_nrmse.pitch = nrmse(yp, m.sim_pitch);
  m.sim_nrmse.yaw = nrmse(yy, m.sim_yaw);
  if (!std::isfinite(m.sim_nrmse.pitch)) m.sim_nrmse.pitch = INFINITY;
  if (!std::isfinite(m.sim_nrmse.yaw)) m.sim_nrmse.yaw = INFINITY;
  return m;
}

// The parameters output-error refines: Eq. 156's seven and each effect's main parameter
// (not a delay, which is an integer number of periods).
std::vector<double*> free_parameters(IdentifiedParams& q) {
  std::vector<double*> v = {&q.a(kPitchRate, kPitch), &q.a(kPitchRate, kPitchRate),
                            &q.b(kPitchRate, kV0),    &q.b(kPitchRate, kV1),
                            &q.a(kYawRate, kYawRate), &q.b(kYawRate, kV0),
                            &q.b(kYawRate, kV1)};
  for (auto& e : q.effects) {
    if (e.name != "input_delay") v.push_back(&e.params.at(effect_info(e.name).param));
  }
  return v;
}

// Free-run errors over the estimation part, in segments of oe_horizon_s started from the
// smoothed state (multiple shooting keeps the integrating yaw axis well posed), every 5th
// sample, each axis scaled by its spread.
Eigen::VectorXd oe_residuals(const Prepared& p, const IdentifiedParams& q, double horizon_s,
                             double scale_p, double scale_y) {
  const IdData& d = *p.data;
  const std::size_t h = static_cast<std::size_t>(horizon_s / p.period);
  const std::size_t end_est = p.centres[p.n_est];
  std::vector<double> out;
  for (std::size_t k = 0; k < p.n_est;) {
    const std::size_t start = p.centres[k];
    const std::size_t end = std::min(end_est, start + h);
    std::vector<double> sp, sy;
    // One RK4 step per period: the modes are slow (< 20 rad/s) against 500 Hz.
    free_run(q, d, start, end, StateVector(p.th[0][k], p.th[1][k], p.w[0][k], p.w[1][k]), &sp, &sy,
             1);
    for (std::size_t i = 0; i < sp.size(); i += 5) {
      const double ep = (sp[i] - d.pitch_rad[start + i]) / scale_p;
      const double ey = (sy[i] - d.yaw_rad[start + i]) / scale_y;
      out.push_back(std::isfinite(ep) ? ep : 1e3);
      out.push_back(std::isfinite(ey) ? ey : 1e3);
    }
    while (k < p.n_est && p.centres[k] < end) ++k;
  }
  return Eigen::Map<Eigen::VectorXd>(out.data(), static_cast<Eigen::Index>(out.size()));
}

// Levenberg-Marquardt on the free-run error, from the equation-error estimate. Keeps the
// start when it does not lower the estimation cost.
// Standard errors of the free parameters (free_parameters order) from the equation-error
// estimates; infinite where the data do not determine them.
std::vector<double> prior_std(const IdentifiedParams& q, const std::vector<ParamEstimate>& est) {
  std::vector<std::string> names = {"a_k", "a_d", "b_pp", "b_py", "a_y", "b_yp", "b_yy"};
  for (const auto& e : q.effects) {
    if (e.name == "input_delay") continue;
    names.push_back(has_shape(e.name) ? e.name + "." + e.axis + "." + effect_info(e.name).param
                                      : e.name + "." + e.axis);
  }
  std::vector<double> sd(names.size(), INFINITY);
  for (std::size_t j = 0; j < names.size(); ++j) {
    for (const auto& e : est) {
      if (e.name == names[j] && std::isfinite(e.ci95) && e.ci95 > 0.0) sd[j] = e.ci95 / 1.96;
    }
  }
  return sd;
}

IdentifiedParams oe_refine(const Prepared& p, const IdentifiedParams& start, const SysidOptions& o,
                           const std::vector<ParamEstimate>& prior) {
  const auto spread = [&](const std::vector<double>& y) {
    double m = 0.0, v = 0.0;
    for (std::size_t i = 0; i < p.centres[p.n_est]; ++i) m += y[i];
    m /= static_cast<double>(p.centres[p.n_est]);
    for (std::size_t i = 0; i < p.centres[p.n_est]; ++i) v += (y[i] - m) * (y[i] - m);
    return std::max(std::sqrt(v / p.centres[p.n_est]), 1e-3);
  };
  const double sp = spread(p.data->pitch_rad), sy = spread(p.data->yaw_rad);
  // Output error and equation error are two views of the same data: the cost is the free-run
  // error, weighted like the equation-error data it complements (its start value counts as
  // many squares as there are estimation centres), plus the equation-error likelihood as a
  // Gaussian around its estimate. Without the second term a short record lets the free run
  // trade dynamics for gains (a yaw axis with a 20 ms time constant fits a step as well).
  IdentifiedParams q = start;
  const std::vector<double> sd = prior_std(start, prior);
  std::vector<double> theta0;
  {
    IdentifiedParams tmp = start;
    for (double* t : free_parameters(tmp)) theta0.push_back(*t);
  }
  const Eigen::VectorXd r_start = oe_residuals(p, q, o.oe_horizon_s, sp, sy);
  const double w =
      std::sqrt(static_cast<double>(p.n_est) / std::max(r_start.squaredNorm(), 1e-300));
  const auto residuals = [&](IdentifiedParams& x) {
    const Eigen::VectorXd e = oe_residuals(p, x, o.oe_horizon_s, sp, sy);
    std::vector<double*> th = free_parameters(x);
    Eigen::VectorXd out(e.size() + static_cast<Eigen::Index>(th.size()));
    out.head(e.size()) = w * e;
    for (std::size_t j = 0; j < th.size(); ++j) {
      out[e.size() + static_cast<Eigen::Index>(j)] =
          std::isfinite(sd[j]) ? (*th[j] - theta0[j]) / sd[j] : 0.0;
    }
    return out;
  };
  Eigen::VectorXd r = residuals(q);
  double cost = r.squaredNorm();
  double lambda = 1e-2;
  for (int it = 0; it < o.oe_iterations; ++it) {
    std::vector<double*> theta = free_parameters(q);
    const auto n = static_cast<Eigen::Index>(theta.size());
    Eigen::MatrixXd jac(r.size(), n);
    for (Eigen::Index j = 0; j < n; ++j) {
      const double v = *theta[j], h = 1e-4 * std::max(std::abs(v), 1e-2);
      *theta[j] = v + h;
      const Eigen::VectorXd rj = residuals(q);
      *theta[j] = v;
      jac.col(j) = (rj - r) / h;
    }
    const double prev_cost = cost;
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd jtr = jac.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 6 && !improved; ++tries) {
      Eigen::MatrixXd lhs = jtj;
      lhs.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd step = lhs.ldlt().solve(-jtr);
      IdentifiedParams trial = q;
      std::vector<double*> tt = free_parameters(trial);
      for (Eigen::Index j = 0; j < n; ++j) *tt[j] += step[j];
      bool valid = true;
      for (auto& e : trial.effects) {
        const double v = e.params.at(effect_info(e.name).param);
        if ((e.name == "motor_lag" || e.name == "dead_zone" || e.name == "coulomb_friction" ||
             e.name == "quadratic_damping" || e.name == "centrifugal") &&
            v < 0.0) {
          valid = false;
        }
      }
      const Eigen::VectorXd rt = valid ? residuals(trial) : r;
      if (valid && rt.squaredNorm() < cost) {
        q = trial, r = rt, cost = rt.squaredNorm(), lambda = std::max(lambda / 3.0, 1e-6);
        improved = true;
      } else {
        lambda *= 4.0;
      }
    }
    if (!improved || (prev_cost - cost) < 1e-4 * prev_cost) break;
  }
  return q;
}

ParamEstimate estimate(const std::string& name, double value, double ci) {
  ParamEstimate e;
  e.name = name;
  e.value = e.value_equation_error = value;
  e.ci95 = ci;
  e.identifiable = std::isfinite(ci) && ci < std::abs(value);
  return e;
}

std::vector<ParamEstimate> estimates(Prepared& p, Structure& s, const Fit& f,
                                     const double sigma2[2]) {
  std::vector<ParamEstimate> out;
  for (int a = 0; a < 2; ++a) {
    const AxisFit& ax = f.ax[a];
    for (std::size_t j = 0; j < ax.names.size(); ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      std::string name = ax.names[j];
      double v = ax.ls.beta[jj], ci = 1.96 * ax.ls.std_error[jj];
      if (name == "sensor_offset") {
        const double ak = coef(f.ax[0], "a_k");
        v = -v / ak, ci = std::abs(ci / ak);
      }
      if (name.rfind("a_", 0) != 0 && name.rfind("b_", 0) != 0) {
        name += a == 0 ? ".pitch" : ".yaw";
      }
      out.push_back(estimate(name, v, ci));
    }
  }
  // Shape parameters: the curvature of the profiled cost (RSS/σ², a −2 log-likelihood).
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!has_shape(s[i].name)) continue;
    const ShapeRange r = shape_range(s[i].name, p);
    const double v0 = s[i].shape;
    const double h = r.integer ? 1.0 : 0.02 * (r.log ? v0 : r.hi - r.lo);
    const double j0 = fit(p, s, sigma2).j_est;
    s[i].shape = v0 + h;
    const double jp = fit(p, s, sigma2).j_est;
    s[i].shape = std::max(r.integer ? 0.0 : -1e9, v0 - h);
    const double jm = fit(p, s, sigma2).j_est;
    s[i].shape = v0;
    const double curv = (jp - 2.0 * j0 + jm) / (h * h);
    double ci = curv > 0.0 ? 1.96 * std::sqrt(2.0 / curv) : INFINITY;
    double v = v0;
    if (s[i].name == "input_delay") v *= p.period, ci *= p.period;
    out.push_back(
        estimate(s[i].name + "." + s[i].axis + "." + effect_info(s[i].name).param, v, ci));
  }
  return out;
}

// The reported values are those of the written (refined) model; the interval stays the
// equation-error one, the only one with a clean sampling distribution.
void use_values_of(const IdentifiedParams& q, std::vector<ParamEstimate>* ests) {
  for (auto& e : *ests) {
    e.value_equation_error = e.value;
    const std::vector<std::string> lin = {"a_k", "a_d", "b_pp", "b_py"};
    const std::vector<std::string> lin_y = {"a_y", "b_yp", "b_yy"};
    if (std::find(lin.begin(), lin.end(), e.name) != lin.end()) {
      e.value = beta_of({e.name}, q, 0)[0];
    } else if (std::find(lin_y.begin(), lin_y.end(), e.name) != lin_y.end()) {
      e.value = beta_of({e.name}, q, 1)[0];
    } else {
      for (const auto& t : q.effects) {
        const std::string key = effect_info(t.name).param;
        if (e.name == t.name + "." + t.axis || e.name == t.name + "." + t.axis + "." + key) {
          e.value = t.params.at(key);
        }
      }
    }
    e.identifiable = std::isfinite(e.ci95) && e.ci95 < std::abs(e.value);
  }
}

bool applies(const std::string& name, const std::string& axis) {
  for (const auto& e : effect_library()) {
    if (e.name == name) return std::find(e.axes.begin(), e.axes.end(), axis) != e.axes.end();
  }
  return false;
}

// Which axes an effect changes: both for a motor, the yaw axis for yaw inertia.
bool affects(const Term& t, int axis) {
  if (t.axis == "v0" || t.axis == "v1") return true;
  return (t.axis == "yaw") == (axis == 1);
}

CandidateScore score(Prepared& p, const Structure& cur, const Fit& cur_fit, Term cand,
                     const double sigma2[2], int n_candidates, double alpha, Structure* trial_out) {
  Structure trial = cur;
  trial.push_back(cand);
  if (has_shape(cand.name)) search_shape(p, trial, trial.size() - 1, sigma2, false);
  const Fit tf = fit(p, trial, sigma2);
  double j0 = 0.0, j1 = 0.0, v0 = 0.0, v1 = 0.0;
  int n = 0, k = 0;
  for (int a = 0; a < 2; ++a) {
    if (!affects(cand, a)) continue;
    j0 += cur_fit.ax[a].ls.rss / sigma2[a];
    j1 += tf.ax[a].ls.rss / sigma2[a];
    v0 += cur_fit.ax[a].rss_val / sigma2[a];
    v1 += tf.ax[a].rss_val / sigma2[a];
    n += tf.ax[a].ls.n;
    k += tf.ax[a].ls.p;
  }
  CandidateScore sc;
  sc.effect = cand.name;
  sc.axis = cand.axis;
  sc.shape = trial.back().shape;
  const double q = 1.0;  // one new parameter: a coefficient or a shape
  sc.explained = j0 > 0.0 ? (j0 - j1) / j0 : 0.0;
  sc.delta_j = j0 - j1;
  sc.f = j1 > 0.0 ? ((j0 - j1) / q) / (j1 / (n - k - q)) : 0.0;
  sc.p = f_test_p_value(sc.f, q, n - k - q);
  sc.delta_bic = n * std::log(j1 / j0) + q * std::log(static_cast<double>(n));
  sc.val_change = v0 > 0.0 ? (v1 - v0) / v0 : 0.0;
  // Friction, drag and the centrifugal moment only ever take energy out or push to level:
  // a fit with the other sign is the term absorbing something else, not the effect.
  sc.physical = true;
  if (cand.name == "coulomb_friction" || cand.name == "quadratic_damping" ||
      cand.name == "centrifugal") {
    sc.physical = coef(tf.ax[cand.axis == "yaw" ? 1 : 0], cand.name) > 0.0;
  }
  sc.significant = sc.physical && sc.p < alpha / n_candidates && sc.delta_bic < 0.0;
  sc.improves_validation = false;  // the free-run test in identify() decides
  if (trial_out) *trial_out = trial;
  return sc;
}

std::string fmt(double v, int prec = 3) {
  std::ostringstream s;
  s.precision(prec);
  s << v;
  return s.str();
}

std::string describe_unexplained(const Metrics& m, const std::vector<CandidateScore>& last) {
  std::string out;
  const char* axes[2] = {"pitch", "yaw"};
  for (int a = 0; a < 2; ++a) {
    const Whiteness& w = m.whiteness[a];
    if (w.ljung_box_p >= 0.01) continue;
    int best = 0;
    for (int j = 1; j < 6; ++j) {
      if (m.xcorr[a][j].max_abs > m.xcorr[a][best].max_abs) best = j;
    }
    const auto& xc = m.xcorr[a][best];
    out += std::string(out.empty() ? "" : "; ") + "the " + axes[a] +
           " residual is not white (Ljung-Box p = " + fmt(w.ljung_box_p) + ", " +
           std::to_string(w.lags_outside) + " of " + std::to_string(w.autocorrelation.size()) +
           " lags outside the 99% bound, lag-1 autocorrelation " + fmt(w.autocorrelation[0]) + ")";
    out += xc.max_abs > xc.bound99
               ? ", it correlates most with " + std::string(kSignalNames[best]) +
                     " (r = " + fmt(xc.max_abs) + " at lag " + std::to_string(xc.lag) + ")"
               : ", and it does not correlate with the inputs or the states (a disturbance or "
                 "dynamics outside the library)";
  }
  if (out.empty()) return "";
  const CandidateScore* best = nullptr;
  for (const auto& c : last) {
    if (!best || c.explained > best->explained) best = &c;
  }
  out += ". No library candidate is significant and improves the held-out error";
  if (best) {
    out += " (the best, " + best->effect + " on " + best->axis + ", explains " +
           fmt(100.0 * best->explained, 2) + "% with p = " + fmt(best->p) +
           (!best->physical      ? ", with an unphysical sign"
            : !best->significant ? ", not significant after Bonferroni and BIC"
                                 : ", but changes the held-out free-run error by " +
                                       fmt(100.0 * best->sim_change, 2) + "%") +
           ")";
  }
  return out + ".";
}

}  // namespace

SysidResult identify(const IdData& data, const DeclaredModel& declared, const SysidOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(o.est_fraction > 0.1 && o.est_fraction < 0.95)) {
    throw std::invalid_argument("est_fraction must be in (0.1, 0.95)");
  }
  Prepared p;
  p.data = &data;
  p.period = data.period_s;
  p.m = std::max(3, static_cast<int>(std::lround(0.5 * o.smooth_window_s / p.period)));
  p.max_delay = std::max(2, static_cast<int>(std::lround(o.max_delay_s / p.period)));
  const std::size_t w = 2 * p.m + 1;
  if (data.size() < 40 * w) {
    throw std::invalid_argument(data.source + ": " + std::to_string(data.size()) +
                                " samples are too few for a " + fmt(o.smooth_window_s) +
                                " s window (need at least 40 windows)");
  }
  // Windows that touch the pitch stop are left out: the stop is not an effect to fit.
  const double stop_rad = 0.95 * IdentifiedParams().pitch_limit_rad;
  for (std::size_t c = p.m + 1; c + p.m + 1 < data.size(); c += w) {
    bool on_stop = false;
    for (std::size_t i = c - p.m; i <= c + p.m && !on_stop; ++i) {
      on_stop = std::abs(data.pitch_rad[i]) >= stop_rad;
    }
    if (!on_stop) p.centres.push_back(c);
  }
  const double t_split = data.t_s.front() + o.est_fraction * (data.t_s.back() - data.t_s.front());
  while (p.n_est < p.centres.size() && data.t_s[p.centres[p.n_est]] < t_split) ++p.n_est;
  const SgResult sp = savitzky_golay(data.pitch_rad, p.m, p.period, p.centres);
  const SgResult sy = savitzky_golay(data.yaw_rad, p.m, p.period, p.centres);
  p.th[0] = sp.value, p.th[1] = sy.value;
  p.w[0] = sp.d1, p.w[1] = sy.d1;
  prepare_regressors(p, data);
  SysidResult r;
  r.input = data.source;
  r.declared = declared.name;
  r.samples = data.size();
  r.period_s = p.period;
  r.t_split_s = t_split;
  r.centres_est = p.n_est;
  r.centres_val = p.centres.size() - p.n_est;
  r.notes = data.notes;
  const std::size_t first = p.centres[p.n_est];
  r.t_s.assign(data.t_s.begin() + first, data.t_s.end());
  r.pitch_rad.assign(data.pitch_rad.begin() + first, data.pitch_rad.end());
  r.yaw_rad.assign(data.yaw_rad.begin() + first, data.yaw_rad.end());

  // 1. The declared structure, refitted.
  Structure cur;
  for (const auto& e : declared.effects) {
    Term t{e.name, e.axis, 0.0, true};
    if (has_shape(e.name)) t.shape = e.param(effect_info(e.name).param);
    if (e.name == "input_delay") t.shape = std::max(1.0, std::round(t.shape / p.period));
    cur.push_back(t);
  }
  double sigma2[2] = {1.0, 1.0};
  refine_all(p, cur, sigma2);
  Fit cur_fit = fit(p, cur, sigma2);
  for (int a = 0; a < 2; ++a) {
    sigma2[a] = std::max(cur_fit.ax[a].ls.rss / (cur_fit.ax[a].ls.n - cur_fit.ax[a].ls.p), 1e-300);
  }
  cur_fit = fit(p, cur, sigma2);
  IdentifiedParams cur_params = to_params(p, cur, cur_fit);
  if (o.output_error) cur_params = oe_refine(p, cur_params, o, estimates(p, cur, cur_fit, sigma2));
  r.baseline = metrics(p, cur, cur_fit, o, &cur_params);
  Metrics cur_metrics = r.baseline;
  r.baseline_params = estimates(p, cur, cur_fit, sigma2);
  use_values_of(cur_params, &r.baseline_params);
  r.baseline_model = cur_params;
  if (declared.as_given) {
    PlantSimulator ps(declared.as_given, integration_substeps(p.period));
    StateVector x(p.th[0][p.n_est], p.th[1][p.n_est], p.w[0][p.n_est], p.w[1][p.n_est]);
    std::vector<double> pp, yy;
    for (std::size_t i = first; i < data.size(); ++i) {
      pp.push_back(x[kPitch]);
      yy.push_back(x[kYaw]);
      x = ps.advance(x, InputVector(data.v0_v[i], data.v1_v[i]), p.period);
    }
    r.as_given_sim_nrmse = AxisPair{nrmse(r.pitch_rad, pp), nrmse(r.yaw_rad, yy)};
  }

  // 3./4. Forward selection over the library.
  std::vector<Term> pool;
  for (const auto& e : effect_library()) {
    for (const auto& axis : e.axes) pool.push_back({e.name, axis});
  }
  for (int step = 0; step < o.max_steps; ++step) {
    std::vector<Term> open;
    for (const auto& c : pool) {
      const bool present = std::any_of(cur.begin(), cur.end(), [&](const Term& t) {
        return t.name == c.name && t.axis == c.axis;
      });
      if (!present && applies(c.name, c.axis)) open.push_back(c);
    }
    if (open.empty()) break;
    std::vector<CandidateScore> scores;
    std::vector<Structure> trials;
    for (const auto& c : open) {
      Structure trial;
      scores.push_back(
          score(p, cur, cur_fit, c, sigma2, static_cast<int>(open.size()), o.alpha, &trial));
      trials.push_back(trial);
    }
    // The held-out test: the free-run simulation error on the validation part, summed over
    // the axes the candidate acts on, must go down (equation error alone can prefer a term
    // that extrapolates badly, e.g. on short open-loop records).
    // In order of the residual explained; the first that passes is the best that passes.
    std::vector<std::size_t> order(scores.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return scores[a].delta_j > scores[b].delta_j; });
    for (std::size_t i : order) {
      auto& sc = scores[i];
      if (!sc.significant) continue;
      const Fit tf = fit(p, trials[i], sigma2);
      const Term& t = trials[i].back();
      const double before = (affects(t, 0) ? cur_metrics.sim_nrmse.pitch : 0.0) +
                            (affects(t, 1) ? cur_metrics.sim_nrmse.yaw : 0.0);
      const auto sim_error = [&](const IdentifiedParams& tp) {
        const Metrics tm = metrics(p, trials[i], tf, o, &tp);
        return (affects(t, 0) ? tm.sim_nrmse.pitch : 0.0) +
               (affects(t, 1) ? tm.sim_nrmse.yaw : 0.0);
      };
      // The equation-error parameters first; the output-error refinement only when they
      // do not already improve the free run (it costs a hundred simulations).
      const IdentifiedParams ee = to_params(p, trials[i], tf);
      double after = sim_error(ee);
      if (o.output_error && !(after < before)) {
        after =
            std::min(after, sim_error(oe_refine(p, ee, o, estimates(p, trials[i], tf, sigma2))));
      }
      sc.sim_change = (after - before) / before;
      sc.improves_validation = after < before;
      if (sc.improves_validation) break;
    }
    r.last_round = scores;
    int best = -1;
    for (std::size_t i = 0; i < scores.size(); ++i) {
      const auto& s = scores[i];
      if (!s.significant || !s.improves_validation) continue;
      // Rank by the weighted residual removed (RSS/σ² summed over the affected axes).
      if (best < 0 || s.delta_j > scores[best].delta_j) {
        best = static_cast<int>(i);
      }
    }
    if (best < 0) break;
    Step st;
    st.score = scores[best];
    // The residual before, against the chosen term's own regressor (estimation part).
    {
      Structure with = trials[best];
      const Fit wf = fit(p, with, sigma2);
      const int a = affects(with.back(), 0) ? 0 : 1;
      const int axis = with.back().axis == "yaw" ? 1 : a;
      const AxisFit& ax = wf.ax[axis];
      const auto col = static_cast<Eigen::Index>(ax.names.size() - 1);
      const auto ne = static_cast<Eigen::Index>(p.n_est);
      const Eigen::VectorXd res =
          ax.y.head(ne) - cur_fit.ax[axis].phi.topRows(ne) * cur_fit.ax[axis].ls.beta;
      st.residual_before.assign(res.data(), res.data() + ne);
      if (!has_shape(with.back().name)) {
        st.regressor.assign(ax.phi.col(col).data(), ax.phi.col(col).data() + ne);
        st.regressor_label = with.back().name + " regressor";
      } else {
        const std::vector<double>* sig =
            with.back().name == "yaw_inertia_pitch" ? &p.th[0] : &p.u_smooth[motor_of(with.back())];
        st.regressor.assign(sig->begin(), sig->begin() + ne);
        st.regressor_label =
            with.back().name == "yaw_inertia_pitch" ? "pitch [rad]" : with.back().axis + " [V]";
      }
      (void)a;
    }
    cur = trials[best];
    refine_all(p, cur, sigma2);
    cur_fit = fit(p, cur, sigma2);
    IdentifiedParams ip = to_params(p, cur, cur_fit);
    if (o.output_error) ip = oe_refine(p, ip, o, estimates(p, cur, cur_fit, sigma2));
    cur_params = ip;
    st.effect = ip.effects.back();
    for (const auto& e : ip.effects) {
      if (e.name == st.score.effect && e.axis == st.score.axis) st.effect = e;
    }
    st.estimates = estimates(p, cur, cur_fit, sigma2);
    use_values_of(cur_params, &st.estimates);
    st.after = metrics(p, cur, cur_fit, o, &cur_params);
    cur_metrics = st.after;
    r.steps.push_back(std::move(st));
  }
  r.final = r.steps.empty() ? r.baseline : r.steps.back().after;
  r.final_params = r.steps.empty() ? r.baseline_params : r.steps.back().estimates;
  r.corrected = cur_params;
  r.unexplained = describe_unexplained(r.final, r.last_round);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

DeclaredModel declared_model(const std::string& spec, const std::string& config_dir) {
  DeclaredModel d;
  std::string path = spec;
  if (spec == "linear") path = config_dir + "/plant/quanser.pbtxt";
  if (spec == "nonlinear") path = config_dir + "/plant/nonlinear.pbtxt";
  d.name = spec == "linear" || spec == "nonlinear" ? spec : path;
  const config::LoadedPlant lp = config::load_plant(path);
  if (lp.nonlinear) {
    // Eq. 18-19 as Eq. 156 plus effects, in acceleration units (docs/SYSID.md): the thrust
    // curve (V − d)(a1 + a2 (V + d)) is b (z + q z²) with z the dead-zone output.
    const NonlinearParams& n = *lp.nonlinear;
    const NonlinearModel model(n);
    const double dz = model.dead_zone_v();
    const double b = n.thrust_a1_n_per_v + 2.0 * n.thrust_a2_n_per_v2 * dz;
    for (const char* m : {"v0", "v1"}) {
      d.effects.push_back({"dead_zone", m, {{"dead_zone_v", dz}}});
      d.effects.push_back({"quadratic_thrust", m, {{"quad_gain_1_v", n.thrust_a2_n_per_v2 / b}}});
    }
    d.effects.push_back(
        {"coulomb_friction", "pitch", {{"coulomb_rad_s2", n.coulomb_pitch_n_m / n.j_p_kg_m2}}});
    d.effects.push_back(
        {"coulomb_friction", "yaw", {{"coulomb_rad_s2", n.coulomb_yaw_n_m / n.j_y0_kg_m2}}});
    d.effects.push_back({"quadratic_damping",
                         "yaw",
                         {{"quad_damping_1_rad", n.damping_yaw_quad_n_m_s2 / n.j_y0_kg_m2}}});
    d.effects.push_back(
        {"gravity_sine",
         "pitch",
         {{"stiffness_rad_s2", n.mass_moment_kg_m * n.gravity_m_s2 / n.j_p_kg_m2}}});
    d.effects.push_back(
        {"centrifugal", "pitch", {{"centrifugal_gain", n.centrifugal_kg_m2 / n.j_p_kg_m2}}});
    d.effects.push_back({"yaw_inertia_pitch", "yaw", {{"exponent", n.yaw_inertia_pitch_exponent}}});
    d.as_given = lp.model;
    return d;
  }
  const LoadedIdentified li = load_identified_plant(path);
  d.effects = li.params.effects;
  d.as_given = li.model;
  return d;
}

}  // namespace aero::sysid
