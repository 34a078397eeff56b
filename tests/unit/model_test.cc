// Plant models against hand-computed expectations (issue 2, item 3).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>

#include "aero/config/plant_loader.h"
#include "aero/config/text_proto.h"
#include "aero/model/integrator.h"
#include "aero/model/nonlinear_model.h"

namespace aero {
namespace {

const std::string kPlantDir = std::string(AERO_CONFIG_DIR) + "/plant/";

NonlinearModel thesis_model() {
  return NonlinearModel(*config::load_plant(kPlantDir + "nonlinear.pbtxt").nonlinear);
}

StateVector settle(const PlantModel& model, StateVector x, const InputVector& u, double t_s) {
  auto shared = std::shared_ptr<const PlantModel>(&model, [](const PlantModel*) {});
  PlantSimulator sim(shared, 2);
  for (int i = 0; i < static_cast<int>(t_s / 0.002); ++i) x = sim.advance(x, u, 0.002);
  return x;
}

TEST(NonlinearModel, DeadZoneGivesNoThrustAt2Volts) {
  const NonlinearModel m = thesis_model();
  EXPECT_EQ(m.thrust_n(2.0), 0.0);
  EXPECT_EQ(m.thrust_n(-2.0), 0.0);
  // Root of 0.0002661 V² + 0.004214 V − 0.01192 = 0, by hand: 2.4498 V.
  EXPECT_NEAR(m.dead_zone_v(), 2.4498, 1e-3);
  // Above it the quadratic of Eq. 140, mirrored below zero.
  EXPECT_NEAR(m.thrust_n(10.0), 0.0002661 * 100 + 0.04214 - 0.01192, 1e-12);
  EXPECT_DOUBLE_EQ(m.thrust_n(-10.0), -m.thrust_n(10.0));
}

TEST(NonlinearModel, EqualVoltagesSettleAtTheStaticPitchBalance) {
  // 10 V on both motors: 2 F(10) D = m_m g sin θ  →  F(10) = 0.05683 N,
  // sin θ = 2·0.05683·0.158 / (0.0031·9.81) = 0.59046  →  θ = 36.19°.
  // Without pitch friction the body settles exactly there.
  NonlinearParams frictionless = thesis_model().params();
  frictionless.coulomb_pitch_n_m = 0.0;
  const NonlinearModel ideal(frictionless);
  const StateVector xi = settle(ideal, StateVector::Zero(), InputVector(10.0, 10.0), 400.0);
  EXPECT_NEAR(rad_to_deg(xi[kPitch]), 36.19, 0.01);
  EXPECT_NEAR(hover_voltage_v(ideal, xi[kPitch]), 10.0, 1e-3);
  // With the thesis' Coulomb friction it sticks within the band where gravity's change is
  // below M_rp: ±M_rp / (m_m g cos θ) = ±0.87°.
  const NonlinearModel m = thesis_model();
  const StateVector x = settle(m, StateVector::Zero(), InputVector(10.0, 10.0), 60.0);
  EXPECT_NEAR(rad_to_deg(x[kPitch]), 36.19, 0.87);
  EXPECT_EQ(x[kPitchRate], 0.0);
  // The cross-torques cancel the thrusts on the yaw axis: no yaw motion.
  EXPECT_NEAR(x[kYawRate], 0.0, 1e-9);
}

TEST(NonlinearModel, EnergyDecaysWithNoInput) {
  const NonlinearModel m = thesis_model();
  const NonlinearParams& p = m.params();
  const auto energy = [&](const StateVector& x) {
    return 0.5 * p.j_p_kg_m2 * x[kPitchRate] * x[kPitchRate] +
           0.5 * m.yaw_inertia_kg_m2(x[kPitch]) * x[kYawRate] * x[kYawRate] +
           p.mass_moment_kg_m * p.gravity_m_s2 * (1.0 - std::cos(x[kPitch]));
  };
  // The model does not conserve yaw momentum when J_y(θp) changes (sec. 5.1.1 leaves that
  // out), so check each axis on its own: a released pendulum and a spinning yaw.
  for (const StateVector& x0 :
       {StateVector(deg_to_rad(40.0), 0.0, 0.0, 0.0), StateVector(0.0, 0.0, 0.0, 2.0)}) {
    StateVector x = x0;
    double last = energy(x);
    for (int i = 0; i < 20; ++i) {
      x = settle(m, x, InputVector::Zero(), 1.0);
      const double e = energy(x);
      EXPECT_LE(e, last + 1e-12) << "second " << i;
      last = e;
    }
    EXPECT_LT(last, 0.05 * energy(x0));
  }
}

TEST(NonlinearModel, StaysOnHardStop) {
  const NonlinearModel m = thesis_model();
  const double limit = m.params().pitch_limit_rad;
  StateVector x = StateVector::Zero();
  auto shared = std::shared_ptr<const PlantModel>(&m, [](const PlantModel*) {});
  PlantSimulator sim(shared, 2);
  for (int i = 0; i < 2500; ++i) {
    x = sim.advance(x, InputVector(24.0, 24.0), 0.002);
    ASSERT_LE(x[kPitch], limit + 1e-12);
  }
  EXPECT_DOUBLE_EQ(x[kPitch], limit);
  EXPECT_EQ(x[kPitchRate], 0.0);
  // Negative side too.
  x = StateVector::Zero();
  for (int i = 0; i < 2500; ++i) x = sim.advance(x, InputVector(-24.0, -24.0), 0.002);
  EXPECT_DOUBLE_EQ(x[kPitch], -limit);
}

TEST(NonlinearModel, StictionHoldsTheYawBelowCoulombFriction) {
  // 6 V on the yaw motor alone: F(6)·D·cos0 = (0.00958+0.02528−0.01192)·0.158 = 0.00362 N m
  // below the yaw Coulomb friction 0.00538 N m: the yaw stays still.
  const NonlinearModel m = thesis_model();
  const StateVector x = settle(m, StateVector::Zero(), InputVector(0.0, 6.0), 2.0);
  EXPECT_EQ(x[kYawRate], 0.0);
  EXPECT_EQ(x[kYaw], 0.0);
  // 12 V overcomes it.
  const StateVector y = settle(m, StateVector::Zero(), InputVector(0.0, 12.0), 0.5);
  EXPECT_GT(y[kYawRate], 0.1);
}

TEST(NonlinearModel, YawTurnsSlowerPitchedByTheInertiaLaw) {
  // θ̈y = (F(V1) D cos θp − M_ry) / (J_y0 cos θp) at rest: the thrust moment and J_y both
  // scale with cos θp, the friction does not. Hand computation for V1 = 16 V:
  const NonlinearModel m = thesis_model();
  const NonlinearParams& p = m.params();
  const double f = m.thrust_n(16.0);
  const auto expected = [&](double pitch) {
    return (f * p.arm_m * std::cos(pitch) - p.coulomb_yaw_n_m) / (p.j_y0_kg_m2 * std::cos(pitch));
  };
  const StateVector level(0.0, 0.0, 0.0, 0.0);
  const StateVector pitched(deg_to_rad(40.0), 0.0, 0.0, 0.0);
  const double acc0 = m.derivative(level, InputVector(0.0, 16.0))[kYawRate];
  const double acc40 = m.derivative(pitched, InputVector(0.0, 16.0))[kYawRate];
  EXPECT_NEAR(acc0, expected(0.0), 1e-12);
  EXPECT_NEAR(acc40, expected(deg_to_rad(40.0)), 1e-12);
  EXPECT_LT(acc40, acc0);
  // J_y(40°) = 0.02255 cos 40° = 0.017274 kg m².
  EXPECT_NEAR(m.yaw_inertia_kg_m2(deg_to_rad(40.0)), 0.017274, 1e-6);
}

TEST(NonlinearModel, RejectsNonPhysicalParameters) {
  NonlinearParams p;
  p.j_p_kg_m2 = -1.0;
  EXPECT_THROW(NonlinearModel{p}, std::invalid_argument);
}

TEST(LinearModel, PitchOscillatesAtSqrt145) {
  const auto plant = config::load_plant(kPlantDir + "linear.pbtxt");
  const Eigen::Matrix2d pitch_block =
      plant.a->block<2, 2>(0, 0).cwiseProduct(Eigen::Matrix2d::Zero()) +
      (Eigen::Matrix2d() << 0, 1, (*plant.a)(2, 0), (*plant.a)(2, 2)).finished();
  const Eigen::Vector2cd poles = pitch_block.eigenvalues();
  // Natural frequency |λ| = sqrt(1.45) rad/s.
  EXPECT_NEAR(std::abs(poles[0]), std::sqrt(1.45), 1e-12);
  // And the simulated free oscillation has the damped period 2π/sqrt(1.45 − 0.09²).
  StateVector x(0.2, 0.0, 0.0, 0.0);
  PlantSimulator sim(plant.model, 2);
  std::vector<double> crossings;
  double prev = x[kPitch];
  for (int i = 1; i < 20000; ++i) {
    x = sim.advance(x, InputVector::Zero(), 0.002);
    if (prev > 0 && x[kPitch] <= 0) crossings.push_back(i * 0.002);
    prev = x[kPitch];
  }
  ASSERT_GE(crossings.size(), 3u);
  const double period = (crossings.back() - crossings.front()) / (crossings.size() - 1);
  EXPECT_NEAR(period, 2 * kPi / std::sqrt(1.45 - 0.09 * 0.09), 0.004);
}

TEST(LinearModel, AllThreeThesisModelsLoad) {
  for (const char* name : {"linear", "linearized", "quanser", "linear_damaged"}) {
    const auto plant = config::load_plant(kPlantDir + name + ".pbtxt");
    ASSERT_TRUE(plant.a.has_value()) << name;
    // Pitch is a stable pendulum in every one of them.
    EXPECT_LT((*plant.a)(2, 0), 0.0) << name;
  }
  const auto lin = config::load_plant(kPlantDir + "linearized.pbtxt");
  EXPECT_NEAR((*lin.a)(2, 0), -0.0031 * 9.81 * 0.89 / 0.0215, 1e-3);  // Eq. 151
  EXPECT_NEAR((*lin.a)(3, 3), -0.002028 / 0.0235, 1e-4);              // −M_Dy/J_y
}

TEST(PlantConfig, BadFileNamesFileLineAndField) {
  const std::string path = testing::TempDir() + "/bad_plant.pbtxt";
  {
    std::ofstream f(path);
    f << "name: \"x\"\nnonlinear {\n  j_p_kg_m2 { value: -0.1 }\n}\n";
  }
  try {
    config::load_plant(path);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path + ":"), std::string::npos) << what;
    EXPECT_NE(what.find("j_y0_kg_m2"), std::string::npos) << what;  // first missing field
  }
  {
    std::ofstream f(path);
    f << "name: \"x\"\nlinear {\n  a { rows: 4 cols: 4 data: [1] }\n  b { rows: 4 cols: 2 }\n}\n";
  }
  try {
    config::load_plant(path);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3: field 'linear.a'"), std::string::npos)
        << e.what();
  }
  {
    std::ofstream f(path);
    f << "name: \"x\"\nnonlinar { }\n";
  }
  try {
    config::load_plant(path);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":2:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nonlinar"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aero
