// The HIL backend against the emulated AERO (libaero_hil_emulator.so), loaded through
// dlopen exactly as the Quanser SDK's libhil.so would be.
#include "hil_backend.h"

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <thread>

#include "aero/config/plant_loader.h"
#include "aero/config/sensor_loader.h"
#include "emulator_api.h"
#include "hil_test_support.h"

namespace aero::hil {
namespace {

using test::Emulator;
using test::HilTest;

constexpr double kPeriod = 0.002;

TEST_F(HilTest, OpensWithMotorsOffThenZeroesEncodersAndArmsAtZeroVolts) {
  const double x0[4] = {0.0, 1.0, 0.0, 0.0};  // yaw 1 rad away from the emulator's zero
  emu().set_state(x0);
  HilBackend b(settings(), kPeriod);
  AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_EQ(s.open, 1);
  EXPECT_EQ(s.enable[0] + s.enable[1], 0);
  EXPECT_EQ(s.analog_out_v[0], 0.0);
  EXPECT_EQ(s.analog_out_v[1], 0.0);
  test::expect_led(s, test::kAmber);
  EXPECT_EQ(b.mode(), HilBackend::Mode::kConfigured);

  b.start();
  s = emu().snapshot();
  EXPECT_EQ(s.encoder_sets, 1);
  EXPECT_EQ(s.enable[0], 1);
  EXPECT_EQ(s.enable[1], 1);
  EXPECT_EQ(s.max_abs_analog_out_v, 0.0);
  EXPECT_EQ(s.task_created, 1);
  EXPECT_EQ(s.task_running, 0);  // the board's clock starts with the first command
  EXPECT_EQ(b.mode(), HilBackend::Mode::kArmed);
  const SensorReading r = b.read(0, 0);
  // Zero is the start position (sec. 4): yaw reads 0 although the rig sits at 1 rad.
  EXPECT_NEAR(s.x[kYaw], 1.0, 1e-12);
  EXPECT_NEAR(r.yaw_rad, 0.0, 2 * kPi / 4096);
  EXPECT_NEAR(r.pitch_rad, 0.0, 2 * kPi / 2048);
  EXPECT_EQ(r.applied, InputVector::Zero());
}

TEST_F(HilTest, ReadTaskRunsOnTheBoardClockAt500Hz) {
  setenv("AERO_HIL_EMU_REALTIME", "1", 1);
  HilBackend b(settings(), kPeriod);
  b.start();
  b.read(0, 0);
  b.write(InputVector::Zero());
  const auto t0 = std::chrono::steady_clock::now();
  constexpr int kSamples = 100;
  for (int k = 1; k <= kSamples; ++k) {
    b.read(k, k * 2'000'000);
    b.write(InputVector::Zero());
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_TRUE(b.uses_read_task());
  EXPECT_EQ(s.task_running, 1);
  EXPECT_DOUBLE_EQ(s.task_frequency_hz, 500.0);
  EXPECT_EQ(s.task_clock, kHardwareClock0);
  EXPECT_EQ(s.task_buffer_samples, 50u);
  EXPECT_EQ(s.task_samples, static_cast<std::uint64_t>(kSamples));
  // Paced by the board: 100 samples at 2 ms take 0.2 s (a loaded machine adds, never removes).
  EXPECT_GE(elapsed_s, 0.199);
  EXPECT_LT(elapsed_s, 0.35);
}

TEST_F(HilTest, FallsBackToPolledReadsPacedByTheProcess) {
  setenv("AERO_HIL_EMU_NO_TASK", "1", 1);
  HilBackend b(settings(), kPeriod);
  b.start();
  EXPECT_FALSE(b.uses_read_task());
  b.read(0, 0);
  b.write(InputVector::Zero());
  const auto polled_before = emu().snapshot().polled_reads;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 1; k <= 25; ++k) {
    b.read(k, 0);
    b.write(InputVector::Zero());
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_EQ(s.task_created, 0);
  EXPECT_EQ(s.task_samples, 0u);
  EXPECT_EQ(s.polled_reads - polled_before, 25u);
  EXPECT_GE(elapsed_s, 25 * kPeriod - 1e-3);
}

TEST_F(HilTest, CommandsReachTheMotorsAndTheEncodersFollowTheModel) {
  HilBackend b(settings(), kPeriod);
  b.start();
  b.read(0, 0);
  double last_pitch = 0.0;
  for (int k = 1; k <= 400; ++k) {
    b.write(InputVector(9.0, 9.0));
    const SensorReading r = b.read(k, 0);
    const AeroHilEmuSnapshot s = emu().snapshot();
    // The reading is the truth rounded to a count (relative to the zero at start).
    ASSERT_NEAR(r.pitch_rad, s.x[kPitch], 0.5 * 2 * kPi / 2048 + 1e-12) << "k=" << k;
    ASSERT_NEAR(r.yaw_rad, s.x[kYaw], 0.5 * 2 * kPi / 4096 + 1e-12) << "k=" << k;
    EXPECT_EQ(r.applied, InputVector(9.0, 9.0));
    last_pitch = r.pitch_rad;
  }
  const AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_EQ(s.analog_out_v[0], 9.0);
  EXPECT_EQ(s.analog_out_v[1], 9.0);
  test::expect_led(s, test::kGreen);
  // 9 V on both motors lifts the nose (thrust and cross-torque both pitch up, sec. 4).
  EXPECT_GT(last_pitch, deg_to_rad(5.0));
  // Motor currents come through their channels (the emulator's V / 8 Ω).
  EXPECT_NEAR(b.motor_currents_a()[0], 9.0 / 8.0, 1e-12);
}

TEST_F(HilTest, GyroCalibrationRemovesTheBiasAtRest) {
  HilBackend b(settings(), kPeriod);
  b.start();
  const AeroHilEmuSnapshot s = emu().snapshot();
  const Eigen::Vector3d truth(s.gyro_bias_rad_s[0], s.gyro_bias_rad_s[1], s.gyro_bias_rad_s[2]);
  // The mean of 50 samples of σ = 0.01 rad/s noise: σ/√50 = 1.4e-3 per axis; 5σ.
  const double n = 0.1 / kPeriod;
  const double tol = 5 * sensors().gyro_noise_rad_s / std::sqrt(n);
  EXPECT_LT((b.gyro_bias_rad_s() - truth).cwiseAbs().maxCoeff(), tol);
  ASSERT_GT(truth.cwiseAbs().maxCoeff(), 3 * tol) << "the emulated bias must be measurable";
  // At rest the calibrated rates average to zero.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int k = 0; k < 200; ++k) sum += b.read(k, 0).gyro_rad_s;
  EXPECT_LT((sum / 200.0).cwiseAbs().maxCoeff(),
            tol + 4 * sensors().gyro_noise_rad_s / std::sqrt(200.0));
}

TEST_F(HilTest, YawRateIsRecoveredFromGyroXAndZThroughThePitch) {
  HilBackend b(settings(), kPeriod);
  b.start();
  const double x[4] = {0.4, 0.0, 0.0, 1.5};
  emu().set_state(x);
  double sum_err = 0.0, sum_naive_err = 0.0;
  constexpr int kSamples = 50;
  for (int k = 0; k < kSamples; ++k) {
    const SensorReading r = b.read(k, 0);
    const AeroHilEmuSnapshot s = emu().snapshot();
    const double yaw_rate = yaw_rate_from_gyro_rad_s(r.gyro_rad_s, r.pitch_rad);
    // Per sample: gyro noise 0.01 rad/s (5σ), calibration error, pitch quantisation.
    EXPECT_NEAR(yaw_rate, s.x[kYawRate], 0.06) << "k=" << k;
    EXPECT_NEAR(r.gyro_rad_s.y(), s.x[kPitchRate], 0.06) << "k=" << k;
    sum_err += yaw_rate - s.x[kYawRate];
    sum_naive_err += r.gyro_rad_s.z() - s.x[kYawRate];
  }
  EXPECT_LT(std::fabs(sum_err / kSamples), 0.01);
  // Gyro z alone is off by θ̇y (1 − cos θp) ≈ 0.11 rad/s here: the pitch term matters.
  EXPECT_GT(std::fabs(sum_naive_err / kSamples), 0.08);
}

TEST_F(HilTest, VoltagesAreClampedToTheConfiguredLimit) {
  HilSettings st = settings();
  st.voltage_limit_v = 10.0;
  HilBackend b(st, kPeriod);
  b.start();
  b.read(0, 0);
  b.write(InputVector(30.0, -100.0));
  AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_EQ(s.analog_out_v[0], 10.0);
  EXPECT_EQ(s.analog_out_v[1], -10.0);
  EXPECT_EQ(b.read(1, 0).applied, InputVector(10.0, -10.0));
  EXPECT_LE(s.max_abs_analog_out_v, 10.0);
}

TEST_F(HilTest, NonFiniteCommandGivesZeroVoltsAndAmber) {
  HilBackend b(settings(), kPeriod);
  b.start();
  b.read(0, 0);
  b.write(InputVector(4.0, 4.0));
  b.read(1, 0);
  b.write(InputVector(std::nan(""), 4.0));
  AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_EQ(s.analog_out_v[0], 0.0);
  EXPECT_EQ(s.analog_out_v[1], 0.0);
  test::expect_led(s, test::kAmber);
  EXPECT_EQ(b.rejected_writes(), 1u);
  b.read(2, 0);
  b.write(InputVector(3.0, 3.0));
  s = emu().snapshot();
  EXPECT_EQ(s.analog_out_v[0], 3.0);
  test::expect_led(s, test::kGreen);
}

TEST_F(HilTest, SoftLimitCutsThePushTowardsTheStops) {
  HilBackend b(settings(), kPeriod);
  b.start();
  b.read(0, 0);
  b.write(InputVector::Zero());
  auto at = [&](double pitch_deg, const InputVector& u) {
    const double x[4] = {deg_to_rad(pitch_deg), 0.0, 0.0, 0.0};
    emu().set_state(x);
    b.read(1, 0);
    b.write(u);
    const AeroHilEmuSnapshot s = emu().snapshot();
    return InputVector(s.analog_out_v[0], s.analog_out_v[1]);
  };
  EXPECT_EQ(at(55.0, InputVector(6.0, 6.0)), InputVector::Zero());
  EXPECT_EQ(at(55.0, InputVector(-4.0, -4.0)), InputVector(-4.0, -4.0));
  EXPECT_EQ(at(-55.0, InputVector(-6.0, -6.0)), InputVector::Zero());
  EXPECT_EQ(at(-55.0, InputVector(4.0, 4.0)), InputVector(4.0, 4.0));
  EXPECT_EQ(at(20.0, InputVector(6.0, 6.0)), InputVector(6.0, 6.0));
  EXPECT_EQ(b.soft_limited_writes(), 2u);
}

TEST_F(HilTest, WatchdogZeroesTheMotorsAfterNPeriodsWithoutACommand) {
  // 10 ms periods keep the wall-clock watchdog (250 ms) out of this counted one.
  HilBackend b(settings(), 0.01);
  b.start();
  b.read(0, 0);
  b.write(InputVector(5.0, 5.0));
  for (int i = 0; i < 25; ++i) b.read(1 + i, 0);
  EXPECT_EQ(emu().snapshot().analog_out_v[0], 5.0) << "25 periods are within the limit";
  b.read(26, 0);
  AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_EQ(s.analog_out_v[0], 0.0);
  EXPECT_EQ(s.analog_out_v[1], 0.0);
  EXPECT_EQ(s.enable[0], 1);
  test::expect_led(s, test::kAmber);
  EXPECT_EQ(b.watchdog_trips(), 1u);
  b.write(InputVector(5.0, 5.0));  // a valid command resumes
  EXPECT_EQ(emu().snapshot().analog_out_v[0], 5.0);
}

TEST_F(HilTest, WatchdogThreadZeroesTheMotorsWhenTheLoopStalls) {
  setenv("AERO_HIL_EMU_REALTIME", "1", 1);
  HilBackend b(settings(), kPeriod);
  b.start();
  b.read(0, 0);
  b.write(InputVector(5.0, -5.0));
  // The loop stops (a dead controller in lockstep, a hung process): no read, no write.
  const auto t0 = std::chrono::steady_clock::now();
  double zero_after_s = -1.0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(500)) {
    const AeroHilEmuSnapshot s = emu().snapshot();
    if (s.analog_out_v[0] == 0.0 && s.analog_out_v[1] == 0.0) {
      zero_after_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      break;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  // 25 periods = 50 ms, checked every 10 ms.
  EXPECT_GE(zero_after_s, 0.048);
  EXPECT_LT(zero_after_s, 0.2);
  EXPECT_EQ(b.watchdog_trips(), 1u);
}

// Real time: the plant holds the last applied command while nobody answers; the backend counts
// the held periods itself, and past its hold limit the motors are at 0 V until a fresh command.
// 0.1 s periods keep the watchdog thread's wall time (the 0.4 s limit) out of this counted one.
TEST_F(HilTest, AHoldNeverOutlastsTheHoldLimit) {
  HilBackend b(settings(), 0.1);
  b.set_hold_limit(0.4);  // 4 periods
  b.start();
  b.read(0, 0);
  b.write(InputVector(5.0, -5.0));
  for (int i = 0; i < 4; ++i) {
    b.read(1 + i, 0);
    b.hold(InputVector(5.0, -5.0));
    EXPECT_EQ(emu().snapshot().analog_out_v[0], 5.0) << "held period " << i + 1;
  }
  b.read(5, 0);
  b.hold(InputVector(5.0, -5.0));
  AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_EQ(s.analog_out_v[0], 0.0);
  EXPECT_EQ(s.analog_out_v[1], 0.0);
  test::expect_led(s, test::kAmber);
  EXPECT_EQ(b.hold_limit_trips(), 1u);
  b.read(6, 0);
  b.hold(InputVector(5.0, -5.0));
  EXPECT_EQ(emu().snapshot().analog_out_v[0], 0.0) << "still past the limit";
  b.read(7, 0);
  b.write(InputVector(4.0, -4.0));  // a fresh command resumes, and the count starts again
  EXPECT_EQ(emu().snapshot().analog_out_v[0], 4.0);
  b.read(8, 0);
  b.hold(InputVector(4.0, -4.0));
  EXPECT_EQ(emu().snapshot().analog_out_v[0], 4.0);
  EXPECT_EQ(b.hold_limit_trips(), 1u);
  EXPECT_EQ(b.watchdog_trips(), 0u);
}

TEST_F(HilTest, WithAHoldLimitOfZeroAHeldCommandIsZeroVolts) {
  HilBackend b(settings(), 0.1);
  b.set_hold_limit(0.0);
  b.start();
  b.read(0, 0);
  b.write(InputVector(5.0, 5.0));
  b.read(1, 0);
  b.hold(InputVector(5.0, 5.0));
  EXPECT_EQ(emu().snapshot().analog_out_v[0], 0.0);
  EXPECT_THROW(b.set_hold_limit(0.02), std::logic_error) << "set before start only";
}

// A plant that stalls leaves the last command on the board's outputs: a hold too. The watchdog
// thread zeroes it once the last fresh command is older than the hold limit, long before its own
// watchdog_periods (here 500 ms).
TEST_F(HilTest, AStallPastTheHoldLimitZeroesTheMotors) {
  setenv("AERO_HIL_EMU_REALTIME", "1", 1);
  HilSettings cfg = settings();
  cfg.watchdog_periods = 250;
  HilBackend b(cfg, kPeriod);
  b.set_hold_limit(0.02);
  b.start();
  b.read(0, 0);
  b.write(InputVector(5.0, -5.0));
  const auto t0 = std::chrono::steady_clock::now();
  double zero_after_s = -1.0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(600)) {
    const AeroHilEmuSnapshot s = emu().snapshot();
    if (s.analog_out_v[0] == 0.0 && s.analog_out_v[1] == 0.0) {
      zero_after_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      break;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  EXPECT_GE(zero_after_s, 0.0195) << "not before the hold limit";
  EXPECT_LT(zero_after_s, 0.3)
      << "the hold limit (20 ms, checked every 4 ms), not the 500 ms watchdog";
  EXPECT_EQ(b.watchdog_trips(), 1u);
}

TEST_F(HilTest, AutoReturnFollowsTheConfig) {
  HilSettings cfg = settings();
  EXPECT_FALSE(HilBackend(cfg, kPeriod).auto_return().enabled);
  cfg.auto_return = true;
  cfg.auto_return_max_pitch_rad = 0.1;
  cfg.auto_return_max_rate_rad_s = 0.2;
  const loop::AutoReturn r = HilBackend(cfg, kPeriod).auto_return();
  EXPECT_TRUE(r.allows(0.05, 0.1, -0.1));
  EXPECT_FALSE(r.allows(0.15, 0.0, 0.0));
  EXPECT_FALSE(r.allows(0.0, 0.0, 0.3));
}

TEST_F(HilTest, SafeDisablesTheMotorsAndStaysSafe) {
  HilBackend b(settings(), kPeriod);
  b.start();
  b.read(0, 0);
  b.write(InputVector(5.0, 5.0));
  b.safe();
  AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_EQ(s.enable[0] + s.enable[1], 0);
  EXPECT_EQ(s.analog_out_v[0], 0.0);
  EXPECT_EQ(s.analog_out_v[1], 0.0);
  EXPECT_EQ(s.task_running, 0);
  test::expect_led(s, test::kAmber);
  b.safe();                        // idempotent
  b.write(InputVector(5.0, 5.0));  // off stays off
  s = emu().snapshot();
  EXPECT_EQ(s.enable[0] + s.enable[1], 0);
  EXPECT_EQ(s.analog_out_v[0], 0.0);
  EXPECT_EQ(b.mode(), HilBackend::Mode::kSafe);
}

TEST_F(HilTest, DestructionDisablesTheMotorsAndClosesTheBoard) {
  {
    HilBackend b(settings(), kPeriod);
    b.start();
    b.read(0, 0);
    b.write(InputVector(5.0, 5.0));
    EXPECT_EQ(emu().snapshot().enable[0], 1);
  }
  const AeroHilEmuSnapshot s = emu().snapshot();
  EXPECT_EQ(s.open, 0);
  EXPECT_EQ(s.closes, s.opens);
  EXPECT_EQ(s.powered_at_close, 0);
  EXPECT_EQ(s.enable[0] + s.enable[1], 0);
  EXPECT_EQ(s.analog_out_v[0], 0.0);
  EXPECT_EQ(s.task_deleted, 1);
}

}  // namespace
}  // namespace aero::hil
