// The performance bound (issue 15): its LQ solver against the project's dense active-set QP and
// an analytic minimum-time optimum, and the bound against a real controller.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>

#include "aero/bound/box_lq.h"
#include "aero/bound/performance_bound.h"
#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/control/design.h"
#include "aero/control/qp.h"
#include "aero/model/plant_model.h"
#include "aero/sim/closed_loop.h"

namespace aero {
namespace {

// A double integrator per axis, ZOH at 20 ms, cost on the angles and a small input weight,
// boxes tight enough that some are active.
BoxLqProblem small_problem(int stages) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(4, 4);
  a(0, 2) = a(1, 3) = 1.0;
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(4, 2);
  b(2, 0) = 0.05;
  b(2, 1) = 0.05;
  b(3, 0) = -0.05;
  b(3, 1) = 0.05;
  const DiscreteModel d = discretize(a, b, 0.02);
  BoxLqProblem p;
  p.x0 << 0.3, -0.5, 0.0, 0.1;
  for (int k = 0; k < stages; ++k) {
    BoxLqStage s;
    s.a = d.a;
    s.b = d.b;
    s.h(0, 0) = s.h(1, 1) = 2.0;
    s.h(4, 4) = s.h(5, 5) = 1e-3;
    s.g(0) = -0.1;  // a reference of 0.05 rad on pitch
    s.lo = Eigen::Vector2d(-3.0, -2.0);
    s.hi = Eigen::Vector2d(3.0, 1.0 + 0.2 * k);
    p.stages.push_back(s);
  }
  p.h_terminal = 50.0 * Eigen::Matrix4d::Identity();
  return p;
}

TEST(BoxLq, MatchesTheDenseActiveSetQpOnACondensedProblem) {
  const int stages = 10;  // 20 variables, 40 constraints: within the dense solver's limits
  const BoxLqProblem p = small_problem(stages);
  const int n = 2 * stages;
  // Condense by the cost itself (it is exactly quadratic in U): E_ij and H_i from values.
  const auto cost = [&](const Eigen::VectorXd& u) {
    std::vector<LqInput> v(stages);
    for (int k = 0; k < stages; ++k) v[k] = u.segment<2>(2 * k);
    return box_lq_cost(p, v);
  };
  const double j0 = cost(Eigen::VectorXd::Zero(n));
  Eigen::MatrixXd e(n, n);
  Eigen::VectorXd jd(n);
  for (int i = 0; i < n; ++i) jd(i) = cost(Eigen::VectorXd::Unit(n, i));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      e(i, j) =
          cost(Eigen::VectorXd::Unit(n, i) + Eigen::VectorXd::Unit(n, j)) - jd(i) - jd(j) + j0;
    }
  }
  e = 0.5 * (e + e.transpose()).eval();
  QpVector h(n);
  for (int i = 0; i < n; ++i) h(i) = jd(i) - j0 - 0.5 * e(i, i);
  Eigen::MatrixXd m(2 * n, n);
  m << Eigen::MatrixXd::Identity(n, n), -Eigen::MatrixXd::Identity(n, n);
  QpConstraintVector gamma(2 * n);
  for (int k = 0; k < stages; ++k) {
    gamma.segment<2>(2 * k) = p.stages[k].hi;
    gamma.segment<2>(n + 2 * k) = -p.stages[k].lo;
  }
  const QuadraticProgram dense(e, m);
  const QpResult ref = dense.solve(h, gamma, QpSolver::kActiveSet, QpVector::Zero(n), 500, 1e-13);
  ASSERT_EQ(ref.status, QpStatus::kOptimal);
  ASSERT_LT(qp_kkt_residual(e, m, h, gamma, ref), 1e-8);
  int active = 0;
  for (int i = 0; i < 2 * n; ++i) active += ref.lambda(i) > 1e-9;
  ASSERT_GE(active, 2) << "the test must exercise the constraints";

  const BoxLqResult r = solve_box_lq(p);
  EXPECT_EQ(r.status, BoxLqStatus::kOptimal);
  const double dense_cost = j0 + 0.5 * ref.x.dot(e * ref.x) + h.dot(ref.x);
  EXPECT_NEAR(r.cost, dense_cost, 1e-9 * std::abs(dense_cost));
  for (int k = 0; k < stages; ++k) {
    EXPECT_NEAR(r.u[k][0], ref.x(2 * k), 1e-5) << "stage " << k;
    EXPECT_NEAR(r.u[k][1], ref.x(2 * k + 1), 1e-5) << "stage " << k;
  }
  EXPECT_LE(r.duality_gap, 1e-10 * std::abs(r.cost));
}

// θ̇p = b V0, θ̇y = b V1 (an integrator per axis, in the AERO's state layout). With no input
// weight and |V| ≤ U the optimum is minimum time: full voltage until the sample at which the
// angle would pass the reference, a partial one there, zero after; x_k = min(r, k T b U) is
// the most any input can reach, so PI* = T Σ_k (r − min(r, k T b U))² per axis.
TEST(PerformanceBound, IntegratorGivesTheAnalyticMinimumTimeIndex) {
  const double b = 0.05, limit_v = 24.0, period_s = 0.002;
  SystemMatrix a = SystemMatrix::Zero();
  InputMatrix bm = InputMatrix::Zero();
  bm(0, 0) = bm(1, 1) = b;
  const PlantSimulator plant(PlantModel::linear(a, bm), 0.002, 2);
  const Reference r{0.3, -0.5};
  const int periods = 1000;
  double expected = 0.0;
  for (int k = 0; k < periods; ++k) {
    const double reach = k * period_s * b * limit_v;
    for (double target : {std::abs(r.pitch_rad), std::abs(r.yaw_rad)}) {
      const double e = target - std::min(target, reach);
      expected += period_s * e * e;
    }
  }
  BoundOptions o;
  const SegmentBound s = optimise_segment(plant, period_s, r, StateVector::Zero(), periods, {}, o);
  EXPECT_TRUE(s.converged) << s.status;
  EXPECT_NEAR(s.performance_index, expected, 1e-7 * expected);
  // Bang-bang: the first input is at the limits, of the sign of each error.
  EXPECT_NEAR(s.u_per_period[0][0], limit_v, 1e-4);
  EXPECT_NEAR(s.u_per_period[0][1], -limit_v, 1e-4);
  EXPECT_NEAR(s.x_end()[kPitch], r.pitch_rad, 1e-6);
  EXPECT_NEAR(s.x_end()[kYaw], r.yaw_rad, 1e-6);
}

// On a linear plant the Gauss-Newton QP is the problem itself: one QP solves it and the second
// predicts no further decrease; re-simulating the optimal inputs reproduces the index.
TEST(PerformanceBound, LinearPlantConvergesInOneQpAndItsInputsReproduceTheIndex) {
  const auto plant = config::load_plant(std::string(AERO_CONFIG_DIR) + "/plant/linear.pbtxt");
  const PlantSimulator sim(plant.model, 0.002, 2);
  BoundOptions o;
  const Reference r{deg_to_rad(20.0), deg_to_rad(-30.0)};
  const SegmentBound s = optimise_segment(sim, 0.002, r, StateVector::Zero(), 1500, {}, o);
  EXPECT_TRUE(s.converged) << s.status;
  EXPECT_EQ(s.sqp_iterations, 2);
  EXPECT_LT(s.last_predicted_decrease, 1e-9);
  PlantState x_end;
  EXPECT_NEAR(segment_index(sim, 0.002, r, sim.at_rest(), s.u_per_period, 1500, &x_end),
              s.performance_index, 1e-12);
  EXPECT_LT((x_end.body() - s.x_end()).norm(), 1e-12);
  for (const InputVector& u : s.u_per_period) EXPECT_LE(u.cwiseAbs().maxCoeff(), 24.0);
  // Holding the input over 10 periods can only cost more.
  o.hold_periods = 10;
  const SegmentBound held = optimise_segment(sim, 0.002, r, StateVector::Zero(), 1500, {}, o);
  EXPECT_TRUE(held.converged) << held.status;
  EXPECT_GT(held.performance_index, s.performance_index);
}

// No controller beats the bound: the LQR with ideal sensors on the smoke scenario.
TEST(PerformanceBound, IsBelowTheLqrOnTheLinearPlant) {
  const std::string dir = AERO_CONFIG_DIR;
  const auto plant = config::load_plant(dir + "/plant/linear.pbtxt");
  const Scenario scenario = config::load_scenario(dir + "/scenarios/short.pbtxt");
  const PlantSimulator sim(plant.model, scenario.period_s);
  auto controller = make_controller(load_controller_config(dir + "/controllers/lqr.pbtxt"), dir);
  auto sensors = make_sensor_model("ideal", dir, std::nullopt);
  auto estimator = make_estimator("passthrough", dir);
  const double lqr =
      run_closed_loop(scenario, sim, *sensors, *estimator, *controller).performance_index;
  const PerformanceBound bound = compute_bound(sim, scenario, BoundOptions{});
  EXPECT_TRUE(bound.converged);
  ASSERT_EQ(bound.segments.size(), 3u);
  EXPECT_EQ(bound.segments[0].performance_index, 0.0);  // at rest on its set-point
  EXPECT_GT(bound.performance_index, 0.0);
  EXPECT_LT(bound.performance_index, lqr);
  // Segments chain: each starts where the previous one ended.
  EXPECT_EQ(bound.segments[2].x_start(), bound.segments[1].x_end());
}

// On the nonlinear plant the SQP descends from its seed and stays within the limits.
TEST(PerformanceBound, NonlinearSqpImprovesOnItsSeedWithinTheLimits) {
  const auto plant = config::load_plant(std::string(AERO_CONFIG_DIR) + "/plant/nonlinear.pbtxt");
  const PlantSimulator sim(plant.model, 0.002, 2);
  const Reference r{deg_to_rad(20.0), 0.0};
  // Seed: the hover voltage of the target on both motors.
  ASSERT_TRUE(plant.rigid());
  const double hover = hover_voltage_v(*plant.model, r.pitch_rad);
  const std::vector<InputVector> seed(1000, InputVector(hover, hover));
  BoundOptions o;
  o.hold_periods = 5;
  const SegmentBound s = optimise_segment(sim, 0.002, r, StateVector::Zero(), 1000, seed, o);
  EXPECT_LT(s.performance_index, 0.5 * s.seed_performance_index);
  EXPECT_GE(s.sqp_iterations, 2);
  for (const InputVector& u : s.u_per_period) EXPECT_LE(u.cwiseAbs().maxCoeff(), 24.0);
}

}  // namespace
}  // namespace aero
