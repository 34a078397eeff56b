// The self-tuning controller: recursive least squares and its guards, the online
// identification of B, and the whole re-tuning on Test 1 and Test 2 in closed loop with the
// AERO's sensors and the Kalman filter (as tools/aero table runs them).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "aero/bound/performance_bound.h"
#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/config/text_proto.h"
#include "aero/control/lqr.h"
#include "aero/sim/closed_loop.h"
#include "aero/tuning/self_tuning_controller.h"

namespace aero {
namespace {

const std::string kConfig = AERO_CONFIG_DIR;

struct CaseRun {
  ClosedLoopResult result;
  std::vector<TunerEvent> events;
  InputMatrix b_identified = InputMatrix::Zero();
};

CaseRun run_case(const std::string& controller, const std::string& plant_file,
                 const std::string& scenario = "scenarios/test1.pbtxt",
                 const std::string& sensors_name = "aero",
                 const std::string& estimator_name = "kalman") {
  const auto plant = config::load_plant(kConfig + "/" + plant_file);
  const Scenario s = config::load_scenario(kConfig + "/" + scenario);
  const PlantSimulator sim(plant.model, s.period_s);
  auto c = make_controller(
      load_controller_config(kConfig + "/controllers/" + controller + ".pbtxt"), kConfig);
  auto sensors = make_sensor_model(sensors_name, kConfig, std::nullopt);
  auto estimator = make_estimator(estimator_name, kConfig);
  CaseRun out;
  out.result = run_closed_loop(s, sim, *sensors, *estimator, *c);
  if (auto* st = dynamic_cast<SelfTuningController*>(c.get())) {
    out.events = st->events();
    out.b_identified = st->identifier().b();
  }
  return out;
}

void print(const CaseRun& r) {
  std::printf("PI %.4f\n", r.result.performance_index);
  for (const auto& e : r.events) {
    std::printf("  k=%llu t=%.3f %s: %s\n", static_cast<unsigned long long>(e.k), e.k * 0.002,
                to_string(e.kind), e.text.c_str());
  }
  std::printf("  B: %.4f %.4f / %.4f %.4f\n", r.b_identified(2, 0), r.b_identified(2, 1),
              r.b_identified(3, 0), r.b_identified(3, 1));
}

using Rls4 = RecursiveLeastSquares<2, 2>;

Rls4::Config rls_config() {
  Rls4::Config c;
  c.forgetting = 1.0;
  c.initial_variance.setConstant(100.0);
  c.min_regressor_norm = 0.1;
  c.divergence_samples = 5;
  c.lower.setConstant(-10.0);
  c.upper.setConstant(10.0);
  return c;
}

// y = Φ θ + e with Φ = diag-free random 2x2 regressors: RLS finds θ within its stated σ.
TEST(RecursiveLeastSquares, RecoversParametersFromNoisyDataWithinItsStandardDeviation) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector2d truth(1.5, -0.7);
  Rls4 rls(rls_config(), Eigen::Vector2d::Zero());
  for (int i = 0; i < 2000; ++i) {
    Rls4::Regressor phi;
    phi << n(rng), n(rng), n(rng), n(rng);
    const Eigen::Vector2d y = phi * truth + 0.01 * Eigen::Vector2d(n(rng), n(rng));
    ASSERT_EQ(rls.update(phi, y), RlsOutcome::kUpdated);
  }
  const Eigen::Vector2d err = (rls.theta() - truth).cwiseAbs();
  const Eigen::Vector2d sd = rls.standard_deviation();
  EXPECT_LT(err[0], 4 * sd[0]);
  EXPECT_LT(err[1], 4 * sd[1]);
  EXPECT_LT(sd.maxCoeff(), 1e-3);  // 2000 samples of noise 0.01: σ ≈ 0.01 / √2000
  EXPECT_NEAR(rls.error_rms(), 0.01, 0.003);
}

// Forgetting without information winds the covariance up; a skipped update must not forget.
TEST(RecursiveLeastSquares, SkipsUnexcitedUpdatesWithoutWindingUpItsCovariance) {
  Rls4::Config c = rls_config();
  c.forgetting = 0.9;
  Rls4 rls(c, Eigen::Vector2d(1.0, 1.0));
  const Eigen::Matrix2d p0 = rls.covariance();
  for (int i = 0; i < 1000; ++i) {
    EXPECT_EQ(rls.update(Rls4::Regressor::Constant(0.01), Eigen::Vector2d(5.0, 5.0)),
              RlsOutcome::kNotExcited);
  }
  EXPECT_EQ(rls.covariance(), p0);
  EXPECT_EQ(rls.theta(), Eigen::Vector2d(1.0, 1.0));
  EXPECT_EQ(rls.updates(), 0);
}

TEST(RecursiveLeastSquares, ClampsToItsBoundsAndFreezesWhenHeldThere) {
  Rls4 rls(rls_config(), Eigen::Vector2d::Zero());
  const Rls4::Regressor phi = Rls4::Regressor::Identity();
  // The data ask for θ = 50, past the bound of 10: clamped, and after 5 updates frozen.
  RlsOutcome last = RlsOutcome::kUpdated;
  int updates = 0;
  for (int i = 0; i < 10 && last != RlsOutcome::kFrozen; ++i) {
    last = rls.update(phi, Eigen::Vector2d(50.0, 50.0));
    updates += last == RlsOutcome::kUpdated;
    EXPECT_LE(rls.theta().maxCoeff(), 10.0);
  }
  EXPECT_EQ(last, RlsOutcome::kFrozen);
  EXPECT_EQ(updates, 4);
  EXPECT_EQ(rls.why(), Rls4::Why::kDiverged);
  const Eigen::Vector2d held = rls.theta();
  EXPECT_EQ(rls.update(phi, Eigen::Vector2d(1.0, 1.0)), RlsOutcome::kFrozen);
  EXPECT_EQ(rls.theta(), held);
}

TEST(RecursiveLeastSquares, FreezesOnANonFiniteSampleAndKeepsItsEstimate) {
  Rls4 rls(rls_config(), Eigen::Vector2d(0.5, 0.5));
  rls.update(Rls4::Regressor::Identity(), Eigen::Vector2d(1.0, 1.0));
  const Eigen::Vector2d before = rls.theta();
  EXPECT_EQ(rls.update(Rls4::Regressor::Identity(), Eigen::Vector2d(NAN, 1.0)),
            RlsOutcome::kFrozen);
  EXPECT_EQ(rls.why(), Rls4::Why::kNonFinite);
  EXPECT_EQ(rls.theta(), before);
}

InputMatrixIdentifierConfig identifier_config(const config::LoadedPlant& design) {
  InputMatrixIdentifierConfig c;
  c.a = *design.a;
  c.b_prior = *design.b;
  return c;
}

// Open loop on the damaged plant, random voltage steps, the true state: B̂ is the damaged B
// (Eq. 160) though the prior is Eq. 158's, and a real-time gap in the periods costs nothing.
TEST(InputMatrixIdentifier, FindsTheDamagedInputMatrixFromTheStateAndAppliedInput) {
  const auto design = config::load_plant(kConfig + "/plant/linear.pbtxt");
  const auto damaged = config::load_plant(kConfig + "/plant/linear_damaged.pbtxt");
  InputMatrixIdentifier id(identifier_config(design));
  const PlantSimulator sim(damaged.model, 0.002, 2);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> volts(-10.0, 10.0);
  StateVector x = StateVector::Zero();
  InputVector u = InputVector::Zero(), applied = InputVector::Zero();
  for (std::uint64_t k = 0; k < 3000; ++k) {
    if (k % 50 == 0) u = InputVector(volts(rng), volts(rng));
    // Pull the angles back to keep the run near the origin, as a loop would.
    const InputVector held = u - 20.0 * Eigen::Vector2d(x[kPitch] + x[kYaw], x[kYaw] - x[kPitch]);
    if (k % 700 != 0) id.observe(k, x, applied);  // every 700th period lost on the way
    x = sim.advance_body(x, held);
    applied = held;
  }
  const InputMatrix b = id.b(), truth = *damaged.b;
  EXPECT_LT((b - truth).cwiseAbs().maxCoeff(), 2e-4) << b;
  EXPECT_LT(id.b_std().maxCoeff(), 1e-3);
  EXPECT_LT(id.offset_rad_s2().cwiseAbs().maxCoeff(), 1e-3);
}

double bound_of(const std::string& plant_file) {
  const auto plant = config::load_plant(kConfig + "/" + plant_file);
  const Scenario s = config::load_scenario(kConfig + "/scenarios/test1.pbtxt");
  const PlantSimulator sim(plant.model, s.period_s);
  return compute_bound(sim, s, BoundOptions{}).performance_index;
}

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

int count(const std::vector<TunerEvent>& events, TunerEvent::Kind kind) {
  int n = 0;
  for (const auto& e : events) n += e.kind == kind;
  return n;
}

// What the self-tuning controller is for, on linear Test 2 (the damaged B of Eq. 160): the
// fixed LQR is at 1.075x the bound; the self-tuning one identifies B, promotes one design
// and ends within 1.03x.
TEST(SelfTuning, LqrOnLinearTest2PromotesOneDesignAndEndsWithin1_03xOfTheBound) {
  const double bound = bound_of("plant/linear_damaged.pbtxt");
  const CaseRun fixed = run_case("lqr", "plant/linear_damaged.pbtxt");
  const CaseRun st = run_case("lqr_self_tuning", "plant/linear_damaged.pbtxt");
  print(st);
  std::printf("bound %.4f, fixed %.4f (%.3fx), self-tuning %.4f (%.3fx)\n", bound,
              fixed.result.performance_index, fixed.result.performance_index / bound,
              st.result.performance_index, st.result.performance_index / bound);
  EXPECT_GT(fixed.result.performance_index, 1.05 * bound);
  EXPECT_LE(st.result.performance_index, 1.03 * bound);
  EXPECT_EQ(count(st.events, TunerEvent::Kind::kPromoted), 1);
  EXPECT_EQ(count(st.events, TunerEvent::Kind::kFrozen), 0);
  const InputMatrix truth = *config::load_plant(kConfig + "/plant/linear_damaged.pbtxt").b;
  EXPECT_LT((st.b_identified - truth).cwiseAbs().maxCoeff(), 0.002) << st.b_identified;
}

// On the healthy plant B̂ stays within 10 % of the design's: nothing is designed, and the run
// is the fixed LQR's to the last bit.
TEST(SelfTuning, LqrOnLinearTest1DesignsNothingAndIsTheFixedDesign) {
  const CaseRun fixed = run_case("lqr", "plant/linear.pbtxt");
  const CaseRun st = run_case("lqr_self_tuning", "plant/linear.pbtxt");
  EXPECT_EQ(count(st.events, TunerEvent::Kind::kDesignStarted), 0);
  EXPECT_EQ(st.result.performance_index, fixed.result.performance_index);
}

// The background thread's timing never shows: two runs are the same to the last bit.
TEST(SelfTuning, TwoRunsAreIdentical) {
  const CaseRun a = run_case("lqr_self_tuning", "plant/linear_damaged.pbtxt");
  const CaseRun b = run_case("lqr_self_tuning", "plant/linear_damaged.pbtxt");
  EXPECT_EQ(a.result.performance_index, b.result.performance_index);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) EXPECT_EQ(a.events[i].k, b.events[i].k);
}

// A self-tuning LQR on the damaged plant built from its config, with the designer replaced.
ClosedLoopResult run_with_designer(Designer designer, std::vector<TunerEvent>* events) {
  const auto design = config::load_plant(kConfig + "/plant/linear.pbtxt");
  const auto damaged = config::load_plant(kConfig + "/plant/linear_damaged.pbtxt");
  const Scenario s = config::load_scenario(kConfig + "/scenarios/test1.pbtxt");
  SelfTuningConfig c;
  c.identifier = identifier_config(design);
  SelfTuningController st(c, designer, *design.b);
  IdealSensors sensors;
  PassthroughEstimator estimator;
  const ClosedLoopResult r =
      run_closed_loop(s, PlantSimulator(damaged.model, 0.002, 2), sensors, estimator, st);
  *events = st.events();
  return r;
}

LqrConfig lqr_on(const InputMatrix& b) {
  LqrConfig c;
  c.a = *config::load_plant(kConfig + "/plant/linear.pbtxt").a;
  c.b = b;
  c.q_diag = {200, 200, 5, 5, 200, 200};
  return c;
}

// A design that throws is never installed, and the run is the first design's throughout.
TEST(SelfTuning, ADesignThatFailsIsNeverInstalled) {
  const InputMatrix b0 = *config::load_plant(kConfig + "/plant/linear.pbtxt").b;
  std::vector<TunerEvent> events, fixed_events;
  const Designer failing = [b0](const InputMatrix& b) -> std::unique_ptr<Controller> {
    if (b != b0) throw std::invalid_argument("lqr: design_model is not controllable");
    return std::make_unique<LqrController>(lqr_on(b));
  };
  const Designer never = [](const InputMatrix& b) -> std::unique_ptr<Controller> {
    return std::make_unique<LqrController>(lqr_on(b));
  };
  const ClosedLoopResult r = run_with_designer(failing, &events);
  EXPECT_GE(count(events, TunerEvent::Kind::kDesignFailed), 1);
  EXPECT_EQ(count(events, TunerEvent::Kind::kInstalled), 0);
  EXPECT_EQ(count(events, TunerEvent::Kind::kPromoted), 0);
  // The same run with designs that succeed is another run: the failure changed nothing else.
  const ClosedLoopResult ok = run_with_designer(never, &fixed_events);
  EXPECT_GE(count(fixed_events, TunerEvent::Kind::kPromoted), 1);
  EXPECT_NE(r.performance_index, ok.performance_index);
}

// A design that destabilises the identified plant (its B's sign flipped) runs as the shadow,
// diverges in the probe, and never takes charge.
TEST(SelfTuning, AnUnstableDesignIsNeverPromoted) {
  const InputMatrix b0 = *config::load_plant(kConfig + "/plant/linear.pbtxt").b;
  std::vector<TunerEvent> events;
  const Designer flipped = [b0](const InputMatrix& b) -> std::unique_ptr<Controller> {
    return std::make_unique<LqrController>(lqr_on(b == b0 ? b : InputMatrix(-b)));
  };
  const ClosedLoopResult r = run_with_designer(flipped, &events);
  EXPECT_GE(count(events, TunerEvent::Kind::kInstalled), 1);
  EXPECT_EQ(count(events, TunerEvent::Kind::kPromoted), 0);
  bool ran_away = false;
  for (const auto& e : events) ran_away |= e.text.find("ran away") != std::string::npos;
  EXPECT_TRUE(ran_away);
  EXPECT_TRUE(std::isfinite(r.performance_index));
  EXPECT_LT(r.performance_index, 10.0);
}

// On the nonlinear model the thrust is quadratic in V: no one B describes it. The identified
// model must predict the recorded closed loop before its design may take charge; without that
// check the self-tuning MPC promoted designs that made nonlinear Test 2 2.4 times worse.
TEST(SelfTuning, AModelThatDoesNotPredictTheClosedLoopPromotesNothingHarmful) {
  const std::string dir = ::testing::TempDir() + "/st_nrmse";
  std::filesystem::remove_all(dir);
  std::filesystem::copy(kConfig, dir, std::filesystem::copy_options::recursive);
  std::string text;
  {
    std::ifstream in(dir + "/controllers/mpc_self_tuning.pbtxt");
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto at = text.find("max_closed_loop_nrmse: 0.2");
  ASSERT_NE(at, std::string::npos);
  write(dir + "/controllers/unchecked.pbtxt", text.replace(at, 26, "max_closed_loop_nrmse: 10"));
  const auto run = [&](const std::string& controller) {
    const auto plant = config::load_plant(dir + "/plant/nonlinear_damaged.pbtxt");
    const Scenario s = config::load_scenario(dir + "/scenarios/test1.pbtxt");
    auto c =
        make_controller(load_controller_config(dir + "/controllers/" + controller + ".pbtxt"), dir);
    IdealSensors sensors;
    PassthroughEstimator estimator;
    return run_closed_loop(s, PlantSimulator(plant.model, s.period_s), sensors, estimator, *c)
        .performance_index;
  };
  const double fixed = run("mpc"), checked = run("mpc_self_tuning"), unchecked = run("unchecked");
  std::printf("nonlinear Test 2, ideal sensors: mpc %.4f, self-tuning %.4f, unchecked %.4f\n",
              fixed, checked, unchecked);
  EXPECT_LT(checked, 1.01 * fixed);
  EXPECT_GT(unchecked, 1.5 * fixed);
}

// Identification without excitation says so, and says when it learns again.
TEST(SelfTuning, SaysWhenExcitationIsLostAndWhenItIsBack) {
  const CaseRun st = run_case("lqr_self_tuning", "plant/linear.pbtxt");
  ASSERT_GE(count(st.events, TunerEvent::Kind::kPaused), 1);
  EXPECT_EQ(st.events.front().kind, TunerEvent::Kind::kPaused);  // the hold before 5 s
  EXPECT_LT(st.events.front().k, 2600u);
  EXPECT_EQ(st.events[1].kind, TunerEvent::Kind::kResumed);  // the pitch step at 5 s
  EXPECT_GE(st.events[1].k, 2500u);
}

// Bad tuning files are named by file and field.
TEST(SelfTuning, BadTuningFilesNameTheFileAndField) {
  const std::string dir = ::testing::TempDir() + "/st_config";
  std::filesystem::create_directories(dir + "/controllers");
  std::filesystem::create_directories(dir + "/plant");
  std::filesystem::copy_file(kConfig + "/plant/linear.pbtxt", dir + "/plant/linear.pbtxt",
                             std::filesystem::copy_options::overwrite_existing);
  const auto expect_error = [&](const std::string& body, const std::string& field) {
    const std::string path = dir + "/controllers/bad.pbtxt";
    write(path, "algorithm: \"self_tuning\"\n" + body);
    try {
      make_controller(load_controller_config(path), dir);
      ADD_FAILURE() << "accepted: " << body;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.pbtxt"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_error("lqr { }\n", "self_tuning");          // no self_tuning block
  expect_error("self_tuning { }\n", "self_tuning");  // no design block
  expect_error("self_tuning { }\nlqr { }\nmpc { }\n", "self_tuning");
  expect_error("self_tuning { block_periods: 0 }\nlqr { }\n", "self_tuning.block_periods");
  expect_error("self_tuning { forgetting: 1.5 }\nlqr { }\n", "self_tuning.forgetting");
  expect_error("self_tuning { probe_hold_s: 0 }\nlqr { }\n", "self_tuning.probe_hold_s");
  expect_error("self_tuning { }\nlqr { r_diag: [0, 1] }\n", "lqr.r_diag");
}

}  // namespace
}  // namespace aero
