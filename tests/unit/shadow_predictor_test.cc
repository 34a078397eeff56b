// Shadow prediction on nonlinear Test 1, in-process: a controller in shadow
// is scored by the PI the predictor says it would have reached; then it runs in charge, and
// the prediction must be within 15 % of what it really reaches. Also: predicting the
// controller that IS in charge reproduces its PI to rounding (the fork machinery adds no
// error of its own), and the tracker copy computes what the real shadow computed.
#include "aero/sim/shadow_predictor.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/config/text_proto.h"
#include "aero/estimation/estimator.h"
#include "aero/estimation/sensor_model.h"
#include "aero/sim/closed_loop.h"

namespace aero {
namespace {

const std::string kConfig = AERO_CONFIG_DIR;

std::unique_ptr<Controller> make(const std::string& name) {
  return make_controller(load_controller_config(kConfig + "/controllers/" + name + ".pbtxt"),
                         kConfig);
}

struct Fixture {
  config::LoadedPlant plant = config::load_plant(kConfig + "/plant/nonlinear.pbtxt");
  Scenario test1 = config::load_scenario(kConfig + "/scenarios/test1.pbtxt");
  PlantSimulator sim{plant.model, test1.period_s};

  ClosedLoopResult run(Controller& c, bool trace) const {
    IdealSensors sensors;
    PassthroughEstimator estimator;
    ClosedLoopOptions options;
    options.keep_trace = trace;
    return run_closed_loop(test1, sim, sensors, estimator, c, options);
  }

  // Feeds the shadow's measured loop, built from the trace of the run in charge, to a
  // predictor. `shadow_u`, when given, receives the tracker's command per period.
  double predict(const std::string& shadow, const ClosedLoopResult& in_charge,
                 std::vector<InputVector>* shadow_u = nullptr,
                 std::vector<ShadowSegment>* segments = nullptr) const {
    ShadowPredictorConfig config;
    config.period_s = test1.period_s;
    ShadowPredictor predictor(make(shadow), plant.model, test1.schedule, config);
    InputVector applied_prev = InputVector::Zero();
    for (const TraceSample& s : in_charge.trace) {
      const InputVector u =
          predictor.observe(s.k, static_cast<std::int64_t>(s.k) * test1.period_ns(), s.x_estimate,
                            s.x_true, applied_prev);
      if (shadow_u) shadow_u->push_back(u);
      applied_prev = s.u;
    }
    if (segments) *segments = predictor.segments();
    return predictor.predicted_pi();
  }
};

TEST(ShadowPredictor, PredictsEachControllersTest1IndexWithin15PercentFromShadow) {
  const Fixture f;
  const auto t0 = std::chrono::steady_clock::now();
  ClosedLoopResult by_cascade, by_lqr;
  {
    auto c = make("cascade");
    by_cascade = f.run(*c, true);
    auto l = make("lqr");
    by_lqr = f.run(*l, true);
  }
  for (const std::string name : {"cascade", "lqr", "mpc", "mrac"}) {
    const bool cascade_shadow = name == std::string("cascade");
    const ClosedLoopResult& in_charge = cascade_shadow ? by_lqr : by_cascade;
    std::vector<ShadowSegment> segments;
    const double predicted = f.predict(name, in_charge, nullptr, &segments);
    auto alone = make(name);
    const double actual = f.run(*alone, false).performance_index;
    const double rel = (predicted - actual) / actual;
    std::printf("%-8s shadow of %-8s predicted PI %.4f  in charge %.4f  (%+.1f %%), %zu segments\n",
                name.c_str(), cascade_shadow ? "lqr" : "cascade", predicted, actual, 100 * rel,
                segments.size());
    EXPECT_EQ(segments.size(), f.test1.schedule.steps().size()) << name;
    ASSERT_TRUE(std::isfinite(predicted)) << name;
    EXPECT_LT(std::abs(rel), 0.15) << name << " predicted " << predicted << " actual " << actual;
  }
  std::printf("took %.1f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

// The controller in charge predicted from its own run: every fork starts from the state
// and controller state the real run had there, so the segments replay the run exactly.
TEST(ShadowPredictor, PredictingTheControllerInChargeReproducesItsIndexAndCommands) {
  const Fixture f;
  for (const std::string name : {"cascade", "lqr", "mpc", "mrac"}) {
    auto c = make(name);
    const ClosedLoopResult r = f.run(*c, true);
    std::vector<InputVector> tracker_u;
    std::vector<ShadowSegment> segments;
    const double predicted = f.predict(name, r, &tracker_u, &segments);
    EXPECT_NEAR(predicted, r.performance_index, 1e-9 * r.performance_index) << name;
    for (const ShadowSegment& seg : segments) {
      PerformanceIndex pi;
      for (std::uint64_t k = seg.k_from; k < seg.k_from + seg.periods; ++k) {
        const TraceSample& s = r.trace[k];
        pi.add(s.reference, s.x_true[kPitch], s.x_true[kYaw], f.test1.period_s);
      }
      EXPECT_NEAR(seg.performance_index, pi.value(), 1e-9 * pi.value() + 1e-15)
          << name << " segment from k " << seg.k_from;
    }
    ASSERT_EQ(tracker_u.size(), r.trace.size());
    double max_diff = 0.0;
    for (std::size_t k = 0; k < r.trace.size(); ++k) {
      max_diff = std::max(max_diff, (tracker_u[k] - r.trace[k].u).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(max_diff, 1e-12) << name << ": the tracker is not the controller";
  }
}

// The forks partition the run at the setpoint changes, and periods the recorder never got
// (lost samples) are simulated through: the segments still cover every period, and the
// prediction hardly moves.
TEST(ShadowPredictor, SegmentsStartAtEverySetpointChangeAndCoverGaps) {
  const Fixture f;
  auto c = make("cascade");
  const ClosedLoopResult r = f.run(*c, true);
  ShadowPredictorConfig config;
  config.period_s = f.test1.period_s;
  ShadowPredictor full(make("lqr"), f.plant.model, f.test1.schedule, config);
  ShadowPredictor gappy(make("lqr"), f.plant.model, f.test1.schedule, config);
  InputVector applied_prev = InputVector::Zero();
  for (const TraceSample& s : r.trace) {
    const std::int64_t t_ns = static_cast<std::int64_t>(s.k) * f.test1.period_ns();
    full.observe(s.k, t_ns, s.x_estimate, s.x_true, applied_prev);
    if (s.k % 97 != 50) gappy.observe(s.k, t_ns, s.x_estimate, s.x_true, applied_prev);
    applied_prev = s.u;
  }
  const auto& steps = f.test1.schedule.steps();
  for (const ShadowPredictor* p : {&full, &gappy}) {
    const auto segments = p->segments();
    ASSERT_EQ(segments.size(), steps.size());
    std::uint64_t periods = 0;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      EXPECT_EQ(segments[i].k_from,
                static_cast<std::uint64_t>(steps[i].t_from_ns / f.test1.period_ns()));
      // From rest at the zero command the first segment has no error; every step after does.
      if (i > 0) {
        EXPECT_GT(segments[i].performance_index, 1e-3) << i;
      }
      periods += segments[i].periods;
    }
    EXPECT_EQ(periods, f.test1.steps());
  }
  EXPECT_LT(gappy.observed(), full.observed());
  EXPECT_NEAR(gappy.predicted_pi(), full.predicted_pi(), 0.01 * full.predicted_pi());
}

// A controller clearly worse than the one in charge (a slow cascade, PI far above the
// others'): the prediction follows the shadow, not the controller in charge.
TEST(ShadowPredictor, DistinguishesAMuchWorseController) {
  const Fixture f;
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/cascade_slow.pbtxt";
  std::string text = config::read_file(kConfig + "/controllers/cascade.pbtxt");
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("pitch_kp_outer_1_s: 4.0", "pitch_kp_outer_1_s: 1.0");
  replace("yaw_kp_outer_1_s: 2.5", "yaw_kp_outer_1_s: 0.8");
  std::ofstream(path) << text;
  const LoadedController slow = load_controller_config(path);
  auto lqr = make("lqr");
  const ClosedLoopResult by_lqr = f.run(*lqr, true);
  ShadowPredictorConfig config;
  config.period_s = f.test1.period_s;
  ShadowPredictor predictor(make_controller(slow, kConfig), f.plant.model, f.test1.schedule,
                            config);
  InputVector applied_prev = InputVector::Zero();
  for (const TraceSample& s : by_lqr.trace) {
    predictor.observe(s.k, static_cast<std::int64_t>(s.k) * f.test1.period_ns(), s.x_estimate,
                      s.x_true, applied_prev);
    applied_prev = s.u;
  }
  auto alone = make_controller(slow, kConfig);
  const double actual = f.run(*alone, false).performance_index;
  const double predicted = predictor.predicted_pi();
  std::printf("slow cascade: predicted %.4f, in charge %.4f (%+.1f %%); lqr %.4f\n", predicted,
              actual, 100 * (predicted - actual) / actual, by_lqr.performance_index);
  EXPECT_GT(actual, 1.3 * by_lqr.performance_index);  // the premise: clearly worse
  EXPECT_GT(predicted, 1.3 * by_lqr.performance_index);
  EXPECT_LT(std::abs(predicted - actual), 0.15 * actual);
}

// On the rig's sensors through the Kalman filter: the shadow is fed the filter's estimate,
// the forks run the configured estimator (on ideal sensors), and the prediction is checked
// against the shadow in charge with the same noisy sensors and filter.
TEST(ShadowPredictor, WorksWithTheConfiguredEstimatorOnNoisySensors) {
  const Fixture f;
  const auto run_noisy = [&](Controller& c) {
    auto sensors = make_sensor_model("aero", kConfig);
    auto estimator = make_estimator("kalman", kConfig);
    ClosedLoopOptions options;
    options.keep_trace = true;
    return run_closed_loop(f.test1, f.sim, *sensors, *estimator, c, options);
  };
  auto cascade = make("cascade");
  const ClosedLoopResult by_cascade = run_noisy(*cascade);
  ShadowPredictorConfig config;
  config.period_s = f.test1.period_s;
  config.make_estimator = [] { return make_estimator("kalman", kConfig); };
  ShadowPredictor predictor(make("lqr"), f.plant.model, f.test1.schedule, config);
  InputVector applied_prev = InputVector::Zero();
  for (const TraceSample& s : by_cascade.trace) {
    predictor.observe(s.k, static_cast<std::int64_t>(s.k) * f.test1.period_ns(), s.x_estimate,
                      s.x_true, applied_prev);
    applied_prev = s.u;
  }
  auto lqr = make("lqr");
  const double actual = run_noisy(*lqr).performance_index;
  const double predicted = predictor.predicted_pi();
  std::printf("lqr on aero sensors + kalman: predicted %.4f, in charge %.4f (%+.1f %%)\n",
              predicted, actual, 100 * (predicted - actual) / actual);
  EXPECT_LT(std::abs(predicted - actual), 0.15 * actual);
}

class NoClone final : public Controller {
 public:
  ControlOutput step(const ControlInput&) override { return {}; }
  void reset() override {}
  std::string algorithm() const override { return "no_clone"; }
};

TEST(ShadowPredictor, RejectsAControllerThatCannotCloneAndBadConfig) {
  const Fixture f;
  ShadowPredictorConfig config;
  EXPECT_THROW(
      ShadowPredictor(std::make_unique<NoClone>(), f.plant.model, f.test1.schedule, config),
      std::invalid_argument);
  EXPECT_THROW(ShadowPredictor(nullptr, f.plant.model, f.test1.schedule, config),
               std::invalid_argument);
  EXPECT_THROW(ShadowPredictor(make("cascade"), nullptr, f.test1.schedule, config),
               std::invalid_argument);
  config.period_s = 0.0;
  EXPECT_THROW(ShadowPredictor(make("cascade"), f.plant.model, f.test1.schedule, config),
               std::invalid_argument);
}

}  // namespace
}  // namespace aero
