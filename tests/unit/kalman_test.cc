// The Kalman filter: discretisation, the Test 1 goals against the simulator's
// truth, an honest covariance, gyro dropout, determinism, and an allocation-free update.
#include "aero/estimation/kalman.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <unsupported/Eigen/MatrixFunctions>

#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/estimation/discretize.h"
#include "aero/studies/study.h"

namespace {
std::size_t g_allocations = 0;
}  // namespace
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace aero {
namespace {

const std::string kConfigDir = AERO_CONFIG_DIR;
constexpr double kPitchCount = 2.0 * kPi / 2048.0;
constexpr double kYawCount = 2.0 * kPi / 4096.0;

TEST(Discretize, DoubleIntegratorIsExactAndExpMatchesEigen) {
  Eigen::Matrix2d f;
  f << 0, 1, 0, 0;
  const Eigen::Vector2d g(0, 1);
  const auto d = discretize_zoh<2, 1>(f, g, 0.002);
  EXPECT_NEAR(d.phi(0, 1), 0.002, 1e-18);
  EXPECT_NEAR(d.gamma(0), 0.002 * 0.002 / 2, 1e-18);  // Γ = (dt²/2, dt)
  EXPECT_NEAR(d.gamma(1), 0.002, 1e-18);
  // The filter's own 9-state matrix, over one period and over a long gap (squarings).
  const LoadedEstimator k = load_estimator_config("kalman", kConfigDir);
  Eigen::Matrix<double, 9, 9> big = Eigen::Matrix<double, 9, 9>::Zero();
  big.topLeftCorner<4, 4>() = k.kalman.a;
  big.block<2, 2>(2, 4).setIdentity();
  for (double dt : {0.002, 0.5, 7.0}) {
    const Eigen::Matrix<double, 9, 9> mine = matrix_exp<9>(big * dt);
    const Eigen::Matrix<double, 9, 9> eigen = (big * dt).exp();
    EXPECT_LT((mine - eigen).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + eigen.norm())) << dt;
  }
  // Property: e^{2M} = (e^{M})².
  const Eigen::Matrix<double, 9, 9> one = matrix_exp<9>(big * 0.3);
  EXPECT_LT((matrix_exp<9>(big * 0.6) - one * one).cwiseAbs().maxCoeff(), 1e-13);
}

// One shared study: Test 1 on the nonlinear model with the AERO's sensors and the cascade.
const EstimatorStudy& study() {
  static const EstimatorStudy s = [] {
    EstimatorStudySpec spec;
    spec.config_dir = kConfigDir;
    return run_estimator_study(spec);
  }();
  return s;
}

const EstimatorStudyRow& row(const std::string& name) {
  for (const auto& r : study().rows) {
    if (r.estimator == name) return r;
  }
  throw std::runtime_error("no row " + name);
}

double rate_rms(const StateErrors& e) {
  return std::hypot(e.component[kPitchRate].rms, e.component[kYawRate].rms);
}

TEST(KalmanOnTest1, RateErrorIsAtMostAQuarterOfTheEncoderDifference) {
  for (bool shadow : {true, false}) {
    const auto& k = shadow ? row("kalman").shadow : row("kalman").closed_loop;
    const auto& fd =
        shadow ? row("finite_difference").shadow : row("finite_difference").closed_loop;
    EXPECT_LE(rate_rms(k), 0.25 * rate_rms(fd)) << (shadow ? "shadow" : "closed loop");
    for (int axis : {kPitchRate, kYawRate}) {
      EXPECT_LE(k.component[axis].rms, 0.25 * fd.component[axis].rms) << axis;
    }
  }
  // Analytic anchors: the difference of rounded angles has an error of about
  // q/(Δt√6) while moving (0.63 rad/s for pitch) and 0 at rest, and its worst case is one
  // count per period; calibrated gyro rates carry the gyro's white noise σ_g = 0.01 rad/s,
  // uncalibrated ones its bias (about 0.02 rad/s) on top.
  const auto& fd = row("finite_difference").shadow;
  EXPECT_NEAR(fd.component[kPitchRate].max_abs, kPitchCount / 0.002, 0.01);
  const auto& calibrated = row("passthrough_calibrated").shadow;
  EXPECT_NEAR(calibrated.component[kPitchRate].rms, 0.01, 0.0015);
  EXPECT_NEAR(calibrated.component[kYawRate].rms, 0.01, 0.0015);
  EXPECT_GT(rate_rms(row("passthrough").shadow), 1.5 * rate_rms(calibrated));
  // The fused filter beats the raw gyro (passthrough) by filtering with the model.
  EXPECT_LT(rate_rms(row("kalman").shadow), 0.5 * rate_rms(row("passthrough").shadow));
}

TEST(KalmanOnTest1, AngleErrorStaysWithinOneEncoderCount) {
  for (const char* name : {"kalman", "kalman_encoder_only"}) {
    const auto& e = row(name).closed_loop;
    EXPECT_LE(e.component[kPitch].max_abs, kPitchCount) << name;
    EXPECT_LE(e.component[kYaw].max_abs, kYawCount) << name;
    // RMS well inside half a count (rounding alone gives q/√12 = 0.29 counts).
    EXPECT_LE(e.component[kPitch].rms, 0.5 * kPitchCount) << name;
    EXPECT_LE(e.component[kYaw].rms, 0.5 * kYawCount) << name;
  }
}

TEST(KalmanOnTest1, GyroBiasWithinTenPercentAfterTenSeconds) {
  const EstimatorStudy& s = study();
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(s.bias_relative_error_max[i], 0.10) << "axis " << i;
    // The true bias has drifted during the run, and the estimate followed it.
    EXPECT_NEAR(s.bias_estimate_end[i], s.bias_true_end[i], 0.05 * std::abs(s.bias_true_end[i]));
  }
}

TEST(KalmanOnTest1, SaysWhichModeItIsInAndDoesNotSpoilTheControl) {
  EXPECT_EQ(row("kalman").counters.encoder_only, 0u);
  EXPECT_EQ(row("kalman_encoder_only").counters.encoder_only, study().steps);
  EXPECT_EQ(row("kalman").counters.accepted, study().steps);
  // Closed loop on the estimate: the performance index (Eq. 159) within 1 % of the one
  // with ideal sensors.
  for (const char* name : {"kalman", "kalman_encoder_only"}) {
    EXPECT_NEAR(row(name).performance_index, study().ideal_performance_index,
                0.01 * study().ideal_performance_index)
        << name;
  }
}

struct Rig {
  Scenario scenario = config::load_scenario(kConfigDir + "/scenarios/test1.pbtxt");
  config::LoadedPlant plant_cfg = config::load_plant(kConfigDir + "/plant/nonlinear.pbtxt");
  PlantSimulator plant{plant_cfg.model, scenario.period_s};
  AeroSensorConfig sensors = config::load_sensors(kConfigDir + "/sensors/aero.pbtxt").config;
  LoadedController controller = load_controller_config(kConfigDir + "/controllers/cascade.pbtxt");

  RecordedRun run(StateEstimator& est) {
    AeroSensors s(sensors);
    auto c = make_controller(controller, kConfigDir);
    return run_recorded(scenario, plant, s, est, *c);
  }
};

TEST(KalmanEstimator, CovarianceIsHonestAboutTheRateError) {
  Rig rig;
  KalmanEstimator kf(load_estimator_config("kalman", kConfigDir).kalman);
  const RecordedRun run = rig.run(kf);
  kf.reset();
  std::size_t inside = 0, inside_1sigma = 0, n = 0;
  for (std::size_t i = 0; i < run.readings.size(); ++i) {
    const Estimate e = kf.update(run.readings[i]);
    if (i < 500) continue;  // the first second: convergence from the prior
    for (int axis : {kPitchRate, kYawRate}) {
      ++n;
      const double err = std::abs(e.x[axis] - run.truth[i][axis]);
      const double sigma = std::sqrt(kf.covariance()(axis, axis));
      inside += err <= 3.0 * sigma;
      inside_1sigma += err <= sigma;
    }
  }
  // A Gaussian error lies within 3σ 99.7 % and within 1σ 68 % of the time (measured here:
  // 99.7 %, and the 1σ share printed on failure). Too small a covariance fails the first
  // bound, a needlessly large one the second.
  const double fraction = static_cast<double>(inside) / static_cast<double>(n);
  const double fraction_1sigma = static_cast<double>(inside_1sigma) / static_cast<double>(n);
  EXPECT_GT(fraction, 0.98) << fraction;
  EXPECT_GT(fraction_1sigma, 0.55) << fraction_1sigma;
  EXPECT_LT(fraction_1sigma, 0.85) << fraction_1sigma;
  EXPECT_FALSE(kf.update(run.readings.back()).valid);  // a repeat is never published
}

TEST(KalmanEstimator, FallsBackToEncoderOnlyWhileTheGyroIsAbsent) {
  Rig rig;
  KalmanEstimator kf(load_estimator_config("kalman", kConfigDir).kalman);
  const RecordedRun run = rig.run(kf);
  kf.reset();
  double worst_rate_in_dropout = 0.0, quality_before = 0.0, quality_late = 0.0;
  for (std::size_t i = 0; i < run.readings.size(); ++i) {
    SensorReading r = run.readings[i];
    const bool dropout = r.t_ns >= 30'000'000'000 && r.t_ns < 40'000'000'000;  // a yaw step
    if (dropout) {
      r.has_gyro = false;
      r.gyro_rad_s.setConstant(std::nan(""));  // not read when absent
    }
    const Estimate e = kf.update(r);
    ASSERT_TRUE(e.valid) << i;
    EXPECT_EQ(e.mode, dropout ? EstimatorMode::kEncoderOnly : EstimatorMode::kKalman) << i;
    if (r.t_ns == 29'998'000'000) quality_before = e.quality;
    if (r.t_ns == 39'998'000'000) quality_late = e.quality;
    if (dropout) {
      for (int axis : {kPitchRate, kYawRate}) {
        worst_rate_in_dropout =
            std::max(worst_rate_in_dropout, std::abs(e.x[axis] - run.truth[i][axis]));
      }
    }
  }
  EXPECT_EQ(kf.counters().encoder_only, 5000u);
  EXPECT_EQ(kf.counters().non_finite, 0u);
  EXPECT_GT(quality_late, quality_before);  // less confident without the gyro, and says so
  EXPECT_LT(worst_rate_in_dropout, 0.2);    // encoder-only keeps a usable rate (FD: 1.5)
}

TEST(KalmanEstimator, SameReadingsGiveTheSameEstimatesBitForBit) {
  Rig rig;
  auto a = make_estimator("kalman", kConfigDir);
  auto b = make_estimator("kalman", kConfigDir);
  const RecordedRun ra = rig.run(*a);
  const RecordedRun rb = rig.run(*b);
  ASSERT_EQ(ra.result.trace.size(), rb.result.trace.size());
  for (std::size_t i = 0; i < ra.result.trace.size(); ++i) {
    ASSERT_EQ(ra.result.trace[i].x_estimate, rb.result.trace[i].x_estimate) << i;
    ASSERT_EQ(ra.result.trace[i].x_true, rb.result.trace[i].x_true) << i;
  }
  EXPECT_EQ(ra.result.performance_index, rb.result.performance_index);
}

TEST(KalmanEstimator, UpdateDoesNotAllocate) {
  // The readings `tools/aero bench` times, through every estimator.
  const std::vector<SensorReading> readings =
      bench_readings(5000, config::load_sensors(kConfigDir + "/sensors/aero.pbtxt").config);
  ASSERT_EQ(readings.size(), 5000u);
  for (const char* name : {"kalman", "kalman_encoder_only", "passthrough", "finite_difference"}) {
    auto est = make_estimator(name, kConfigDir);
    est->update(readings[0]);
    const std::size_t before = g_allocations;
    double sum = 0.0;
    for (std::size_t i = 1; i < readings.size(); ++i) sum += est->update(readings[i]).x.sum();
    EXPECT_EQ(g_allocations, before) << name;
    EXPECT_TRUE(std::isfinite(sum)) << name;
  }
}

}  // namespace
}  // namespace aero
