// LQR design math (thesis sec. 5.2, 6.5.2): Riccati solver, pole placement, pre-filter,
// observer, against textbook values and properties.
#include "aero/control/lqr.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "aero/config/plant_loader.h"
#include "aero/control/design.h"

namespace aero {
namespace {

using Eigen::MatrixXd;

LqrConfig aero_config() {
  const auto plant = config::load_plant(std::string(AERO_CONFIG_DIR) + "/plant/linear.pbtxt");
  LqrConfig c;
  c.a = *plant.a;
  c.b = *plant.b;
  return c;
}

// Cost matrix P of u = −Kx: (A−BK)ᵀP + P(A−BK) + Q + KᵀRK = 0, by Kronecker solve.
MatrixXd cost_matrix(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q, const MatrixXd& r,
                     const MatrixXd& k) {
  const MatrixXd ac = a - b * k;
  const int n = a.rows();
  // vec(AcᵀP + PAc) = (I⊗Acᵀ + Acᵀ⊗I) vec(P).
  MatrixXd kron = MatrixXd::Zero(n * n, n * n);
  for (int c = 0; c < n; ++c) kron.block(c * n, c * n, n, n) += ac.transpose();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      kron.block(i * n, j * n, n, n) += ac(j, i) * MatrixXd::Identity(n, n);
  const MatrixXd w = q + k.transpose() * r * k;
  const Eigen::VectorXd x =
      kron.fullPivLu().solve(-Eigen::Map<const Eigen::VectorXd>(w.data(), n * n));
  return Eigen::Map<const MatrixXd>(x.data(), n, n);
}

TEST(Riccati, DoubleIntegratorGivesTheTextbookGain) {
  // ẍ = u, Q = I, R = 1: S = [√3 1; 1 √3], K = [1 √3] (e.g. Anderson & Moore).
  MatrixXd a(2, 2), b(2, 1);
  a << 0, 1, 0, 0;
  b << 0, 1;
  const LqrDesign d = design_lqr(a, b, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_NEAR(d.k(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(d.k(0, 1), std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(d.s(0, 0), std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(d.s(0, 1), 1.0, 1e-12);
  EXPECT_LT(d.relative_residual, 1e-12);
  // Closed-loop poles: s² + √3 s + 1 = 0  →  −√3/2 ± j/2.
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(d.poles(i).real(), -std::sqrt(3.0) / 2.0, 1e-12);
    EXPECT_NEAR(std::abs(d.poles(i).imag()), 0.5, 1e-12);
  }
}

TEST(Riccati, ScalarCaseMatchesTheClosedForm) {
  // ẋ = a x + b u:  S = (a r + √(a² r² + b² q r)) / b².
  const double a = 0.7, b = 2.0, q = 3.0, r = 0.5;
  const MatrixXd s = solve_care(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
  EXPECT_NEAR(s(0, 0), (a * r + std::sqrt(a * a * r * r + b * b * q * r)) / (b * b), 1e-13);
}

TEST(Riccati, AeroDesignResidualBelow1e9AndGainIsOptimal) {
  const LqrControllerDesign d = design_lqr_controller(aero_config());
  EXPECT_LT(d.lqr.relative_residual, 1e-9);
  EXPECT_LT(d.plant_lqr.relative_residual, 1e-9);
  const LqrConfig c = aero_config();
  MatrixXd q = MatrixXd::Zero(6, 6), r = MatrixXd::Zero(2, 2);
  for (int i = 0; i < 6; ++i) q(i, i) = c.q_diag[i];
  for (int i = 0; i < 2; ++i) r(i, i) = c.r_diag[i];
  // The cost of the LQR gain is S itself; any perturbed gain costs more (property of Eq. 38).
  const MatrixXd p = cost_matrix(d.a_aug, d.b_aug, q, r, d.lqr.k);
  EXPECT_LT((p - d.lqr.s).norm() / d.lqr.s.norm(), 1e-8);
  for (int i = 0; i < 12; ++i) {
    MatrixXd k = d.lqr.k;
    k(i % 2, i / 2) *= 1.05;
    const MatrixXd pk = cost_matrix(d.a_aug, d.b_aug, q, r, k);
    EXPECT_GT(pk.trace(), d.lqr.s.trace());
  }
}

TEST(LqrDesign, ClosedLoopObserverAndPrefilterAreWhereTheDesignSays) {
  const LqrConfig c = aero_config();
  const LqrControllerDesign d = design_lqr_controller(c);
  // Closed loop of the augmented plant: eig(A_a − B_a K), all stable.
  const Eigen::VectorXcd cl =
      Eigen::EigenSolver<MatrixXd>(d.a_aug - d.b_aug * d.lqr.k).eigenvalues();
  EXPECT_LT(pole_mismatch(d.lqr.poles, cl), 1e-12);
  EXPECT_LT(cl.real().maxCoeff(), 0.0);
  // Observer: continuous poles 7x the plant-only loop, discrete ones exp(sT), placed exactly.
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(std::abs(d.observer_poles_continuous(i) - 7.0 * d.plant_lqr.poles(i)), 0.0, 1e-12);
  }
  const MatrixXd cm = (MatrixXd(2, 4) << 1, 0, 0, 0, 0, 1, 0, 0).finished();
  const Eigen::VectorXcd obs =
      Eigen::EigenSolver<MatrixXd>(d.observer_model.a - d.observer_gain * cm).eigenvalues();
  EXPECT_LT(pole_mismatch(d.observer_poles_discrete, obs), 1e-9);
  // The observer is faster than the loop: every discrete observer pole inside every loop pole.
  EXPECT_LT(obs.cwiseAbs().maxCoeff(),
            (d.plant_lqr.poles * c.control_period_s).array().exp().abs().minCoeff());
  // Pre-filter (Eq. 44): unit DC gain of the state-feedback loop without integrators.
  const MatrixXd dc =
      cm * (MatrixXd(c.b) * d.k_x - MatrixXd(c.a)).inverse() * MatrixXd(c.b) * d.prefilter;
  EXPECT_LT((dc - MatrixXd::Identity(2, 2)).norm(), 1e-10);
}

TEST(PolePlacement, DoubleIntegratorAndMimoCases) {
  MatrixXd a(2, 2), b(2, 1);
  a << 0, 1, 0, 0;
  b << 0, 1;
  Eigen::VectorXcd poles(2);
  poles << std::complex<double>(-1, 1), std::complex<double>(-1, -1);
  // s² + k2 s + k1 = s² + 2s + 2.
  const MatrixXd k = place_poles(a, b, poles);
  EXPECT_NEAR(k(0, 0), 2.0, 1e-12);
  EXPECT_NEAR(k(0, 1), 2.0, 1e-12);
  // MIMO: the AERO design model with mixed real and complex poles.
  const LqrConfig c = aero_config();
  Eigen::VectorXcd p4(4);
  p4 << -3.0, -4.0, std::complex<double>(-2, 1.5), std::complex<double>(-2, -1.5);
  const MatrixXd k4 = place_poles(c.a, c.b, p4);
  const Eigen::VectorXcd got =
      Eigen::EigenSolver<MatrixXd>(MatrixXd(c.a) - MatrixXd(c.b) * k4).eigenvalues();
  EXPECT_LT(pole_mismatch(p4, got), 1e-9);
}

TEST(LqrDesign, ImpossibleTuningsNameTheParameter) {
  const auto message = [](const LqrConfig& c) {
    try {
      design_lqr_controller(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  LqrConfig c = aero_config();
  c.r_diag = {0.01, 0.0};
  EXPECT_EQ(message(c).rfind("lqr: r_diag", 0), 0u) << message(c);
  c = aero_config();
  c.b.row(3).setZero();  // no yaw authority: uncontrollable
  EXPECT_EQ(message(c).rfind("lqr: design_model", 0), 0u) << message(c);
  EXPECT_NE(message(c).find("not controllable"), std::string::npos);
  c = aero_config();
  c.q_diag[5] = 0.0;
  EXPECT_EQ(message(c).rfind("lqr: q_diag", 0), 0u) << message(c);
}

}  // namespace
}  // namespace aero
