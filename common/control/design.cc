#include "aero/control/design.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/KroneckerProduct>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

namespace aero {
namespace {

using Eigen::MatrixXcd;
using Eigen::VectorXd;

int numerical_rank(const MatrixXd& m) {
  if (m.size() == 0) return 0;
  Eigen::JacobiSVD<MatrixXd> svd(m);
  const VectorXd& sv = svd.singularValues();
  const double tol = std::max(m.rows(), m.cols()) * 1e-10 * std::max(1.0, sv(0));
  return static_cast<int>((sv.array() > tol).count());
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

void check_pair(const MatrixXd& a, const MatrixXd& b, const char* who) {
  require(a.rows() == a.cols() && a.rows() > 0, std::string(who) + ": A must be square");
  require(b.rows() == a.rows() && b.cols() > 0, std::string(who) + ": B must have A's rows");
  require(a.allFinite() && b.allFinite(), std::string(who) + ": A and B must be finite");
}

// Solves Acᵀ X + X Ac + W = 0 through the Kronecker form (n ≤ ~12 here, so n² unknowns).
MatrixXd solve_lyapunov(const MatrixXd& ac, const MatrixXd& w) {
  const Eigen::Index n = ac.rows();
  const MatrixXd eye = MatrixXd::Identity(n, n);
  const MatrixXd big =
      Eigen::kroneckerProduct(eye, ac.transpose()) + Eigen::kroneckerProduct(ac.transpose(), eye);
  const VectorXd rhs = -Eigen::Map<const VectorXd>(w.data(), n * n);
  const VectorXd x = big.fullPivLu().solve(rhs);
  MatrixXd out = Eigen::Map<const MatrixXd>(x.data(), n, n);
  return 0.5 * (out + out.transpose());
}

}  // namespace

int controllability_rank(const MatrixXd& a, const MatrixXd& b) {
  check_pair(a, b, "controllability_rank");
  const Eigen::Index n = a.rows(), m = b.cols();
  MatrixXd con(n, n * m);
  MatrixXd block = b;
  for (Eigen::Index i = 0; i < n; ++i) {
    con.middleCols(i * m, m) = block;
    block = a * block;
  }
  return numerical_rank(con);
}

int observability_rank(const MatrixXd& a, const MatrixXd& c) {
  return controllability_rank(a.transpose(), c.transpose());
}

DiscreteModel discretize(const MatrixXd& a, const MatrixXd& b, double period_s) {
  check_pair(a, b, "discretize");
  require(period_s > 0.0 && std::isfinite(period_s), "discretize: period_s must be > 0");
  const Eigen::Index n = a.rows(), m = b.cols();
  MatrixXd aug = MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = a * period_s;
  aug.topRightCorner(n, m) = b * period_s;
  const MatrixXd e = aug.exp();
  return {e.topLeftCorner(n, n), e.topRightCorner(n, m), period_s};
}

MatrixXd solve_care(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q, const MatrixXd& r) {
  check_pair(a, b, "solve_care");
  const Eigen::Index n = a.rows(), m = b.cols();
  require(q.rows() == n && q.cols() == n, "solve_care: Q must be n x n");
  require(r.rows() == m && r.cols() == m, "solve_care: R must be m x m");
  require((q - q.transpose()).norm() <= 1e-12 * std::max(1.0, q.norm()),
          "solve_care: Q must be symmetric");
  require((r - r.transpose()).norm() <= 1e-12 * std::max(1.0, r.norm()),
          "solve_care: R must be symmetric");
  Eigen::SelfAdjointEigenSolver<MatrixXd> qe(q), re(r);
  require(qe.eigenvalues().minCoeff() >= -1e-12 * std::max(1.0, q.norm()),
          "solve_care: Q must be positive semidefinite");
  require(re.eigenvalues().minCoeff() > 0.0, "solve_care: R must be positive definite");

  const MatrixXd g = b * r.ldlt().solve(b.transpose());
  MatrixXd z(2 * n, 2 * n);
  z << a, -g, -q, -a.transpose();
  // Scaled Newton iteration for sign(H): Z ← (cZ + (cZ)⁻¹)/2, c = |det Z|^(−1/2n).
  bool converged = false;
  for (int it = 0; it < 100 && !converged; ++it) {
    Eigen::PartialPivLU<MatrixXd> lu(z);
    const double det = std::abs(lu.determinant());
    require(det > 0.0 && std::isfinite(det),
            "solve_care: the Hamiltonian has eigenvalues on the imaginary axis "
            "((A, B) not stabilisable or (A, Q) not detectable)");
    const double c = std::pow(det, -1.0 / (2.0 * n));
    const MatrixXd next = 0.5 * (c * z + lu.inverse() / c);
    converged = (next - z).lpNorm<1>() <= 1e-13 * next.lpNorm<1>();
    z = next;
  }
  const MatrixXd eye = MatrixXd::Identity(n, n);
  MatrixXd lhs(2 * n, n), rhs(2 * n, n);
  lhs << z.topRightCorner(n, n), z.bottomRightCorner(n, n) + eye;
  rhs << z.topLeftCorner(n, n) + eye, z.bottomLeftCorner(n, n);
  MatrixXd s = lhs.colPivHouseholderQr().solve(-rhs);
  s = 0.5 * (s + s.transpose());
  require(s.allFinite(), "solve_care: no stabilising solution");

  // Newton-Kleinman polish: K = R⁻¹BᵀS, (A−BK)ᵀS' + S'(A−BK) + Q + KᵀRK = 0.
  for (int it = 0; it < 8; ++it) {
    const MatrixXd k = r.ldlt().solve(b.transpose() * s);
    const MatrixXd ac = a - b * k;
    const MatrixXd next = solve_lyapunov(ac, q + k.transpose() * r * k);
    const double change = (next - s).norm();
    s = next;
    if (change <= 1e-15 * std::max(1.0, s.norm())) break;
  }
  Eigen::EigenSolver<MatrixXd> es(a - g * s);
  require(es.eigenvalues().real().maxCoeff() < 0.0,
          "solve_care: no stabilising solution ((A, B) not stabilisable)");
  return s;
}

double care_relative_residual(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q,
                              const MatrixXd& r, const MatrixXd& s) {
  const MatrixXd sgs = s * b * r.ldlt().solve(b.transpose()) * s;
  const MatrixXd res = a.transpose() * s + s * a - sgs + q;
  return res.norm() / std::max(1.0, q.norm() + sgs.norm());
}

LqrDesign design_lqr(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q, const MatrixXd& r) {
  check_pair(a, b, "design_lqr");
  const int rank = controllability_rank(a, b);
  require(rank == a.rows(), "design_lqr: (A, B) is not controllable (rank " + std::to_string(rank) +
                                " < " + std::to_string(a.rows()) + ")");
  LqrDesign d;
  d.s = solve_care(a, b, q, r);
  d.k = r.ldlt().solve(b.transpose() * d.s);
  d.poles = Eigen::EigenSolver<MatrixXd>(a - b * d.k).eigenvalues();
  d.relative_residual = care_relative_residual(a, b, q, r, d.s);
  return d;
}

double pole_mismatch(const VectorXcd& requested, const VectorXcd& actual) {
  if (requested.size() != actual.size()) return INFINITY;
  std::vector<bool> used(actual.size(), false);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < requested.size(); ++i) {
    double best = INFINITY;
    Eigen::Index best_j = -1;
    for (Eigen::Index j = 0; j < actual.size(); ++j) {
      const double d = std::abs(requested(i) - actual(j));
      if (!used[j] && d < best) best = d, best_j = j;
    }
    used[best_j] = true;
    worst = std::max(worst, best / std::max(1.0, std::abs(requested(i))));
  }
  return worst;
}

MatrixXd place_poles(const MatrixXd& a, const MatrixXd& b, const VectorXcd& poles) {
  check_pair(a, b, "place_poles");
  const Eigen::Index n = a.rows(), m = b.cols();
  require(poles.size() == n, "place_poles: need one pole per state");
  require(poles.allFinite(), "place_poles: poles must be finite");
  const int rank = controllability_rank(a, b);
  require(rank == n, "place_poles: (A, B) is not controllable (rank " + std::to_string(rank) +
                         " < " + std::to_string(n) + ")");

  // Pole groups: a real pole, or a complex one with Im > 0 standing for its pair.
  std::vector<std::complex<double>> groups;
  std::vector<bool> taken(n, false);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (taken[i]) continue;
    taken[i] = true;
    const std::complex<double> p = poles(i);
    if (std::abs(p.imag()) <= 1e-12 * std::max(1.0, std::abs(p))) {
      groups.emplace_back(p.real(), 0.0);
      continue;
    }
    Eigen::Index mate = -1;
    for (Eigen::Index j = i + 1; j < n && mate < 0; ++j) {
      if (!taken[j] && std::abs(poles(j) - std::conj(p)) <= 1e-9 * std::max(1.0, std::abs(p))) {
        mate = j;
      }
    }
    require(mate >= 0, "place_poles: complex pole without its conjugate");
    taken[mate] = true;
    groups.emplace_back(p.real(), std::abs(p.imag()));
  }

  // Candidate directions for h: unit vectors, then normalised sums and differences.
  std::vector<VectorXd> candidates;
  for (Eigen::Index i = 0; i < m; ++i) candidates.push_back(VectorXd::Unit(m, i));
  for (Eigen::Index i = 0; i < m; ++i) {
    for (Eigen::Index j = i + 1; j < m; ++j) {
      candidates.push_back((VectorXd::Unit(m, i) + VectorXd::Unit(m, j)) / std::sqrt(2.0));
      candidates.push_back((VectorXd::Unit(m, i) - VectorXd::Unit(m, j)) / std::sqrt(2.0));
    }
  }

  MatrixXd v(n, 0), h(m, 0);
  const MatrixXcd ac = a.cast<std::complex<double>>();
  const MatrixXcd bc = b.cast<std::complex<double>>();
  for (const auto& lambda : groups) {
    const MatrixXcd shifted = ac - lambda * MatrixXcd::Identity(n, n);
    Eigen::FullPivLU<MatrixXcd> lu(shifted);
    require(lu.isInvertible() && lu.rcond() > 1e-13,
            "place_poles: a requested pole equals an open-loop eigenvalue");
    const bool complex_pair = lambda.imag() != 0.0;
    const Eigen::Index cols = complex_pair ? 2 : 1;
    double best_score = -1.0;
    MatrixXd best_v, best_h;
    for (const VectorXd& cand : candidates) {
      const Eigen::VectorXcd vc = lu.solve(bc * cand.cast<std::complex<double>>());
      MatrixXd nv(n, cols), nh = MatrixXd::Zero(m, cols);
      nv.col(0) = vc.real();
      nh.col(0) = cand;
      if (complex_pair) nv.col(1) = vc.imag();
      // Normalise columns (K V = H is invariant to a common column scale).
      for (Eigen::Index c = 0; c < cols; ++c) {
        const double norm = nv.col(c).norm();
        if (norm > 0) nv.col(c) /= norm, nh.col(c) /= norm;
      }
      MatrixXd trial(n, v.cols() + cols);
      trial << v, nv;
      const double score = Eigen::JacobiSVD<MatrixXd>(trial).singularValues().minCoeff();
      if (score > best_score) best_score = score, best_v = nv, best_h = nh;
    }
    MatrixXd v2(n, v.cols() + cols), h2(m, h.cols() + cols);
    v2 << v, best_v;
    h2 << h, best_h;
    v = v2;
    h = h2;
  }
  Eigen::FullPivLU<MatrixXd> vlu(v);
  require(vlu.isInvertible() && vlu.rcond() > 1e-14,
          "place_poles: no well-conditioned eigenvector basis for these poles");
  // K V = H  ⇔  Vᵀ Kᵀ = Hᵀ.
  const MatrixXd k = v.transpose().fullPivLu().solve(h.transpose()).transpose();
  const VectorXcd placed = Eigen::EigenSolver<MatrixXd>(a - b * k).eigenvalues();
  require(pole_mismatch(poles, placed) < 1e-6, "place_poles: the placed poles miss the request");
  return k;
}

MatrixXd place_observer_poles(const MatrixXd& a, const MatrixXd& c, const VectorXcd& poles) {
  return place_poles(a.transpose(), c.transpose(), poles).transpose();
}

}  // namespace aero
