// The performance bound: its LQ solver against the project's dense active-set QP and an
// analytic minimum-time optimum, and the bound against real controllers, anchored on them.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include "aero/bound/box_lq.h"
#include "aero/bound/performance_bound.h"
#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/config/text_proto.h"
#include "aero/control/design.h"
#include "aero/control/qp.h"
#include "aero/model/plant_model.h"
#include "aero/sim/closed_loop.h"
#include "aero/tuner/cases.h"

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

// The four families' runs of a case, as the table runs them (or with ideal sensors).
struct Runs {
  std::vector<std::string> names = {"cascade", "lqr", "mpc", "mrac"};
  std::vector<ClosedLoopResult> results;
  std::vector<tuner::NamedRun> named() const {
    std::vector<tuner::NamedRun> out;
    for (std::size_t i = 0; i < results.size(); ++i) out.push_back({names[i], &results[i]});
    return out;
  }
};
Runs run_families(const tuner::LoadedCase& c, const std::string& sensors,
                  const std::string& estimator) {
  const std::string dir = AERO_CONFIG_DIR;
  tuner::RunSetup setup{dir, sensors, estimator, std::nullopt};
  Runs r;
  for (const std::string& n : r.names) {
    r.results.push_back(tuner::run_case(
        c, load_controller_config(dir + "/controllers/" + n + ".pbtxt"), setup, true));
  }
  return r;
}

// Anchored on the best run, the bound is below every run on every plant the table has, each
// segment below the anchor's own part of it (the optimiser starts at the anchor's voltages and
// only descends), and the anchor's replay gives back its index.
TEST(AnchoredBound, IsBelowEveryControllerOnEveryPlant) {
  const std::string dir = AERO_CONFIG_DIR;
  for (const std::string plant : {"linear", "linear_damaged", "nonlinear", "nonlinear_damaged"}) {
    const tuner::LoadedCase c = tuner::load_case(
        {plant, dir + "/plant/" + plant + ".pbtxt", dir + "/scenarios/short.pbtxt"});
    const Runs runs = run_families(c, "ideal", "passthrough");
    BoundOptions o;
    o.jobs = 2;
    const PerformanceBound b = tuner::anchored_bound(c, runs.named(), o);
    double best = INFINITY;
    for (std::size_t i = 0; i < runs.results.size(); ++i) {
      EXPECT_LT(b.performance_index, runs.results[i].performance_index)
          << plant << ": " << runs.names[i];
      best = std::min(best, runs.results[i].performance_index);
    }
    EXPECT_NEAR(b.anchor_index, best, 1e-12 * best) << plant;
    EXPECT_LE(b.anchored_index, best) << plant;
    for (const SegmentBound& s : b.segments) {
      if (!std::isfinite(s.anchor_performance_index)) continue;  // the chained one won
      EXPECT_LE(s.performance_index, s.anchor_performance_index + 1e-15) << plant;
      for (const InputVector& u : s.u_per_period) EXPECT_LE(u.cwiseAbs().maxCoeff(), 24.0);
    }
    // The descent does something: a nonlinear bound is well below its anchor.
    if (plant.rfind("nonlinear", 0) == 0) {
      EXPECT_LT(b.performance_index, 0.97 * best) << plant;
    }
  }
}

// On the linear plant (convex: the optimum is the optimum) the bound is the linear bound,
// chained from its own optimum, to 0.5 %, and so is the anchored one to 1 %: the table's
// controllers end each segment near enough to rest on its set-point.
TEST(AnchoredBound, OnTheLinearPlantIsTheLinearBound) {
  const std::string dir = AERO_CONFIG_DIR;
  for (const tuner::CaseSpec& spec : tuner::cases_by_name(dir, {"linear_test1", "linear_test2"})) {
    const tuner::LoadedCase c = tuner::load_case(spec);
    ASSERT_TRUE(tuner::bound_is_exact(c.plant.params));
    const Runs runs = run_families(c, "aero", "kalman");
    BoundOptions o;
    o.jobs = 2;
    const PerformanceBound b = tuner::anchored_bound(c, runs.named(), o);
    const PerformanceBound chained = compute_bound(*c.sim, c.scenario, BoundOptions{});
    EXPECT_TRUE(chained.converged);
    EXPECT_TRUE(b.converged) << spec.name;
    EXPECT_NEAR(b.performance_index, chained.performance_index, 0.005 * chained.performance_index)
        << spec.name;
    EXPECT_NEAR(b.anchored_index, chained.performance_index, 0.01 * chained.performance_index)
        << spec.name;
    EXPECT_LE(b.performance_index, b.anchored_index);
    for (const ClosedLoopResult& r : runs.results)
      EXPECT_LT(b.performance_index, r.performance_index);
  }
}

// A motor lag (the rotor speeds in the optimiser's state) and an input delay (what is in the
// line at each change is fixed): the bound takes both, stays below its anchor, and its
// voltages reproduce its index from each segment's start, the delayed ones as the line held.
TEST(AnchoredBound, TakesAMotorLagAndAnInputDelay) {
  const std::string dir = AERO_CONFIG_DIR;
  const std::string path = ::testing::TempDir() + "/aero_bound_lagged.pbtxt";
  {
    std::ofstream f(path);
    f << config::read_file(dir + "/plant/nonlinear.pbtxt")
      << "effects { name: \"motor_lag\" axis: \"v0\" params { key: \"time_constant_s\" value: "
         "0.05 } }\n"
      << "effects { name: \"motor_lag\" axis: \"v1\" params { key: \"time_constant_s\" value: "
         "0.08 } }\n"
      << "effects { name: \"input_delay\" axis: \"v0\" params { key: \"delay_s\" value: 0.01 } "
         "}\n";
  }
  const tuner::LoadedCase c = tuner::load_case({"lagged", path, dir + "/scenarios/short.pbtxt"});
  ASSERT_TRUE(c.sim->has_motor_state());
  const int delay = c.plant.model->delay_periods(0, c.scenario.period_s);
  ASSERT_EQ(delay, 5);
  const Runs runs = run_families(c, "ideal", "passthrough");
  BoundOptions o;
  o.jobs = 2;
  const PerformanceBound b = tuner::anchored_bound(c, runs.named(), o);
  EXPECT_LT(b.performance_index, 0.97 * b.anchor_index);
  const ClosedLoopResult* anchor = nullptr;
  for (std::size_t i = 0; i < runs.names.size(); ++i) {
    if (runs.names[i] == b.anchor) anchor = &runs.results[i];
  }
  ASSERT_NE(anchor, nullptr);
  int spinning = 0;
  for (const SegmentBound& s : b.segments) {
    if (s.periods <= delay) continue;
    EXPECT_NEAR(
        segment_index(*c.sim, c.scenario.period_s, s.reference, s.start, s.u_per_period, s.periods),
        s.performance_index, 1e-12 * (1.0 + s.performance_index));
    // The first delayed voltages at the pitch motor are the anchor's commands before the change.
    const int k0 = static_cast<int>(std::lround(s.t_start_s / c.scenario.period_s));
    for (int j = 0; j < delay; ++j) {
      const double held = k0 - delay + j >= 0 ? anchor->trace[k0 - delay + j].u[kV0] : 0.0;
      EXPECT_EQ(s.u_per_period[j][kV0], held) << "segment at " << s.t_start_s << " s, " << j;
    }
    spinning += s.start.s[kRotor0] != 0.0;
  }
  // The rotor speeds at a change are the anchor's (the lag is in the state): at 3 s the pitch
  // motor holds 20°.
  EXPECT_GE(spinning, 1);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace aero
