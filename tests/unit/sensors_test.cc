// The AERO's sensors: quantised encoders, a body-frame gyro with white
// noise and a random-walk bias, seeded and reproducible bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <new>

#include "aero/config/sensor_loader.h"
#include "aero/config/text_proto.h"
#include "aero/estimation/aero_sensors.h"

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

AeroSensorConfig encoders_only() {
  AeroSensorConfig c;
  c.pitch_counts_per_rev = 2048;
  c.yaw_counts_per_rev = 4096;
  c.gyro_present = false;
  return c;
}

TEST(AeroSensors, EncodersAreWholeCountsRelativeToTheStart) {
  AeroSensors s(encoders_only());
  const StateVector start(0.3, -1.0, 0.0, 0.0);
  const SensorReading r0 = s.measure(0, 0, start, InputVector::Zero());
  EXPECT_EQ(r0.pitch_rad, 0.0);  // the AERO's zero is where it starts
  EXPECT_EQ(r0.yaw_rad, 0.0);
  EXPECT_FALSE(r0.has_gyro);
  // 10.4 pitch counts and -7.6 yaw counts from the start: 10 and -8 counts.
  const StateVector x(0.3 + 10.4 * kPitchCount, -1.0 - 7.6 * kYawCount, 0.0, 0.0);
  const SensorReading r = s.measure(1, 2000000, x, InputVector::Zero());
  EXPECT_NEAR(r.pitch_rad, 10 * kPitchCount, 1e-12);
  EXPECT_NEAR(r.yaw_rad, -8 * kYawCount, 1e-12);
  // Property: over a sweep, readings are whole counts within half a count of the truth.
  for (int i = 0; i < 2000; ++i) {
    const StateVector xi(0.3 + 0.000731 * i, -1.0 - 0.000419 * i, 0.0, 0.0);
    const SensorReading ri = s.measure(2 + i, 4000000 + 2000000LL * i, xi, InputVector::Zero());
    const double cp = ri.pitch_rad / kPitchCount, cy = ri.yaw_rad / kYawCount;
    EXPECT_NEAR(cp, std::round(cp), 1e-9);
    EXPECT_NEAR(cy, std::round(cy), 1e-9);
    EXPECT_LE(std::abs(ri.pitch_rad - (xi[kPitch] - 0.3)), 0.5 * kPitchCount + 1e-12);
    EXPECT_LE(std::abs(ri.yaw_rad - (xi[kYaw] + 1.0)), 0.5 * kYawCount + 1e-12);
  }
}

TEST(AeroSensors, GyroIsTheBodyRatePlusBiasAndGivesBackTheYawRate) {
  AeroSensorConfig c;
  c.gyro_bias_initial_rad_s = Eigen::Vector3d(0.01, -0.02, 0.03);
  AeroSensors s(c);
  // θp = 40°, θ̇p = 0.3, θ̇y = 1.2: body rates (−sin40°·1.2, 0.3, cos40°·1.2) (Fig. 8).
  const StateVector x(deg_to_rad(40.0), 0.5, 0.3, 1.2);
  const SensorReading r = s.measure(0, 0, x, InputVector(1.0, 2.0));
  EXPECT_NEAR(r.gyro_rad_s.x(), -std::sin(deg_to_rad(40.0)) * 1.2 + 0.01, 1e-15);
  EXPECT_NEAR(r.gyro_rad_s.y(), 0.3 - 0.02, 1e-15);
  EXPECT_NEAR(r.gyro_rad_s.z(), std::cos(deg_to_rad(40.0)) * 1.2 + 0.03, 1e-15);
  EXPECT_EQ(r.applied, InputVector(1.0, 2.0));
  // Sec. 6.1: the yaw rate from gyro x and z through the pitch angle.
  const Eigen::Vector3d unbiased = r.gyro_rad_s - c.gyro_bias_initial_rad_s;
  EXPECT_NEAR(yaw_rate_from_gyro_rad_s(unbiased, x[kPitch]), 1.2, 1e-14);
}

std::vector<SensorReading> stream(const AeroSensorConfig& c, int n) {
  AeroSensors s(c);
  std::vector<SensorReading> out;
  for (int k = 0; k < n; ++k) {
    const double t = 0.002 * k;
    const StateVector x(0.4 * std::sin(t), 2.0 * std::sin(0.3 * t), 0.4 * std::cos(t),
                        0.6 * std::cos(0.3 * t));
    out.push_back(s.measure(k, 2000000LL * k, x, InputVector::Zero()));
  }
  return out;
}

TEST(AeroSensors, SameSeedGivesTheSameReadingsBitForBit) {
  const auto c = config::load_sensors(kConfigDir + "/sensors/aero.pbtxt").config;
  const auto a = stream(c, 5000), b = stream(c, 5000);
  AeroSensorConfig other = c;
  other.seed = c.seed + 1;
  const auto d = stream(other, 5000);
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(a[i].gyro_rad_s[j], b[i].gyro_rad_s[j]);  // exact, not near
      differ += a[i].gyro_rad_s[j] != d[i].gyro_rad_s[j];
    }
    EXPECT_EQ(a[i].pitch_rad, b[i].pitch_rad);
    EXPECT_EQ(a[i].yaw_rad, b[i].yaw_rad);
  }
  EXPECT_EQ(differ, 15000);  // another seed: another stream
  // reset() starts the same stream again.
  AeroSensors s(c);
  const SensorReading first = s.measure(0, 0, StateVector::Zero(), InputVector::Zero());
  s.measure(1, 2000000, StateVector::Zero(), InputVector::Zero());
  s.reset();
  EXPECT_EQ(s.measure(0, 0, StateVector::Zero(), InputVector::Zero()).gyro_rad_s, first.gyro_rad_s);
}

TEST(AeroSensors, NoiseHasTheConfiguredMeanAndDeviation) {
  AeroSensorConfig c;
  c.gyro_noise_rad_s = 0.01;
  c.gyro_bias_initial_rad_s = Eigen::Vector3d(0.02, -0.01, 0.005);
  AeroSensors s(c);
  const int n = 40000;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum_sq = Eigen::Vector3d::Zero();
  double lag1 = 0.0, prev = 0.0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d e =
        s.measure(k, 2000000LL * k, StateVector::Zero(), InputVector::Zero()).gyro_rad_s -
        c.gyro_bias_initial_rad_s;
    sum += e;
    sum_sq += e.cwiseProduct(e);
    lag1 += e.x() * prev;
    prev = e.x();
  }
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(sum[j] / n, 0.0, 4.0 * 0.01 / std::sqrt(n));   // 4σ of the mean
    EXPECT_NEAR(std::sqrt(sum_sq[j] / n), 0.01, 0.01 * 0.03);  // σ within 3 %
  }
  // White: the lag-1 correlation is within 4/√n of zero.
  EXPECT_NEAR(lag1 / sum_sq.x(), 0.0, 4.0 / std::sqrt(n));
}

TEST(AeroSensors, BiasWalkVarianceGrowsAsSigmaSquaredTimesTime) {
  // Var(b(T) − b0) = σ_b² T for a random walk; 400 seeds, T = 4 s; noise off.
  AeroSensorConfig c;
  c.gyro_bias_walk_rad_s_sqrt_s = 2e-4;
  double sum_sq = 0.0;
  const int runs = 400, steps = 2001;
  for (int seed = 1; seed <= runs; ++seed) {
    c.seed = seed;
    AeroSensors s(c);
    for (int k = 0; k < steps; ++k) s.measure(k, 2000000LL * k, StateVector::Zero(), {});
    sum_sq += s.gyro_bias_rad_s().squaredNorm() / 3.0;
  }
  const double expected = 2e-4 * 2e-4 * 4.0;
  // 1200 samples of a χ²₁-scaled variable: relative std √(2/1200) = 4 %; allow 4σ.
  EXPECT_NEAR(sum_sq / runs / expected, 1.0, 0.17);
}

TEST(AeroSensors, IdealConfigEqualsIdealSensorsBitForBit) {
  auto ideal_model = make_sensor_model("ideal", kConfigDir);
  IdealSensors ideal;
  for (int k = 0; k < 1000; ++k) {
    const StateVector x(0.5 * std::sin(0.01 * k), 0.02 * k, 0.3, -0.7 + 0.001 * k);
    const SensorReading a = ideal_model->measure(k, 2000000LL * k, x, InputVector(3, 4));
    const SensorReading b = ideal.measure(k, 2000000LL * k, x, InputVector(3, 4));
    EXPECT_EQ(a.pitch_rad, b.pitch_rad);
    EXPECT_EQ(a.yaw_rad, b.yaw_rad);
    EXPECT_EQ(a.gyro_rad_s, b.gyro_rad_s);
    EXPECT_EQ(a.has_gyro, b.has_gyro);
  }
}

TEST(SensorLoader, AeroFileHasTheRigsResolutionAndBadFilesNameTheField) {
  const auto aero = config::load_sensors(kConfigDir + "/sensors/aero.pbtxt");
  EXPECT_EQ(aero.config.pitch_counts_per_rev, 2048u);
  EXPECT_EQ(aero.config.yaw_counts_per_rev, 4096u);
  EXPECT_GT(aero.config.gyro_noise_rad_s, 0.0);
  EXPECT_GT(aero.config.gyro_bias_walk_rad_s_sqrt_s, 0.0);
  EXPECT_FALSE(
      config::load_sensors(kConfigDir + "/sensors/aero_no_gyro.pbtxt").config.gyro_present);

  const std::string path = ::testing::TempDir() + "/bad_sensors.pbtxt";
  std::ofstream(path) << "name: \"bad\"\npitch_counts_per_rev: 2048\ngyro_noise_rad_s: -0.1\n";
  try {
    config::load_sensors(path);
    FAIL() << "a negative noise level must be rejected";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("gyro_noise_rad_s"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "name: \"bad\"\ngyro_bias_initial_rad_s: [0.1, 0.2]\n";
  EXPECT_THROW(config::load_sensors(path), config::ConfigError);
  EXPECT_THROW(make_sensor_model("no_such_sensors", kConfigDir), config::ConfigError);
}

TEST(AeroSensors, MeasureDoesNotAllocate) {
  auto s = make_sensor_model("aero", kConfigDir);
  const std::size_t before = g_allocations;
  for (int k = 0; k < 1000; ++k) {
    s->measure(k, 2000000LL * k, StateVector(0.1, 0.2, 0.3, 0.4), InputVector(1, 2));
  }
  EXPECT_EQ(g_allocations, before);
}

}  // namespace
}  // namespace aero
