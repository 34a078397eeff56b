// MRAC (thesis sec. 5.4, 6.5.4): the three adaptation laws of Table 3 make the yaw rate
// follow the reference model on the design model, whose yaw axis is exactly the first-order
// plant of Eq. 122 (ω̇ = −0.2 ω + 0.05 (V1 − V0)).
#include "aero/control/mrac.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "aero/config/plant_loader.h"
#include "aero/model/plant_simulator.h"

namespace aero {
namespace {

MracConfig yaw_test_config(MracLaw law, double gamma) {
  MracConfig c;
  c.law = law;
  c.pitch = {4.0, 1.5, 0.0, 8.0, 0.18, 0.1, 80.0, 78.2, 0.0, 1.0};
  // Start far from model following (θ1* = 8/0.095 = 84.2, θ2* = 7.8/0.095 = 82.1).
  c.yaw = {2.5, 0.5, 0.0, 8.0, 0.2, 0.095, 40.0, 20.0, gamma, 0.01};
  return c;
}

struct YawRun {
  double first_rms = 0, last_rms = 0;
  double theta1 = 0, theta2 = 0, min_theta = 1e9;
};

// A ±15° yaw square wave, 10 s period, for 8 periods; RMS of ω − ωm per period.
YawRun run_yaw_square_wave(MracController& mrac) {
  const auto plant = config::load_plant(std::string(AERO_CONFIG_DIR) + "/plant/linear.pbtxt");
  const PlantSimulator sim(plant.model, 0.002, 2);
  StateVector x = StateVector::Zero();
  ControlInput in;
  in.period_s = 0.002;
  YawRun run;
  const int per_period = 5000;
  for (int p = 0; p < 8; ++p) {
    double sum = 0.0;
    for (int i = 0; i < per_period; ++i) {
      in.k = static_cast<std::uint64_t>(p * per_period + i);
      in.x = x;
      in.reference = {0.0, deg_to_rad(i < per_period / 2 ? 15.0 : -15.0)};
      const ControlOutput out = mrac.step(in);
      const double e = x[kYawRate] - mrac.state().yaw.model_rate;
      sum += e * e;
      run.min_theta = std::min({run.min_theta, mrac.state().yaw.theta1, mrac.state().yaw.theta2});
      x = sim.advance_body(x, out.u);
      in.applied = out.u;
    }
    const double rms = std::sqrt(sum / per_period);
    if (p == 0) run.first_rms = rms;
    run.last_rms = rms;
  }
  run.theta1 = mrac.state().yaw.theta1;
  run.theta2 = mrac.state().yaw.theta2;
  return run;
}

TEST(Mrac, EveryLawReducesTheModelFollowingError) {
  // Without adaptation the error stays at its initial level: the reference for the laws.
  MracController fixed(yaw_test_config(MracLaw::kLyapunov, 0.0));
  const YawRun r0 = run_yaw_square_wave(fixed);
  EXPECT_EQ(r0.theta1, 40.0);
  EXPECT_GT(r0.last_rms, 0.05);
  for (MracLaw law : {MracLaw::kMit, MracLaw::kNormalizedMit, MracLaw::kLyapunov}) {
    MracController mrac(yaw_test_config(law, 20.0));
    const YawRun r = run_yaw_square_wave(mrac);
    std::printf("law %d: rms(ω − ωm) %.4f -> %.4f rad/s (no adaptation %.4f), θ = %.1f, %.1f\n",
                static_cast<int>(law), r.first_rms, r.last_rms, r0.last_rms, r.theta1, r.theta2);
    EXPECT_LT(r.last_rms, 0.6 * r.first_rms) << "law " << static_cast<int>(law);
    EXPECT_LT(r.last_rms, 0.6 * r0.last_rms) << "law " << static_cast<int>(law);
    // θ2 moved towards model following (θ2* = 82.1 from 20); θ1 need not (Åström's remark,
    // sec. 3.2: the relation between the parameters matters, not their values).
    EXPECT_GT(r.theta2, 30.0) << "law " << static_cast<int>(law);
    EXPECT_GE(r.min_theta, 0.0);
  }
}

TEST(Mrac, AdaptationFreezesWhileSaturatedAndParametersStayAboveZero) {
  MracConfig c = yaw_test_config(MracLaw::kLyapunov, 1e4);
  c.yaw.rate_limit_rad_s = 5.0;
  c.yaw.theta1_initial = 300.0;  // saturates on any step
  MracController mrac(c);
  ControlInput in;
  in.reference = {0.0, deg_to_rad(90)};
  const ControlOutput out = mrac.step(in);
  EXPECT_EQ(out.status, ControlStatus::kSaturated);
  EXPECT_EQ(mrac.state().yaw.theta1, 300.0);
  EXPECT_EQ(mrac.state().yaw.theta2, c.yaw.theta2_initial);
  // Unsaturated with a huge gain: θ would cross zero, the floor holds it.
  MracConfig d = yaw_test_config(MracLaw::kLyapunov, 1e6);
  MracController m2(d);
  in.reference = {0.0, 0.0};
  in.x[kYawRate] = 0.05;  // the plant moves, the model does not: e > 0, θ1 pushed down
  for (int k = 0; k < 50; ++k) {
    in.k = k;
    in.applied = m2.step(in).u;
    EXPECT_GE(m2.state().yaw.theta1, 0.0);
    EXPECT_GE(m2.state().yaw.theta2, 0.0);
  }
}

TEST(Mrac, ImpossibleTuningsNameTheParameter) {
  MracConfig c = yaw_test_config(MracLaw::kNormalizedMit, 1.0);
  c.yaw.alpha = 0.0;
  try {
    MracController m(c);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("mrac: yaw.alpha", 0), 0u) << e.what();
  }
  c = yaw_test_config(MracLaw::kLyapunov, 1.0);
  c.pitch.model_gain = -0.1;
  EXPECT_THROW(MracController{c}, std::invalid_argument);
}

}  // namespace
}  // namespace aero
