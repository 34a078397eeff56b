// Quadratic programming of the constrained MPC (thesis sec. 5.3.6): both solvers against the
// thesis' worked example, the unconstrained optimum and the KKT conditions.
#include "aero/control/qp.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

namespace aero {
namespace {

// Eq. 105-110: F = 2x1² − 2x1 + 3x2² − 4x2, x2 − 1.5x1 ≥ 2, x1 + x2 ≥ 8.
struct ThesisExample {
  Eigen::MatrixXd e = (Eigen::MatrixXd(2, 2) << 4, 0, 0, 6).finished();
  Eigen::MatrixXd m = (Eigen::MatrixXd(2, 2) << 1.5, -1, -1, -1).finished();
  QpVector h = (QpVector(2) << -2, -4).finished();
  QpConstraintVector gamma = (QpConstraintVector(2) << -2, -8).finished();
  QpVector start = (QpVector(2) << 0, 10).finished();  // feasible: 10 ≥ 2, 10 ≥ 8
};

TEST(QuadraticProgram, ThesisWorkedExampleGives2_4And5_6) {
  const ThesisExample ex;
  const QuadraticProgram qp(ex.e, ex.m);
  for (QpSolver solver : {QpSolver::kActiveSet, QpSolver::kHildreth}) {
    const QpResult r = qp.solve(ex.h, ex.gamma, solver, ex.start, 2000, 1e-13);
    EXPECT_EQ(r.status, QpStatus::kOptimal);
    EXPECT_NEAR(r.x(0), 2.4, 1e-8);  // Eq. 115
    EXPECT_NEAR(r.x(1), 5.6, 1e-8);
    // Eq. 113: λ = (8.8, 20.8), both constraints active.
    EXPECT_NEAR(r.lambda(0), 8.8, 1e-6);
    EXPECT_NEAR(r.lambda(1), 20.8, 1e-6);
    EXPECT_LT(qp_kkt_residual(ex.e, ex.m, ex.h, ex.gamma, r), 1e-6);
  }
}

TEST(QuadraticProgram, NoActiveConstraintReturnsTheUnconstrainedOptimum) {
  const ThesisExample ex;
  const QuadraticProgram qp(ex.e, ex.m);
  QpConstraintVector loose(2);
  loose << 100, 100;
  const QpResult r = qp.solve(ex.h, loose, QpSolver::kActiveSet, ex.start);
  EXPECT_EQ(r.status, QpStatus::kUnconstrained);
  EXPECT_EQ(r.iterations, 0);
  // Eq. 111: x0 = −E⁻¹H = (0.5, 0.6667).
  EXPECT_NEAR(r.x(0), 0.5, 1e-15);
  EXPECT_NEAR(r.x(1), 4.0 / 6.0, 1e-15);
  EXPECT_EQ(r.lambda.cwiseAbs().maxCoeff(), 0.0);
}

// Random strictly convex problems with box-like and coupled constraints, feasible at 0.
TEST(QuadraticProgram, ActiveSetMeetsKktTo1e8OnRandomProblems) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  int constrained = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 9, nc = 3 * n;
    Eigen::MatrixXd g(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) g(i, j) = n01(rng);
    const Eigen::MatrixXd e = g * g.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd m(nc, n);
    for (int i = 0; i < nc; ++i)
      for (int j = 0; j < n; ++j) m(i, j) = n01(rng);
    QpVector h(n);
    for (int i = 0; i < n; ++i) h(i) = 5.0 * n01(rng);
    QpConstraintVector gamma(nc);
    for (int i = 0; i < nc; ++i) gamma(i) = 0.1 + std::abs(n01(rng));
    const QuadraticProgram qp(e, m);
    const QpResult r = qp.solve(h, gamma, QpSolver::kActiveSet, QpVector::Zero(n), 500, 1e-12);
    ASSERT_EQ(r.status == QpStatus::kOptimal || r.status == QpStatus::kUnconstrained, true)
        << "trial " << trial;
    constrained += r.status == QpStatus::kOptimal;
    EXPECT_LT(qp_kkt_residual(e, m, h, gamma, r), 1e-8) << "trial " << trial;
    // Property: no feasible point nearby is better (first-order optimality is global here).
    const double j_opt = 0.5 * r.x.dot(e * r.x) + r.x.dot(h);
    for (int k = 0; k < 20; ++k) {
      Eigen::VectorXd y = r.x;
      for (int i = 0; i < n; ++i) y(i) += 1e-3 * n01(rng);
      if (((m * y).array() > gamma.array()).any()) continue;
      EXPECT_GE(0.5 * y.dot(e * y) + y.dot(h), j_opt - 1e-12);
    }
  }
  EXPECT_GT(constrained, 100);  // the test exercised the active set, not only x0
}

TEST(QuadraticProgram, HildrethAgreesWithActiveSetGivenEnoughSweeps) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 4, nc = 8;
    Eigen::MatrixXd g = Eigen::MatrixXd::Random(n, n);
    const Eigen::MatrixXd e = g * g.transpose() + Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd m(nc, n);
    for (int i = 0; i < nc; ++i)
      for (int j = 0; j < n; ++j) m(i, j) = n01(rng);
    QpVector h(n);
    for (int i = 0; i < n; ++i) h(i) = 5.0 * n01(rng);
    QpConstraintVector gamma(nc);
    for (int i = 0; i < nc; ++i) gamma(i) = 0.1 + std::abs(n01(rng));
    const QuadraticProgram qp(e, m);
    const QpResult a = qp.solve(h, gamma, QpSolver::kActiveSet, QpVector::Zero(n));
    const QpResult b = qp.solve(h, gamma, QpSolver::kHildreth, QpVector::Zero(n), 20000, 1e-14);
    EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial;
  }
}

TEST(QuadraticProgram, RejectsAnIndefiniteHessian) {
  Eigen::MatrixXd e(2, 2);
  e << 1, 0, 0, -1;
  EXPECT_THROW(QuadraticProgram(e, Eigen::MatrixXd::Identity(2, 2)), std::invalid_argument);
}

TEST(QuadraticProgram, ActiveSetReportsAnInfeasibleStart) {
  const ThesisExample ex;
  const QuadraticProgram qp(ex.e, ex.m);
  const QpResult r = qp.solve(ex.h, ex.gamma, QpSolver::kActiveSet, QpVector::Zero(2));
  EXPECT_EQ(r.status, QpStatus::kInfeasibleStart);
}

}  // namespace
}  // namespace aero
