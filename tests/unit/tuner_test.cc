// The offline tuner: its search, its parameter spaces, the design checks and a small tune.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "aero/config/text_proto.h"
#include "aero/control/mpc.h"
#include "aero/tuner/bound_cache.h"
#include "aero/tuner/tune.h"

namespace aero::tuner {
namespace {

const std::string kDir = AERO_CONFIG_DIR;

LoadedController thesis(const std::string& name) {
  return load_controller_config(kDir + "/controllers/" + name + ".pbtxt");
}

// A shifted, badly scaled quadratic: CMA-ES finds its minimum inside the box.
double bowl(const Eigen::VectorXd& x) {
  double f = 0.0;
  for (int i = 0; i < x.size(); ++i) f += std::pow(10.0, i) * std::pow(x[i] - 0.3 - 0.1 * i, 2);
  return f;
}

BatchObjective batch(int* calls) {
  return [calls](const std::vector<Eigen::VectorXd>& xs) {
    std::vector<double> f;
    for (const Eigen::VectorXd& x : xs) {
      EXPECT_GE(x.minCoeff(), 0.0);
      EXPECT_LE(x.maxCoeff(), 1.0);
      f.push_back(bowl(x));
    }
    *calls += static_cast<int>(xs.size());
    return f;
  };
}

TEST(Search, FindsTheMinimumOfABadlyScaledBowlWithinItsBudget) {
  int calls = 0;
  SearchOptions o;
  o.evaluations = 1500;
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(4, 0.8);
  const SearchResult r = minimise(batch(&calls), x0, o);
  EXPECT_LE(r.evaluations, o.evaluations);
  EXPECT_EQ(calls, r.evaluations);
  EXPECT_LT(r.best_f, 1e-8 * bowl(x0));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.best_x[i], 0.3 + 0.1 * i, 1e-3) << i;
}

TEST(Search, TheSameSeedGivesTheSameResultAndAnotherSeedAnother) {
  int calls = 0;
  SearchOptions o;
  o.evaluations = 60;
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(3, 0.9);
  const SearchResult a = minimise(batch(&calls), x0, o);
  const SearchResult b = minimise(batch(&calls), x0, o);
  EXPECT_EQ(a.best_f, b.best_f);
  EXPECT_EQ(a.best_x, b.best_x);
  o.seed = 2;
  const SearchResult c = minimise(batch(&calls), x0, o);
  EXPECT_NE(a.best_x, c.best_x);
  // Never worse than the start, which is evaluated first.
  EXPECT_LE(a.best_f, bowl(x0));
}

TEST(ParameterSpace, EveryFamilyStartsInsideItsRangesAndSetsWhatItGets) {
  for (const std::string name : {"cascade", "lqr", "mpc", "mrac"}) {
    const LoadedController c = thesis(name);
    const std::vector<TunedParameter> space = parameter_space(c.proto);
    ASSERT_GE(space.size(), 8u) << name;
    for (const TunedParameter& p : space) {
      const double v = p.get(c.proto);
      EXPECT_GE(v, p.lo) << p.name;
      EXPECT_LE(v, p.hi) << p.name;
      EXPECT_NEAR(from_unit(p, to_unit(p, v)), v, p.integer ? 0.5 : 1e-9 * std::abs(v) + 1e-12)
          << p.name;
      config::ControllerConfig changed = c.proto;
      // Either end of the range is a tuning the loader takes (its schema's rules included).
      for (const double end : {0.0, 1.0}) {
        p.set(changed, from_unit(p, end));
        EXPECT_NO_THROW(candidate(c.path, changed)) << p.name << " at " << end;
      }
      const double w = from_unit(p, 0.37);
      p.set(changed, w);
      EXPECT_NEAR(p.get(changed), w, 1e-12) << p.name;
      // What is never tuned stays: the MPC's constraints, the limits.
      if (name == "mpc") {
        EXPECT_EQ(changed.mpc().u_min_v(), c.proto.mpc().u_min_v());
        EXPECT_EQ(changed.mpc().u_max_v(), c.proto.mpc().u_max_v());
        EXPECT_EQ(changed.mpc().du_max_v(), c.proto.mpc().du_max_v());
        EXPECT_EQ(changed.mpc().constraint_samples(), c.proto.mpc().constraint_samples());
        EXPECT_EQ(changed.mpc().sample_time_s(), c.proto.mpc().sample_time_s());
      }
      // Every candidate of the space is a tuning the loader takes.
      EXPECT_NO_THROW(make_controller(candidate(c.path, changed), kDir)) << p.name;
    }
  }
  EXPECT_THROW(parameter_space(thesis("lqr_self_tuning").proto), std::invalid_argument);
}

TEST(ParameterSpace, MracsReferencePoleCarriesTheModelFollowingStart) {
  const LoadedController c = thesis("mrac");
  for (const TunedParameter& p : parameter_space(c.proto)) {
    if (p.name != "mrac.pitch.reference_pole_1_s") continue;
    config::ControllerConfig changed = c.proto;
    p.set(changed, 12.0);
    const auto& a = changed.mrac().pitch();
    EXPECT_NEAR(a.theta1_initial(), 12.0 / a.model_gain(), 1e-12);
    EXPECT_NEAR(a.theta2_initial(), (12.0 - a.model_damping_1_s()) / a.model_gain(), 1e-12);
    return;
  }
  FAIL() << "no reference pole in MRAC's space";
}

TEST(CheckDesign, RefusesAThinLqrMarginAndAnUnstableMpc) {
  std::string what;
  EXPECT_EQ(check_design(thesis("lqr"), kDir, &what), "") << what;
  EXPECT_NE(what.find("gain margin"), std::string::npos);
  EXPECT_EQ(check_design(thesis("mpc"), kDir, &what), "") << what;
  // A slow observer (2x the loop) behind a heavily weighted input: stable, but at twice the
  // input gain no more (measured 0.14-1.48).
  LoadedController lqr = thesis("lqr");
  config::ControllerConfig q = lqr.proto;
  q.mutable_lqr()->set_observer_speed_factor(2.0);
  q.mutable_lqr()->set_r_diag(0, 10.0);
  q.mutable_lqr()->set_r_diag(1, 10.0);
  EXPECT_NE(check_design(candidate(lqr.path, q), kDir).find("does not hold [0.5, 2]"),
            std::string::npos);
  // A Laguerre MPC with a horizon of 5 samples: its unconstrained loop is unstable (max |z|
  // 1.012), which nothing in building it refuses.
  LoadedController mpc = thesis("mpc");
  config::ControllerConfig p = mpc.proto;
  p.mutable_mpc()->set_prediction_horizon(5);
  EXPECT_NO_THROW(make_controller(candidate(mpc.path, p), kDir));
  EXPECT_NE(check_design(candidate(mpc.path, p), kDir).find("unconstrained loop"),
            std::string::npos);
  // A tuning past its schema's rules is refused as it is loaded, naming the field.
  q = lqr.proto;
  q.mutable_lqr()->set_r_diag(0, -1.0);
  try {
    candidate(lqr.path, q);
    ADD_FAILURE() << "a negative r_diag was taken";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("field 'lqr.r_diag[0]' is -1"), std::string::npos)
        << e.what();
  }
}

// Two short cases: tuned on one, reported on both, the same twice, never worse than the start.
TEST(Tune, IsDeterministicNeverWorseAndReportsTheCaseItWasNotTunedOn) {
  std::vector<TuneCase> cases;
  for (const CaseSpec& s : cases_by_name(kDir, {"linear:short", "linear_damaged:short"})) {
    TuneCase c;
    c.loaded = load_case(s);
    cases.push_back(std::move(c));
  }
  cases[1].tuned_on = false;
  TuneOptions o;
  o.setup.config_dir = kDir;
  o.setup.sensors = "ideal";
  o.setup.estimator = "passthrough";
  o.search.evaluations = 16;
  o.search.population = 5;
  o.jobs = 2;
  BoundOptions bo;
  bo.jobs = 2;
  bound_cases(cases, {thesis("cascade"), thesis("lqr")}, o.setup, bo, "");
  for (const TuneCase& c : cases) {
    EXPECT_GT(c.bound, 0.0);
    EXPECT_TRUE(c.bound_exact);
  }
  const LoadedController start = thesis("lqr");
  const TuneResult a = tune(start, cases, o);
  const TuneResult b = tune(start, cases, o);
  EXPECT_EQ(a.best.objective, b.best.objective);
  EXPECT_EQ(a.tuned_values, b.tuned_values);
  EXPECT_LE(a.best.objective, a.start.objective);
  EXPECT_EQ(a.best.rejected, "");
  // The objective is the worst ratio over the case tuned on; the other is reported.
  EXPECT_DOUBLE_EQ(a.best.objective, a.best.cases[0].ratio);
  EXPECT_TRUE(std::isfinite(a.best.cases[1].ratio));
  EXPECT_TRUE(std::isfinite(a.start.cases[1].ratio));
  EXPECT_EQ(check_design(candidate(start.path, a.tuned), kDir), "");
  // No controller run is below the bound it was compared with.
  EXPECT_GE(a.start.cases[0].ratio, 1.0);
}

TEST(Tune, RefusesACaseWithoutABound) {
  std::vector<TuneCase> cases(1);
  cases[0].loaded = load_case(cases_by_name(kDir, {"linear:short"})[0]);
  TuneOptions o;
  o.setup.config_dir = kDir;
  EXPECT_THROW(tune(thesis("lqr"), cases, o), std::invalid_argument);
}

TEST(Cases, NamesTheTablesCasesAndRefusesAnUnknownOne) {
  const std::vector<CaseSpec> t = table_cases(kDir);
  ASSERT_EQ(t.size(), 6u);
  EXPECT_EQ(t[1].name, "linear_test2");
  EXPECT_NE(t[1].plant_file.find("linear_damaged"), std::string::npos);
  const std::vector<CaseSpec> p = case_product(kDir, {"linear", "nonlinear"}, {"short", "test1"});
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[3].name, "nonlinear_test1");
  EXPECT_THROW(cases_by_name(kDir, {"linear_test9"}), std::invalid_argument);
  EXPECT_THROW(cases_by_name(kDir, {"linear:nothing"}), std::invalid_argument);
}

// A bound read back from the cache is the bound computed, and is read only for the same anchor.
TEST(BoundCache, GivesBackWhatItKeptAndOnlyForTheSameInputs) {
  const std::string dir = ::testing::TempDir() + "/aero_bound_cache_test";
  std::filesystem::remove_all(dir);
  const LoadedCase c = load_case(cases_by_name(kDir, {"linear:short"})[0]);
  RunSetup setup;
  setup.config_dir = kDir;
  setup.sensors = "ideal";
  setup.estimator = "passthrough";
  const ClosedLoopResult lqr = run_case(c, thesis("lqr"), setup, true);
  const ClosedLoopResult cascade = run_case(c, thesis("cascade"), setup, true);
  bool cached = true;
  const PerformanceBound first =
      cached_anchored_bound(c, {{"lqr", &lqr}}, BoundOptions{}, dir, &cached);
  EXPECT_FALSE(cached);
  const PerformanceBound again =
      cached_anchored_bound(c, {{"lqr", &lqr}}, BoundOptions{}, dir, &cached);
  EXPECT_TRUE(cached);
  EXPECT_EQ(again.performance_index, first.performance_index);
  EXPECT_EQ(again.anchor, "lqr");
  cached_anchored_bound(c, {{"cascade", &cascade}}, BoundOptions{}, dir, &cached);
  EXPECT_FALSE(cached);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aero::tuner
