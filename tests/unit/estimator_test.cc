// Estimators by config, their input rules, and the offline mode over a real AERO log.
#include "aero/estimation/estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "aero/config/estimator_loader.h"
#include "aero/config/text_proto.h"
#include "aero/estimation/kalman.h"
#include "aero/studies/offline.h"

namespace aero {
namespace {

const std::string kConfigDir = AERO_CONFIG_DIR;
constexpr double kPitchCount = 2.0 * kPi / 2048.0;
constexpr double kYawCount = 2.0 * kPi / 4096.0;

SensorReading reading(std::uint64_t k, double pitch = 0.0, double yaw = 0.0) {
  SensorReading r;
  r.k = k;
  r.t_ns = static_cast<std::int64_t>(k) * 2000000;
  r.pitch_rad = pitch;
  r.yaw_rad = yaw;
  return r;
}

TEST(PassthroughEstimator, GivesEncoderAnglesAndGyroRatesAsSection61) {
  PassthroughEstimator p;
  SensorReading r = reading(0, deg_to_rad(40.0), 0.2);
  r.gyro_rad_s = body_rates_rad_s(StateVector(deg_to_rad(40.0), 0.2, 0.3, 1.2));
  const Estimate e = p.update(r);
  EXPECT_TRUE(e.valid);
  EXPECT_EQ(e.mode, EstimatorMode::kPassthrough);
  EXPECT_NEAR(e.x[kPitchRate], 0.3, 1e-15);
  EXPECT_NEAR(e.x[kYawRate], 1.2, 1e-14);
  EXPECT_EQ(e.x[kPitch], deg_to_rad(40.0));
}

TEST(PassthroughEstimator, CalibrationRemovesTheBiasMeasuredAtRest) {
  PassthroughConfig c;
  c.gyro_calibration_s = 1.0;
  PassthroughEstimator p(c);
  const Eigen::Vector3d bias(0.02, -0.01, 0.015);
  Estimate e;
  for (std::uint64_t k = 0; k < 1000; ++k) {
    SensorReading r = reading(k);
    // At rest for 1 s, then turning at 0.5 rad/s in yaw at zero pitch.
    r.gyro_rad_s = bias + (k >= 500 ? Eigen::Vector3d(0, 0, 0.5) : Eigen::Vector3d::Zero());
    e = p.update(r);
  }
  EXPECT_NEAR((p.gyro_bias_rad_s() - bias).norm(), 0.0, 1e-15);
  EXPECT_NEAR(e.x[kYawRate], 0.5, 1e-12);
  EXPECT_NEAR(e.x[kPitchRate], 0.0, 1e-12);
}

TEST(FiniteDifferenceEstimator, DifferencesTheEncoderAngles) {
  FiniteDifferenceEstimator f;
  f.update(reading(0, 0.0, 0.0));
  const Estimate e = f.update(reading(1, 2 * kPitchCount, -3 * kYawCount));
  EXPECT_NEAR(e.x[kPitchRate], 2 * kPitchCount / 0.002, 1e-12);
  EXPECT_NEAR(e.x[kYawRate], -3 * kYawCount / 0.002, 1e-12);
  EXPECT_EQ(e.mode, EstimatorMode::kFiniteDifference);
}

// Feeds k = 0..9 with a duplicate of k = 5 and a late k = 3 after k = 6; the estimates of
// k = 0..9 must be those of the clean stream, bit for bit: nothing integrated twice.
void expect_skips_repeats(StateEstimator& est) {
  auto r = [](std::uint64_t k) {
    SensorReading s = reading(k, 0.01 * k, -0.02 * k);
    s.gyro_rad_s = Eigen::Vector3d(0.0, 5.0, -10.0);
    s.applied = InputVector(5.0, 6.0);
    return s;
  };
  est.reset();
  std::vector<Estimate> clean;
  for (std::uint64_t k = 0; k < 10; ++k) clean.push_back(est.update(r(k)));
  est.reset();
  std::vector<Estimate> got;
  for (std::uint64_t k = 0; k < 10; ++k) {
    got.push_back(est.update(r(k)));
    if (k == 5) {
      const Estimate dup = est.update(r(5));
      EXPECT_FALSE(dup.valid);
      EXPECT_EQ(dup.mode, EstimatorMode::kInvalid);
    }
    if (k == 6) {
      EXPECT_FALSE(est.update(r(3)).valid);
    }
  }
  SensorReading same_time = r(11);
  same_time.t_ns = r(9).t_ns;  // a new k at an old time: not a new sample either
  EXPECT_FALSE(est.update(same_time).valid);
  for (std::size_t i = 0; i < clean.size(); ++i) {
    EXPECT_EQ(got[i].x, clean[i].x) << est.name() << " k=" << i;
    EXPECT_TRUE(got[i].valid);
  }
  const EstimatorCounters c = est.counters();
  EXPECT_EQ(c.accepted, 10u) << est.name();
  EXPECT_EQ(c.duplicates, 2u) << est.name();
  EXPECT_EQ(c.out_of_order, 1u) << est.name();
}

TEST(Estimators, CountAndSkipDuplicateAndOutOfOrderSamples) {
  for (const char* name : {"passthrough", "kalman", "kalman_encoder_only", "finite_difference"}) {
    auto est = make_estimator(name, kConfigDir);
    expect_skips_repeats(*est);
  }
}

TEST(KalmanEstimator, NonFiniteInputResetsConfidenceAndIsNeverPublished) {
  auto est = make_estimator("kalman", kConfigDir);
  Estimate e;
  for (std::uint64_t k = 0; k < 2000; ++k) e = est->update(reading(k));
  const double settled = e.quality;
  SensorReading bad = reading(2000);
  bad.gyro_rad_s.y() = std::nan("");
  const Estimate b = est->update(bad);
  EXPECT_FALSE(b.valid);
  EXPECT_EQ(b.mode, EstimatorMode::kInvalid);
  EXPECT_EQ(est->counters().non_finite, 1u);
  EXPECT_EQ(est->counters().covariance_resets, 1u);
  // The next good sample starts again from the initial covariance: one update cannot bring
  // it back to the settled confidence.
  const Estimate next = est->update(reading(2001));
  EXPECT_TRUE(next.valid);
  EXPECT_GT(next.quality, 100.0 * settled);
  SensorReading bad_encoder = reading(2002, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(est->update(bad_encoder).valid);
  SensorReading bad_input = reading(2003);
  bad_input.applied[kV1] = std::nan("");
  EXPECT_FALSE(est->update(bad_input).valid);
  EXPECT_EQ(est->counters().non_finite, 3u);
}

TEST(EstimatorLoader, BuildsEachAlgorithmAndNamesTheFieldOfABadFile) {
  EXPECT_EQ(make_estimator("kalman", kConfigDir)->name(), "kalman");
  EXPECT_EQ(make_estimator("passthrough", kConfigDir)->name(), "passthrough");
  EXPECT_EQ(make_estimator("finite_difference", kConfigDir)->name(), "finite_difference");
  const LoadedEstimator enc = load_estimator_config("kalman_encoder_only", kConfigDir);
  EXPECT_FALSE(enc.kalman.use_gyro);
  EXPECT_DOUBLE_EQ(enc.kalman.a(2, 0), -1.45);  // Eq. 158 from plant/linear.pbtxt
  EXPECT_DOUBLE_EQ(enc.kalman.b(3, 0), -0.05);

  const std::string path = ::testing::TempDir() + "/bad_estimator.pbtxt";
  const auto expect_error = [&](const std::string& text, const std::string& field, int line) {
    std::ofstream(path) << text;
    try {
      make_estimator(path, kConfigDir);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const config::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path + ":" + std::to_string(line)), std::string::npos) << what;
      EXPECT_NE(what.find(field), std::string::npos) << what;
    }
  };
  expect_error("name: \"x\"\nalgorithm: \"ukf\"\n", "algorithm", 2);
  expect_error("algorithm: \"kalman\"\nkalman {\n  gyro_noise_rad_s: -1\n}\n",
               "kalman.gyro_noise_rad_s", 3);
  expect_error("algorithm: \"kalman\"\nkalman {\n  design_model: \"plant/nonlinear.pbtxt\"\n}\n",
               "kalman.design_model", 3);
}

// --- Offline over a real AERO log (model_verification.csv: encoder angles, no gyro). ---

const std::string kRealLog = std::string(AERO_DATA_DIR) + "/real-aero/model_verification.csv";

// Largest |∫ rate dt − Δθ_enc| over 1 s windows (every 0.5 s), trapezoidal integral.
double worst_window_mismatch(const std::vector<Estimate>& est, const CsvTable& raw, int axis,
                             double rate_scale = 1.0) {
  const int col = raw.column(axis == kPitch ? "pitch" : "yaw");
  const int rate = axis == kPitch ? kPitchRate : kYawRate;
  double worst = 0.0;
  for (std::size_t s = 0; s + 500 < est.size(); s += 250) {
    double integral = 0.0;
    for (std::size_t i = s; i < s + 500; ++i) {
      const double dt = static_cast<double>(est[i + 1].t_ns - est[i].t_ns) * 1e-9;
      integral += 0.5 * rate_scale * (est[i].x[rate] + est[i + 1].x[rate]) * dt;
    }
    const double change = raw.rows[s + 500][col] - raw.rows[s][col];
    worst = std::max(worst, std::abs(integral - change));
  }
  return worst;
}

TEST(OfflineEstimation, RealAeroLogGivesFiniteRatesConsistentWithTheAngles) {
  const CsvTable raw = read_csv(kRealLog);
  auto est = make_estimator("kalman", kConfigDir);
  const OfflineResult r = run_offline(raw, *est);
  ASSERT_EQ(r.estimates.size(), raw.rows.size());  // every row estimated, none skipped
  EXPECT_FALSE(r.has_gyro);
  EXPECT_EQ(r.counters.encoder_only, raw.rows.size());  // no gyro columns: encoder-only
  double max_yaw_rate = 0.0;
  for (const Estimate& e : r.estimates) {
    ASSERT_TRUE(e.x.allFinite());
    ASSERT_TRUE(std::isfinite(e.quality));
    EXPECT_EQ(e.mode, EstimatorMode::kEncoderOnly);
    max_yaw_rate = std::max(max_yaw_rate, std::abs(e.x[kYawRate]));
  }
  // The yaw turns ≈7 rad under 10 V on the tail motor: rates of order 1 rad/s are present,
  // so the check below is not passed by rates near zero.
  EXPECT_GT(max_yaw_rate, 0.8);
  // ∫θ̂̇ dt over a window equals Δθ̂ minus the filter's angle corrections; θ̂ stays within
  // ≈1 count of the encoder (measured 1.1 pitch, 1.0 yaw counts), so the two ends of a
  // window account for ≤ 3 counts and the corrections inside for ≤ 1: 4 counts.
  EXPECT_LT(worst_window_mismatch(r.estimates, raw, kPitch), 4 * kPitchCount);
  EXPECT_LT(worst_window_mismatch(r.estimates, raw, kYaw), 4 * kYawCount);
  // The check has teeth: rates 10 % too small, or zero, fail it by far.
  EXPECT_GT(worst_window_mismatch(r.estimates, raw, kYaw, 0.9), 10 * kYawCount);
  EXPECT_GT(worst_window_mismatch(r.estimates, raw, kPitch, 0.0), 10 * kPitchCount);
  for (const Estimate& e : r.estimates) {
    const std::size_t i = e.k;
    EXPECT_LT(std::abs(e.x[kYaw] - raw.rows[i][raw.column("yaw")]), 2 * kYawCount) << i;
  }
}

TEST(OfflineEstimation, GyroColumnsGiveTheFusedModeAndRepeatedRowsAreSkipped) {
  const std::string in = ::testing::TempDir() + "/with_gyro.csv";
  const std::string out = ::testing::TempDir() + "/with_gyro_est.csv";
  {
    std::ofstream f(in);
    f << "t,v0,v1,pitch,yaw,pitch_rate,yaw_rate\n";
    for (int k = 0; k < 1000; ++k) {
      const double t = 0.002 * k;
      f << t << ",0,0," << kPitchCount * std::round(0.1 * t / kPitchCount) << ","
        << kYawCount * std::round(0.3 * t / kYawCount) << ",0.1,0.3\n";
      if (k == 500) f << t << ",0,0,0,0,0.1,0.3\n";  // a repeated time stamp
    }
  }
  const CsvTable table = read_csv(in);
  auto est = make_estimator("kalman", kConfigDir);
  const OfflineResult r = run_offline(table, *est);
  EXPECT_TRUE(r.has_gyro);
  EXPECT_EQ(r.rows, 1001u);
  EXPECT_EQ(r.estimates.size(), 1000u);
  EXPECT_EQ(r.counters.duplicates, 1u);
  EXPECT_EQ(r.estimates.back().mode, EstimatorMode::kKalman);
  EXPECT_NEAR(r.estimates.back().x[kPitchRate], 0.1, 0.01);
  EXPECT_NEAR(r.estimates.back().x[kYawRate], 0.3, 0.01);
  write_estimates_csv(out, r.estimates);
  const CsvTable back = read_csv(out);
  EXPECT_EQ(back.columns,
            (std::vector<std::string>{"t", "pitch", "yaw", "pitch_rate", "yaw_rate", "quality"}));
  EXPECT_EQ(back.rows.size(), 1000u);
}

}  // namespace
}  // namespace aero
