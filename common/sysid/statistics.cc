#include "aero/sysid/statistics.h"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

namespace aero::sysid {

LsFit least_squares(const Eigen::MatrixXd& phi, const Eigen::VectorXd& y) {
  LsFit fit;
  fit.n = static_cast<int>(phi.rows());
  fit.p = static_cast<int>(phi.cols());
  if (fit.n <= fit.p) throw std::invalid_argument("least squares: more parameters than rows");
  // Scaling the columns keeps the condition number about the excitation, not the units.
  Eigen::VectorXd scale = phi.colwise().norm().transpose();
  for (int j = 0; j < fit.p; ++j) scale[j] = scale[j] > 0.0 ? scale[j] : 1.0;
  const Eigen::MatrixXd phis = phi * scale.cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(phis, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const auto& sv = svd.singularValues();
  fit.condition = sv[sv.size() - 1] > 0.0 ? sv[0] / sv[sv.size() - 1] : INFINITY;
  svd.setThreshold(1e-12);
  const Eigen::VectorXd beta_s = svd.solve(y);
  fit.beta = beta_s.cwiseQuotient(scale);
  fit.rss = (y - phi * fit.beta).squaredNorm();
  const double sigma2 = fit.rss / (fit.n - fit.p);
  Eigen::VectorXd inv_sv2(sv.size());
  for (int i = 0; i < sv.size(); ++i)
    inv_sv2[i] = sv[i] > 1e-12 * sv[0] ? 1.0 / (sv[i] * sv[i]) : 0.0;
  const Eigen::MatrixXd cov_s = svd.matrixV() * inv_sv2.asDiagonal() * svd.matrixV().transpose();
  fit.cov = sigma2 * scale.cwiseInverse().asDiagonal() * cov_s * scale.cwiseInverse().asDiagonal();
  fit.std_error = fit.cov.diagonal().cwiseMax(0.0).cwiseSqrt();
  // A parameter with a share in a direction the data do not excite has no finite interval.
  for (int i = 0; i < sv.size(); ++i) {
    if (sv[i] > 1e-8 * sv[0]) continue;
    for (int j = 0; j < fit.p; ++j) {
      if (std::abs(svd.matrixV()(j, i)) > 1e-6) fit.std_error[j] = INFINITY;
    }
  }
  return fit;
}

namespace {

// Continued fraction of the incomplete beta function (Lentz), Numerical Recipes 6.4.
double beta_cf(double a, double b, double x) {
  const double tiny = 1e-300;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  d = 1.0 / (std::abs(d) < tiny ? tiny : d);
  double h = d;
  for (int m = 1; m < 300; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((a - 1.0 + m2) * (a + m2));
    d = 1.0 + aa * d;
    d = 1.0 / (std::abs(d) < tiny ? tiny : d);
    c = 1.0 + aa / c;
    c = std::abs(c) < tiny ? tiny : c;
    h *= d * c;
    aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + 1.0 + m2));
    d = 1.0 + aa * d;
    d = 1.0 / (std::abs(d) < tiny ? tiny : d);
    c = 1.0 + aa / c;
    c = std::abs(c) < tiny ? tiny : c;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-14) break;
  }
  return h;
}

// Regularised incomplete beta I_x(a, b).
double incomplete_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double ln_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  if (x < (a + 1.0) / (a + b + 2.0)) return std::exp(ln_front) * beta_cf(a, b, x) / a;
  return 1.0 - std::exp(ln_front) * beta_cf(b, a, 1.0 - x) / b;
}

// Regularised upper incomplete gamma Q(a, x), Numerical Recipes 6.2.
double gamma_q(double a, double x) {
  if (x <= 0.0) return 1.0;
  const double gln = std::lgamma(a);
  if (x < a + 1.0) {
    double sum = 1.0 / a, del = sum, ap = a;
    for (int n = 0; n < 1000; ++n) {
      ap += 1.0;
      del *= x / ap;
      sum += del;
      if (std::abs(del) < std::abs(sum) * 1e-15) break;
    }
    return 1.0 - sum * std::exp(-x + a * std::log(x) - gln);
  }
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    d = 1.0 / (std::abs(d) < tiny ? tiny : d);
    c = b + an / c;
    c = std::abs(c) < tiny ? tiny : c;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-15) break;
  }
  return std::exp(-x + a * std::log(x) - gln) * h;
}

}  // namespace

double f_test_p_value(double f, double d1, double d2) {
  if (!(f > 0.0)) return 1.0;
  return incomplete_beta(0.5 * d2, 0.5 * d1, d2 / (d2 + d1 * f));
}

double chi_square_p_value(double x, double k) { return gamma_q(0.5 * k, 0.5 * x); }

namespace {

// Rows of (VᵀV)⁻¹Vᵀ for the cubic V(i, j) = i^j, i = −m..m: the fit coefficients.
Eigen::MatrixXd sg_coefficients(int m) {
  const int w = 2 * m + 1;
  Eigen::MatrixXd v(w, 4);
  for (int i = 0; i < w; ++i) {
    const double s = i - m;
    v.row(i) << 1.0, s, s * s, s * s * s;
  }
  return (v.transpose() * v).ldlt().solve(v.transpose());
}

}  // namespace

SgResult savitzky_golay(const std::vector<double>& y, int m, double period_s,
                        const std::vector<std::size_t>& centres) {
  const Eigen::MatrixXd c = sg_coefficients(m);
  SgResult r;
  r.value.resize(centres.size());
  r.d1.resize(centres.size());
  r.d2.resize(centres.size());
  for (std::size_t k = 0; k < centres.size(); ++k) {
    const Eigen::Map<const Eigen::VectorXd> win(y.data() + centres[k] - m, 2 * m + 1);
    r.value[k] = c.row(0).dot(win);
    r.d1[k] = c.row(1).dot(win) / period_s;
    r.d2[k] = 2.0 * c.row(2).dot(win) / (period_s * period_s);
  }
  return r;
}

std::vector<double> sg_smooth(const std::vector<double>& y, int m,
                              const std::vector<std::size_t>& centres) {
  static thread_local int cached_m = -1;
  static thread_local Eigen::VectorXd c0;
  if (cached_m != m) {
    c0 = sg_coefficients(m).row(0).transpose();
    cached_m = m;
  }
  std::vector<double> out(centres.size());
  for (std::size_t k = 0; k < centres.size(); ++k) {
    out[k] = c0.dot(Eigen::Map<const Eigen::VectorXd>(y.data() + centres[k] - m, 2 * m + 1));
  }
  return out;
}

std::vector<double> sg_acceleration_kernel(int m) {
  const Eigen::MatrixXd c = sg_coefficients(m);
  const int w = 2 * m + 1;
  // g(i−1) − 2 g(i) + g(i+1) = 2 c2(i), solved from the left with g = 0 before the window.
  std::vector<double> g(w + 2, 0.0);  // g[k + 1] holds tap k (k = -1..w)
  for (int i = 0; i < w - 1; ++i) g[i + 2] = 2.0 * c(2, i) - g[i] + 2.0 * g[i + 1];
  return std::vector<double>(g.begin() + 1, g.begin() + 1 + w);
}

std::vector<double> filter_at(const std::vector<double>& s, const std::vector<double>& g,
                              const std::vector<std::size_t>& centres) {
  const std::size_t m = g.size() / 2;
  std::vector<double> out(centres.size());
  for (std::size_t k = 0; k < centres.size(); ++k) {
    const double* p = s.data() + centres[k] - m;
    double acc = 0.0;
    for (std::size_t j = 0; j < g.size(); ++j) acc += g[j] * p[j];
    out[k] = acc;
  }
  return out;
}

Whiteness whiteness_test(const std::vector<double>& e, int max_lag) {
  Whiteness w;
  const std::size_t n = e.size();
  double mean = 0.0;
  for (double v : e) mean += v;
  mean /= static_cast<double>(n);
  double r0 = 0.0;
  for (double v : e) r0 += (v - mean) * (v - mean);
  w.bound99 = 2.576 / std::sqrt(static_cast<double>(n));
  double q = 0.0;
  for (int lag = 1; lag <= max_lag && static_cast<std::size_t>(lag) < n; ++lag) {
    double r = 0.0;
    for (std::size_t k = lag; k < n; ++k) r += (e[k] - mean) * (e[k - lag] - mean);
    r = r0 > 0.0 ? r / r0 : 0.0;
    w.autocorrelation.push_back(r);
    w.lags_outside += std::abs(r) > w.bound99 ? 1 : 0;
    q += r * r / static_cast<double>(n - lag);
  }
  q *= static_cast<double>(n) * (n + 2.0);
  w.ljung_box_p = chi_square_p_value(q, static_cast<double>(w.autocorrelation.size()));
  return w;
}

CrossCorrelation cross_correlation(const std::vector<double>& e, const std::vector<double>& s,
                                   int max_lag) {
  CrossCorrelation out;
  const std::size_t n = e.size();
  double me = 0.0, ms = 0.0;
  for (std::size_t k = 0; k < n; ++k) me += e[k], ms += s[k];
  me /= n, ms /= n;
  double ne = 0.0, ns = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    ne += (e[k] - me) * (e[k] - me), ns += (s[k] - ms) * (s[k] - ms);
  out.bound99 = 2.576 / std::sqrt(static_cast<double>(n));
  if (ne <= 0.0 || ns <= 0.0) return out;
  const double norm = std::sqrt(ne * ns);
  for (int lag = -max_lag; lag <= max_lag; ++lag) {
    double r = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const long j = static_cast<long>(k) - lag;
      if (j >= 0 && j < static_cast<long>(n)) r += (e[k] - me) * (s[j] - ms);
    }
    r /= norm;
    if (std::abs(r) > out.max_abs) out.max_abs = std::abs(r), out.lag = lag;
  }
  return out;
}

double nrmse(const std::vector<double>& y, const std::vector<double>& y_hat) {
  double mean = 0.0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double num = 0.0, den = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    num += (y[k] - y_hat[k]) * (y[k] - y_hat[k]);
    den += (y[k] - mean) * (y[k] - mean);
  }
  return den > 0.0 ? std::sqrt(num / den) : INFINITY;
}

}  // namespace aero::sysid
