#include "aero/control/qp.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace aero {
namespace {

using WorkMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kQpMaxVariables, kQpMaxVariables>;

}  // namespace

QuadraticProgram::QuadraticProgram(const Eigen::MatrixXd& e, const Eigen::MatrixXd& m)
    : e_(e), m_(m) {
  const auto n = e.rows();
  if (n == 0 || e.cols() != n) throw std::invalid_argument("qp: E must be square and non-empty");
  if (n > kQpMaxVariables) {
    throw std::invalid_argument("qp: at most " + std::to_string(kQpMaxVariables) + " variables");
  }
  if (m.cols() != n) throw std::invalid_argument("qp: M must have one column per variable");
  if (m.rows() > kQpMaxConstraints) {
    throw std::invalid_argument("qp: at most " + std::to_string(kQpMaxConstraints) +
                                " constraints");
  }
  if (!e.allFinite() || !m.allFinite()) throw std::invalid_argument("qp: E and M must be finite");
  if ((e - e.transpose()).norm() > 1e-9 * std::max(1.0, e.norm())) {
    throw std::invalid_argument("qp: E must be symmetric");
  }
  e_ = 0.5 * (e + e.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(e_);
  if (!(es.eigenvalues().minCoeff() > 1e-12 * std::max(1.0, es.eigenvalues().maxCoeff()))) {
    throw std::invalid_argument("qp: E must be positive definite");
  }
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    if (m.row(i).norm() == 0.0) {
      throw std::invalid_argument("qp: row " + std::to_string(i) + " of M is zero");
    }
  }
  e_inv_ = e_.llt().solve(Eigen::MatrixXd::Identity(n, n));
  e_inv_ = 0.5 * (e_inv_ + e_inv_.transpose());
  m_e_inv_ = m_ * e_inv_;
  p_ = m_e_inv_ * m_.transpose();
}

QpResult QuadraticProgram::solve(const QpVector& h, const QpConstraintVector& gamma,
                                 QpSolver solver, const QpVector& feasible_start,
                                 int max_iterations, double tolerance) const {
  QpResult r;
  const Eigen::Index n = e_.rows(), nc = m_.rows();
  r.x.resize(n);
  r.lambda.setZero(nc);
  r.x.noalias() = -e_inv_ * h;
  // The unconstrained optimum x0 = −E⁻¹H (Eq. 104, first term) is the answer when feasible.
  QpConstraintVector slack(nc);
  slack.noalias() = m_ * r.x;
  slack -= gamma;
  if (nc == 0 || slack.maxCoeff() <= tolerance * (1.0 + gamma.cwiseAbs().maxCoeff())) {
    r.status = QpStatus::kUnconstrained;
    return r;
  }
  if (solver == QpSolver::kHildreth) {
    hildreth(h, gamma, max_iterations, tolerance, r);
  } else {
    active_set(h, gamma, feasible_start, max_iterations, tolerance, r);
  }
  return r;
}

void QuadraticProgram::active_set(const QpVector& h, const QpConstraintVector& gamma,
                                  const QpVector& start, int max_iterations, double tolerance,
                                  QpResult& r) const {
  const Eigen::Index n = e_.rows(), nc = m_.rows();
  r.x = start;
  QpConstraintVector slack(nc);
  slack.noalias() = m_ * r.x;
  slack -= gamma;
  const double scale = 1.0 + gamma.cwiseAbs().maxCoeff();
  if (slack.maxCoeff() > 1e-9 * scale) {
    r.status = QpStatus::kInfeasibleStart;
    return;
  }
  int working[kQpMaxVariables];
  int nw = 0;
  QpVector g(n), p(n), lambda_w, rhs;
  WorkMatrix s;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kQpMaxVariables, kQpMaxVariables>
      mw_einv;
  r.status = QpStatus::kIterationLimit;
  // After a full, unblocked step x is the minimiser on W up to rounding; with nearly parallel
  // constraints (successive input constraints of a horizon) a recomputed p is rounding noise
  // and must not trigger another step.
  bool at_working_set_minimum = false;
  for (int it = 0; it < max_iterations; ++it) {
    r.iterations = it + 1;
    g.noalias() = e_ * r.x;
    g += h;
    // Equality-constrained step on W: p = −E⁻¹(g + M_Wᵀ λ_W) with M_W p = 0.
    p.noalias() = -e_inv_ * g;
    lambda_w.resize(nw);
    if (nw > 0) {
      mw_einv.resize(nw, n);
      for (int a = 0; a < nw; ++a) mw_einv.row(a) = m_e_inv_.row(working[a]);
      s.resize(nw, nw);
      for (int a = 0; a < nw; ++a) {
        for (int b = 0; b < nw; ++b) s(a, b) = p_(working[a], working[b]);
      }
      rhs.noalias() = -mw_einv * g;
      lambda_w = s.ldlt().solve(rhs);
      p.noalias() -= mw_einv.transpose() * lambda_w;
    }
    if (at_working_set_minimum ||
        p.cwiseAbs().maxCoeff() <= tolerance * (1.0 + r.x.cwiseAbs().maxCoeff())) {
      at_working_set_minimum = false;
      int most_negative = -1;
      double min_lambda = -tolerance * (1.0 + (nw > 0 ? lambda_w.cwiseAbs().maxCoeff() : 0.0));
      for (int a = 0; a < nw; ++a) {
        if (lambda_w(a) < min_lambda) min_lambda = lambda_w(a), most_negative = a;
      }
      if (most_negative < 0) {
        r.lambda.setZero();
        for (int a = 0; a < nw; ++a) r.lambda(working[a]) = std::max(0.0, lambda_w(a));
        r.status = QpStatus::kOptimal;
        return;
      }
      for (int a = most_negative; a + 1 < nw; ++a) working[a] = working[a + 1];
      --nw;
      continue;
    }
    // Longest step along p that keeps every constraint outside W satisfied.
    double alpha = 1.0;
    int blocking = -1;
    for (Eigen::Index i = 0; i < nc; ++i) {
      if (std::find(working, working + nw, static_cast<int>(i)) != working + nw) continue;
      const double mp = m_.row(i).dot(p);
      if (mp <= 1e-14 * (1.0 + m_.row(i).cwiseAbs().maxCoeff() * p.cwiseAbs().maxCoeff())) {
        continue;
      }
      const double step = std::max(0.0, (gamma(i) - m_.row(i).dot(r.x)) / mp);
      if (step < alpha) alpha = step, blocking = static_cast<int>(i);
    }
    r.x += alpha * p;
    if (blocking >= 0 && nw < n) working[nw++] = blocking;
    at_working_set_minimum = blocking < 0;
  }
}

void QuadraticProgram::hildreth(const QpVector& h, const QpConstraintVector& gamma,
                                int max_iterations, double tolerance, QpResult& r) const {
  const Eigen::Index nc = m_.rows();
  // K = γ + M E⁻¹ H.
  QpConstraintVector k(nc);
  k.noalias() = m_e_inv_ * h;
  k += gamma;
  QpConstraintVector& lambda = r.lambda;
  lambda.setZero(nc);
  r.status = QpStatus::kIterationLimit;
  const double scale = 1.0 + k.cwiseAbs().maxCoeff();
  for (int it = 0; it < max_iterations; ++it) {
    r.iterations = it + 1;
    double change = 0.0;
    for (Eigen::Index i = 0; i < nc; ++i) {
      const double w = -(k(i) + p_.row(i).dot(lambda) - p_(i, i) * lambda(i)) / p_(i, i);
      const double next = std::max(0.0, w);
      change += (next - lambda(i)) * (next - lambda(i));
      lambda(i) = next;
    }
    if (std::sqrt(change) <= tolerance * scale) {
      r.status = QpStatus::kOptimal;
      break;
    }
  }
  // x = −E⁻¹(H + Mᵀλ) = x0 − (M E⁻¹)ᵀ λ   (Eq. 104).
  r.x.noalias() = -e_inv_ * h;
  r.x.noalias() -= m_e_inv_.transpose() * lambda;
}

double qp_kkt_residual(const Eigen::MatrixXd& e, const Eigen::MatrixXd& m, const QpVector& h,
                       const QpConstraintVector& gamma, const QpResult& r) {
  const Eigen::VectorXd stationarity = e * r.x + h + m.transpose() * r.lambda;
  double worst = stationarity.cwiseAbs().maxCoeff();
  const Eigen::VectorXd slack = m * r.x - gamma;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    worst = std::max(worst, std::max(0.0, slack(i)));
    worst = std::max(worst, std::max(0.0, -r.lambda(i)));
    worst = std::max(worst, std::abs(r.lambda(i) * slack(i)));
  }
  return worst;
}

}  // namespace aero
