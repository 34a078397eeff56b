#include "aero/tuner/search.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace aero::tuner {
namespace {

// splitmix64 → uniform → Box-Muller: the same numbers on every platform and library.
class Normal {
 public:
  explicit Normal(std::uint64_t seed) : state_(seed) {}
  double operator()() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double u1 = uniform(), u2 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * 3.14159265358979323846 * u2;
    spare_ = r * std::sin(a);
    have_spare_ = true;
    return r * std::cos(a);
  }

 private:
  double uniform() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  std::uint64_t state_;
  double spare_ = 0.0;
  bool have_spare_ = false;
};

Eigen::VectorXd clip(const Eigen::VectorXd& x) { return x.cwiseMax(0.0).cwiseMin(1.0); }

}  // namespace

SearchResult minimise(const BatchObjective& f, const Eigen::VectorXd& x0, const SearchOptions& o,
                      const std::function<void(const SearchProgress&)>& progress) {
  const int n = static_cast<int>(x0.size());
  if (n < 1 || o.evaluations < 1 || !(o.sigma0 > 0.0)) {
    throw std::invalid_argument("minimise: needs a point, a budget and a positive step");
  }
  const int lambda = o.population > 1 ? o.population : 4 + static_cast<int>(3.0 * std::log(n));
  const int mu = lambda / 2;
  Eigen::VectorXd w(mu);
  for (int i = 0; i < mu; ++i) w[i] = std::log(mu + 0.5) - std::log(i + 1.0);
  w /= w.sum();
  const double mueff = 1.0 / w.squaredNorm();
  const double cc = (4.0 + mueff / n) / (n + 4.0 + 2.0 * mueff / n);
  const double cs = (mueff + 2.0) / (n + mueff + 5.0);
  const double c1 = 2.0 / ((n + 1.3) * (n + 1.3) + mueff);
  const double cmu =
      std::min(1.0 - c1, 2.0 * (mueff - 2.0 + 1.0 / mueff) / ((n + 2.0) * (n + 2.0) + mueff));
  const double damps = 1.0 + 2.0 * std::max(0.0, std::sqrt((mueff - 1.0) / (n + 1.0)) - 1.0) + cs;
  const double chi_n = std::sqrt(double(n)) * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));

  SearchResult result;
  result.best_x = clip(x0);
  result.best_f = f({result.best_x}).at(0);
  result.evaluations = 1;
  Eigen::VectorXd mean = result.best_x, pc = Eigen::VectorXd::Zero(n),
                  ps = Eigen::VectorXd::Zero(n), d = Eigen::VectorXd::Ones(n);
  Eigen::MatrixXd c = Eigen::MatrixXd::Identity(n, n), b = Eigen::MatrixXd::Identity(n, n);
  double sigma = o.sigma0;
  Normal normal(o.seed);
  if (progress) progress({0, result.evaluations, result.best_f, sigma});
  for (int g = 1; result.evaluations + lambda <= o.evaluations; ++g) {
    std::vector<Eigen::VectorXd> x(lambda);
    for (int k = 0; k < lambda; ++k) {
      Eigen::VectorXd z(n);
      for (int i = 0; i < n; ++i) z[i] = normal();
      x[k] = clip(mean + sigma * (b * d.asDiagonal() * z));
    }
    const std::vector<double> fx = f(x);
    result.evaluations += lambda;
    result.generations = g;
    std::vector<int> order(lambda);
    std::iota(order.begin(), order.end(), 0);
    // NaN counts as rejected; ties keep the sampling order (stable: deterministic).
    const auto value = [&](int k) {
      return std::isnan(fx[k]) ? std::numeric_limits<double>::infinity() : fx[k];
    };
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b2) { return value(a) < value(b2); });
    if (value(order[0]) < result.best_f) {
      result.best_f = value(order[0]);
      result.best_x = x[order[0]];
    }
    // The update, with the repaired (clipped) points: what was evaluated is what is learnt.
    const Eigen::VectorXd old = mean;
    mean.setZero();
    for (int i = 0; i < mu; ++i) mean += w[i] * x[order[i]];
    const Eigen::VectorXd yw = (mean - old) / sigma;
    const Eigen::MatrixXd c_inv_sqrt = b * d.cwiseInverse().asDiagonal() * b.transpose();
    ps = (1.0 - cs) * ps + std::sqrt(cs * (2.0 - cs) * mueff) * (c_inv_sqrt * yw);
    const double ps_norm = ps.norm() / std::sqrt(1.0 - std::pow(1.0 - cs, 2.0 * g));
    const bool hsig = ps_norm / chi_n < 1.4 + 2.0 / (n + 1.0);
    pc = (1.0 - cc) * pc + (hsig ? std::sqrt(cc * (2.0 - cc) * mueff) : 0.0) * yw;
    Eigen::MatrixXd rank_mu = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < mu; ++i) {
      const Eigen::VectorXd y = (x[order[i]] - old) / sigma;
      rank_mu += w[i] * y * y.transpose();
    }
    c = (1.0 - c1 - cmu) * c + c1 * (pc * pc.transpose() + (hsig ? 0.0 : cc * (2.0 - cc)) * c) +
        cmu * rank_mu;
    c = 0.5 * (c + c.transpose()).eval();
    sigma *= std::exp((cs / damps) * (ps.norm() / chi_n - 1.0));
    sigma = std::min(sigma, 1.0);  // the box is the unit: a larger step only clips
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
    b = eig.eigenvectors();
    d = eig.eigenvalues().cwiseMax(1e-20).cwiseSqrt();
    if (progress) progress({g, result.evaluations, result.best_f, sigma});
    if (sigma * d.maxCoeff() < 1e-6) break;  // converged to a point
  }
  return result;
}

}  // namespace aero::tuner
