// Laguerre MPC (thesis sec. 5.3, 6.5.3): basis, prediction, cost, observer, constraints.
#include "aero/control/mpc.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "aero/config/plant_loader.h"
#include "aero/control/laguerre.h"

namespace aero {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

MpcConfig aero_config() {
  const auto plant = config::load_plant(std::string(AERO_CONFIG_DIR) + "/plant/linear.pbtxt");
  MpcConfig c;
  c.a = *plant.a;
  c.b = *plant.b;
  c.input_weight = {0.001, 0.001};
  c.du_max_v = 12.0;
  return c;
}

TEST(Laguerre, BasisIsOrthonormalAndStartsAtEq120) {
  const LaguerreBasis l = laguerre_basis(0.85, 5);
  const double beta = 1.0 - 0.85 * 0.85;
  for (int j = 0; j < 5; ++j) EXPECT_NEAR(l.l0(j), std::sqrt(beta) * std::pow(-0.85, j), 1e-15);
  const MatrixXd seq = laguerre_sequence(l, 3000);
  EXPECT_LT((seq * seq.transpose() - MatrixXd::Identity(5, 5)).norm(), 1e-10);
  EXPECT_THROW(laguerre_basis(1.0, 5), std::invalid_argument);
  EXPECT_THROW(laguerre_basis(0.0, 5), std::invalid_argument);
  EXPECT_THROW(laguerre_basis(0.5, 0), std::invalid_argument);
}

// J(η) by simulating the augmented model (Eq. 59) with Δu(k+i) = L(i)ᵀη, as the cost is
// defined, independently of Ω and Ψ.
double simulated_cost(const MpcConfig& c, const MpcDesign& d, const VectorXd& x0,
                      const VectorXd& eta) {
  const LaguerreBasis l1 = laguerre_basis(c.laguerre_a[0], c.laguerre_n[0]);
  const LaguerreBasis l2 = laguerre_basis(c.laguerre_a[1], c.laguerre_n[1]);
  const MatrixXd s1 = laguerre_sequence(l1, c.prediction_horizon);
  const MatrixXd s2 = laguerre_sequence(l2, c.prediction_horizon);
  VectorXd x = x0;
  double j = 0.0;
  for (int i = 0; i < c.prediction_horizon; ++i) {
    const Eigen::Vector2d du(s1.col(i).dot(eta.head(l1.n)), s2.col(i).dot(eta.tail(l2.n)));
    x = d.a * x + d.b * du;
    j += c.output_weight[0] * x(4) * x(4) + c.output_weight[1] * x(5) * x(5);
  }
  j += c.input_weight[0] * eta.head(l1.n).squaredNorm() +
       c.input_weight[1] * eta.tail(l2.n).squaredNorm();
  return j;
}

TEST(MpcDesign, OmegaAndPsiGiveTheMinimumOfTheSimulatedCost) {
  const MpcConfig c = aero_config();
  const MpcDesign d = design_mpc(c);
  EXPECT_EQ(d.variables, 10);
  // Augmented model (Eq. 57): A = [Am 0; Cm Am I], B = [Bm; Cm Bm].
  EXPECT_LT((d.a.topLeftCorner(4, 4) - d.plant.a).norm(), 1e-15);
  EXPECT_LT((d.a.bottomRightCorner(2, 2) - MatrixXd::Identity(2, 2)).norm(), 1e-15);
  EXPECT_LT((d.b.bottomRows(2) - d.plant.b.topRows(2)).norm(), 1e-15);
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  VectorXd x0(6);
  for (int i = 0; i < 6; ++i) x0(i) = 0.1 * n01(rng);
  const VectorXd eta = -d.omega.llt().solve(d.psi * x0);
  const double j_opt = simulated_cost(c, d, x0, eta);
  // J is quadratic: J(η) − J(η*) = (η−η*)ᵀ Ω (η−η*), checked by simulation.
  for (int k = 0; k < 10; ++k) {
    VectorXd delta(10);
    for (int i = 0; i < 10; ++i) delta(i) = 0.01 * n01(rng);
    const double j = simulated_cost(c, d, x0, eta + delta);
    EXPECT_NEAR(j - j_opt, delta.dot(d.omega * delta), 1e-9 * (1.0 + j));
  }
}

TEST(MpcDesign, ClosedLoopIsStableAndObserverPolesAreEq161) {
  const MpcConfig c = aero_config();
  const MpcDesign d = design_mpc(c);
  EXPECT_LT(d.closed_loop_poles.cwiseAbs().maxCoeff(), 1.0);
  Eigen::VectorXcd want(6);
  for (int i = 0; i < 6; ++i) want(i) = c.observer_poles[i];
  const Eigen::VectorXcd got =
      Eigen::EigenSolver<MatrixXd>(d.a - d.observer_gain * d.c).eigenvalues();
  EXPECT_LT(pole_mismatch(want, got), 1e-6);
}

TEST(MpcController, SamplesEveryTsHoldsAndRespectsConstraints) {
  MpcConfig c = aero_config();
  c.du_max_v = 3.0;
  MpcController mpc(c);
  ControlInput in;
  in.period_s = 0.002;
  in.reference = {deg_to_rad(30), deg_to_rad(60)};  // a big step: constraints active
  InputVector prev = InputVector::Zero();
  int samples = 0, constrained = 0;
  for (std::uint64_t k = 0; k < 200; ++k) {
    in.k = k;
    const ControlOutput out = mpc.step(in);
    if (k % 10 != 0) {
      EXPECT_EQ(out.u, prev) << "k " << k;  // held between MPC samples
    } else {
      ++samples;
      EXPECT_LE((out.u - prev).cwiseAbs().maxCoeff(), c.du_max_v + 1e-9) << "k " << k;
      constrained += mpc.last_qp_status() == QpStatus::kOptimal;
    }
    EXPECT_LE(out.u.cwiseAbs().maxCoeff(), 24.0 + 1e-9);
    prev = out.u;
    in.applied = out.u;
  }
  EXPECT_EQ(samples, 20);
  EXPECT_GT(constrained, 3);
}

TEST(MpcController, ImpossibleTuningsNameTheParameter) {
  const auto message = [](const MpcConfig& c) {
    try {
      MpcController m(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  MpcConfig c = aero_config();
  c.laguerre_a = {0.85, 1.2};
  EXPECT_EQ(message(c).rfind("mpc: laguerre_a", 0), 0u) << message(c);
  c = aero_config();
  c.du_max_v = 0.0;
  EXPECT_EQ(message(c).rfind("mpc: du_max_v", 0), 0u) << message(c);
  c = aero_config();
  c.u_min_v = 5.0;
  EXPECT_EQ(message(c).rfind("mpc: u_min_v", 0), 0u) << message(c);
  c = aero_config();
  c.input_weight = {0.0, 0.1};
  EXPECT_EQ(message(c).rfind("mpc: input_weight", 0), 0u) << message(c);
  c = aero_config();
  c.b.setZero();
  EXPECT_EQ(message(c).rfind("mpc: design_model", 0), 0u) << message(c);
  c = aero_config();
  c.observer_poles = {0.6, 0.6, 0.6, 0.6, 0.6, 1.1};
  EXPECT_EQ(message(c).rfind("mpc: observer_poles", 0), 0u) << message(c);
}

}  // namespace
}  // namespace aero
