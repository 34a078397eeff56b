// The one plant model against hand-computed expectations, its parts one by one, and its loader.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fstream>

#include "aero/config/plant_loader.h"
#include "aero/config/text_proto.h"
#include "aero/model/linearise.h"
#include "aero/model/parts.h"
#include "aero/model/plant_simulator.h"

namespace aero {
namespace {

const std::string kPlantDir = std::string(AERO_CONFIG_DIR) + "/plant/";

PlantParams thesis_params() { return config::load_plant(kPlantDir + "nonlinear.pbtxt").params; }

std::shared_ptr<const PlantModel> model_of(const PlantParams& p) {
  return std::make_shared<PlantModel>(p);
}

PlantState settle(const PlantSimulator& sim, PlantState s, const InputVector& u, double t_s) {
  for (int i = 0; i < static_cast<int>(t_s / sim.period_s() + 0.5); ++i) sim.advance(s, u);
  return s;
}

StateVector settle(const PlantParams& p, StateVector x, const InputVector& u, double t_s) {
  const PlantSimulator sim(model_of(p), 0.002, 2);
  return settle(sim, sim.at_rest(x), u, t_s).body();
}

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}

TEST(PlantModel, DeadZoneGivesNoThrustAt2Volts) {
  const PlantModel m(thesis_params());
  EXPECT_EQ(m.thrust_n(2.0), 0.0);
  EXPECT_EQ(m.thrust_n(-2.0), 0.0);
  // Root of 0.0002661 V² + 0.004214 V − 0.01192 = 0, by hand: 2.4498 V.
  EXPECT_NEAR(m.dead_zone_v(), 2.4498, 1e-3);
  // Above it the quadratic of Eq. 140, mirrored below zero.
  EXPECT_NEAR(m.thrust_n(10.0), 0.0002661 * 100 + 0.04214 - 0.01192, 1e-12);
  EXPECT_DOUBLE_EQ(m.thrust_n(-10.0), -m.thrust_n(10.0));
}

TEST(PlantModel, EqualVoltagesSettleAtTheStaticPitchBalance) {
  // 10 V on both motors: 2 F(10) D = m_m g sin θ  →  F(10) = 0.05683 N,
  // sin θ = 2·0.05683·0.158 / (0.0031·9.81) = 0.59046  →  θ = 36.19°.
  // Without pitch friction the body settles exactly there.
  PlantParams frictionless = thesis_params();
  frictionless.friction[0].coulomb = 0.0;
  const StateVector xi = settle(frictionless, StateVector::Zero(), InputVector(10.0, 10.0), 400.0);
  EXPECT_NEAR(rad_to_deg(xi[kPitch]), 36.19, 0.01);
  EXPECT_NEAR(hover_voltage_v(PlantModel(frictionless), xi[kPitch]), 10.0, 1e-3);
  // With the thesis' Coulomb friction it sticks within the band where gravity's change is
  // below M_rp: ±M_rp / (m_m g cos θ) = ±0.87°.
  const StateVector x = settle(thesis_params(), StateVector::Zero(), InputVector(10.0, 10.0), 60.0);
  EXPECT_NEAR(rad_to_deg(x[kPitch]), 36.19, 0.87);
  EXPECT_EQ(x[kPitchRate], 0.0);
  // The cross-torques cancel the thrusts on the yaw axis: no yaw motion.
  EXPECT_NEAR(x[kYawRate], 0.0, 1e-9);
}

TEST(PlantModel, EnergyDecaysWithNoInput) {
  const PlantParams p = thesis_params();
  const PlantModel m(p);
  const auto energy = [&](const StateVector& x) {
    return 0.5 * p.rigid.j_p_kg_m2 * x[kPitchRate] * x[kPitchRate] +
           0.5 * m.yaw_inertia_kg_m2(x[kPitch]) * x[kYawRate] * x[kYawRate] +
           p.rigid.mass_moment_kg_m * p.rigid.gravity_m_s2 * (1.0 - std::cos(x[kPitch]));
  };
  // The model does not conserve yaw momentum when J_y(θp) changes (sec. 5.1.1 leaves that
  // out), so check each axis on its own: a released pendulum and a spinning yaw.
  for (const StateVector& x0 :
       {StateVector(deg_to_rad(40.0), 0.0, 0.0, 0.0), StateVector(0.0, 0.0, 0.0, 2.0)}) {
    StateVector x = x0;
    double last = energy(x);
    for (int i = 0; i < 20; ++i) {
      x = settle(p, x, InputVector::Zero(), 1.0);
      const double e = energy(x);
      EXPECT_LE(e, last + 1e-12) << "second " << i;
      last = e;
    }
    EXPECT_LT(last, 0.05 * energy(x0));
  }
}

TEST(PlantModel, StaysOnHardStop) {
  const PlantParams p = thesis_params();
  const double limit = p.pitch_limit_rad;
  const PlantSimulator sim(model_of(p), 0.002, 2);
  PlantState s = sim.at_rest();
  for (int i = 0; i < 2500; ++i) {
    sim.advance(s, InputVector(24.0, 24.0));
    ASSERT_LE(s.body()[kPitch], limit + 1e-12);
  }
  EXPECT_DOUBLE_EQ(s.body()[kPitch], limit);
  EXPECT_EQ(s.body()[kPitchRate], 0.0);
  s = settle(sim, sim.at_rest(), InputVector(-24.0, -24.0), 5.0);
  EXPECT_DOUBLE_EQ(s.body()[kPitch], -limit);
}

TEST(PlantModel, StictionHoldsTheYawBelowCoulombFriction) {
  // 6 V on the yaw motor alone: F(6)·D·cos0 = (0.00958+0.02528−0.01192)·0.158 = 0.00362 N m
  // below the yaw Coulomb friction 0.00538 N m: the yaw stays still.
  const StateVector x = settle(thesis_params(), StateVector::Zero(), InputVector(0.0, 6.0), 2.0);
  EXPECT_EQ(x[kYawRate], 0.0);
  EXPECT_EQ(x[kYaw], 0.0);
  // 12 V overcomes it.
  const StateVector y = settle(thesis_params(), StateVector::Zero(), InputVector(0.0, 12.0), 0.5);
  EXPECT_GT(y[kYawRate], 0.1);
}

TEST(PlantModel, YawTurnsSlowerPitchedByTheInertiaLaw) {
  // θ̈y = (F(V1) D cos θp − M_ry) / (J_y0 cos θp) at rest: the thrust moment and J_y both
  // scale with cos θp, the friction does not. Hand computation for V1 = 16 V:
  const PlantParams p = thesis_params();
  const PlantModel m(p);
  const double f = m.thrust_n(16.0);
  const auto expected = [&](double pitch) {
    return (f * p.rigid.arm_m * std::cos(pitch) - p.friction[1].coulomb) /
           (p.rigid.j_y0_kg_m2 * std::cos(pitch));
  };
  const StateVector level(0.0, 0.0, 0.0, 0.0);
  const StateVector pitched(deg_to_rad(40.0), 0.0, 0.0, 0.0);
  const double acc0 = m.body_derivative(level, InputVector(0.0, 16.0))[kYawRate];
  const double acc40 = m.body_derivative(pitched, InputVector(0.0, 16.0))[kYawRate];
  EXPECT_NEAR(acc0, expected(0.0), 1e-12);
  EXPECT_NEAR(acc40, expected(deg_to_rad(40.0)), 1e-12);
  EXPECT_LT(acc40, acc0);
  // J_y(40°) = 0.02255 cos 40° = 0.017274 kg m².
  EXPECT_NEAR(m.yaw_inertia_kg_m2(deg_to_rad(40.0)), 0.017274, 1e-6);
}

TEST(PlantModel, RejectsNonPhysicalParametersAndPartsOfTheOtherBody) {
  PlantParams p = thesis_params();
  p.rigid.j_p_kg_m2 = -1.0;
  EXPECT_THROW(PlantModel{p}, std::invalid_argument);
  PlantParams q = thesis_params();
  q.motor[1].reaction = true;  // without the lag
  EXPECT_THROW(PlantModel{q}, std::invalid_argument);
  PlantParams l = linear_params(SystemMatrix::Zero(), InputMatrix::Zero());
  l.motor[0].inflow = true;
  EXPECT_THROW(PlantModel{l}, std::invalid_argument);
}

// The rotor speed follows k V with the time constant τ: after τ it is at 1 − 1/e of k V, and
// the thrust the body sees lags with it.
TEST(PlantModel, MotorLagIsAFirstOrderRotorSpeed) {
  PlantParams p = thesis_params();
  set_part(p, "motor_lag", 1, {{"time_constant_s", 0.2}, {"speed_gain_rad_s_v", 18.0}});
  const PlantSimulator sim(model_of(p), 0.002);
  PlantState s = settle(sim, sim.at_rest(), InputVector(0.0, 10.0), 0.2);
  EXPECT_NEAR(s.s[kRotor1], 180.0 * (1.0 - std::exp(-1.0)), 0.05);
  EXPECT_EQ(s.s[kRotor0], 0.0);
  // Without the lag the yaw is further along after the same time.
  const StateVector no_lag =
      settle(thesis_params(), StateVector::Zero(), InputVector(0.0, 10.0), 1.0);
  const StateVector lagged = settle(sim, sim.at_rest(), InputVector(0.0, 10.0), 1.0).body();
  EXPECT_LT(lagged[kYaw], no_lag[kYaw]);
  // The motors alone, as a fork keeps them, match the full integration's rotor speed.
  PlantState motors = sim.at_rest();
  for (int i = 0; i < 100; ++i) sim.advance_motors(motors, InputVector(0.0, 10.0));
  EXPECT_NEAR(motors.s[kRotor1], s.s[kRotor1], 1e-6 * s.s[kRotor1]);
}

// A delay of δ periods shifts the whole response by δ periods, exactly.
TEST(PlantModel, InputDelayShiftsTheResponseByWholePeriods) {
  PlantParams delayed = thesis_params();
  set_part(delayed, "input_delay", 0, {{"delay_s", 0.02}});
  const PlantSimulator plain(model_of(thesis_params()), 0.002);
  const PlantSimulator late(model_of(delayed), 0.002);
  PlantState a = plain.at_rest(), b = late.at_rest();
  std::vector<StateVector> xa, xb;
  for (int k = 0; k < 600; ++k) {
    const InputVector u(k >= 50 ? 14.0 : 0.0, 0.0);
    plain.advance(a, u);
    late.advance(b, u);
    xa.push_back(a.body());
    xb.push_back(b.body());
  }
  for (int k = 0; k + 10 < 600; ++k) EXPECT_EQ(xb[k + 10], xa[k]) << "period " << k;
  // The line starts at 0 V however long it is (0.2 s: 100 periods).
  PlantParams slow = thesis_params();
  set_part(slow, "input_delay", 1, {{"delay_s", 0.2}});
  const PlantSimulator slow_sim(model_of(slow), 0.002);
  PlantState s = slow_sim.at_rest();
  for (int k = 0; k < 100; ++k) slow_sim.advance(s, InputVector(0.0, 12.0));
  EXPECT_TRUE(s.s.allFinite());
  EXPECT_EQ(s.body(), StateVector::Zero());  // nothing has reached the motor yet
  for (int k = 0; k < 50; ++k) slow_sim.advance(s, InputVector(0.0, 12.0));
  EXPECT_GT(s.body()[kYawRate], 0.0);
  EXPECT_GT(xa[300][kPitch], 0.05);
  // A delay the line cannot hold is refused, naming it.
  PlantParams far = thesis_params();
  far.motor[1].delay_s = 0.25;
  EXPECT_THROW(PlantSimulator(model_of(far), 0.001), std::invalid_argument);
}

// Stribeck: from rest the yaw needs the breakaway moment; once moving, friction falls towards
// the Coulomb level, so at a constant voltage the spin-up speeds up as it goes.
TEST(PlantModel, StribeckFrictionHoldsToBreakawayAndFallsWithSpeed) {
  PlantParams p = thesis_params();
  set_part(p, "stribeck_friction", 1, {{"breakaway_n_m", 0.012}, {"velocity_rad_s", 0.3}});
  const PlantModel m(p);
  // F(12)·D = 0.0104 N m: above the Coulomb level (0.00538), below the breakaway (0.012).
  const StateVector held = settle(p, StateVector::Zero(), InputVector(0.0, 12.0), 2.0);
  EXPECT_EQ(held[kYawRate], 0.0);
  const StateVector moves =
      settle(thesis_params(), StateVector::Zero(), InputVector(0.0, 12.0), 2.0);
  EXPECT_GT(moves[kYawRate], 0.1);
  // Moving, the yaw friction is M_c + (M_s − M_c) e^{−(ω/v_s)²}: the acceleration at 0.3 rad/s
  // and at 1.5 rad/s differ by (M_s − M_c)(e^{−1} − e^{−25})/J_y0 (no other term moves with ω
  // but the viscous and quadratic damping, which the difference takes out).
  const auto acc = [&](double w) {
    return m.body_derivative(StateVector(0.0, 0.0, 0.0, w), InputVector(0.0, 16.0))[kYawRate];
  };
  const auto damping = [&](double w) {
    return (p.friction[1].viscous * w + p.friction[1].quadratic * w * w) / p.rigid.j_y0_kg_m2;
  };
  const double expected =
      (0.012 - p.friction[1].coulomb) * (std::exp(-1.0) - std::exp(-25.0)) / p.rigid.j_y0_kg_m2;
  EXPECT_NEAR((acc(1.5) + damping(1.5)) - (acc(0.3) + damping(0.3)), expected, 1e-9);
}

// The tail rotor spinning up pushes the pitch the way its drag does; the main rotor's the yaw.
TEST(PlantModel, RotorReactionActsWhileTheRotorAccelerates) {
  PlantParams p = thesis_params();
  set_part(p, "motor_lag", 1, {{"time_constant_s", 0.1}});
  set_part(p, "rotor_reaction", 1, {{"inertia_kg_m2", 2e-4}});
  const PlantModel m(p);
  ModelState s = ModelState::Zero();
  const ModelState ds = m.derivative(s, InputVector(0.0, 10.0));
  EXPECT_NEAR(ds[kRotor1], 1830.0, 1e-9);
  // ω̇1 = k V / τ = 18.3 · 10 / 0.1 at rest; the pitch takes J_r ω̇1 less its Coulomb friction
  // (no thrust yet, no gravity at 0).
  EXPECT_NEAR(ds[kPitchRate], (2e-4 * 1830.0 - p.friction[0].coulomb) / p.rigid.j_p_kg_m2, 1e-9);
}

// inertia_coupling: with J_y = J_y0 − c sin²θ and the momentum the axes exchange, a
// frictionless body free of inputs keeps its yaw momentum J_y(θ) θ̇y and its energy while the
// pitch swings; the thesis' model (Eq. 144, no exchange) keeps neither.
TEST(PlantModel, InertiaCouplingKeepsYawMomentumAndEnergy) {
  PlantParams p = thesis_params();
  for (FrictionParams& f : p.friction) f = FrictionParams{};
  PlantParams coupled = p;
  set_part(coupled, "inertia_coupling", 1, {});
  const auto drift = [](const PlantParams& q) {
    const PlantModel m(q);
    const RigidBodyParams& b = q.rigid;
    const auto momentum = [&](const StateVector& x) {
      return m.yaw_inertia_kg_m2(x[kPitch]) * x[kYawRate];
    };
    const auto energy = [&](const StateVector& x) {
      return 0.5 * b.j_p_kg_m2 * x[kPitchRate] * x[kPitchRate] +
             0.5 * m.yaw_inertia_kg_m2(x[kPitch]) * x[kYawRate] * x[kYawRate] +
             b.mass_moment_kg_m * b.gravity_m_s2 * (1.0 - std::cos(x[kPitch]));
    };
    const StateVector x0(0.5, 0.0, 0.0, 2.0);
    StateVector x = x0;
    double dl = 0.0, de = 0.0, lowest = x0[kPitch];
    for (int i = 0; i < 30; ++i) {
      x = settle(q, x, InputVector::Zero(), 0.1);
      dl = std::max(dl, std::abs(momentum(x) / momentum(x0) - 1.0));
      de = std::max(de, std::abs(energy(x) / energy(x0) - 1.0));
      lowest = std::min(lowest, x[kPitch]);
    }
    EXPECT_LT(lowest, 0.0);  // the pitch did swing through level
    return std::pair<double, double>{dl, de};
  };
  const auto [dl, de] = drift(coupled);
  EXPECT_LT(dl, 1e-6);
  EXPECT_LT(de, 1e-6);
  const auto [dl_thesis, de_thesis] = drift(p);
  EXPECT_GT(dl_thesis, 1e-2);
  EXPECT_GT(de_thesis, 1e-3);
  // By hand at θ = 0.3, θ̇p = 0.5, θ̇y = 1: θ̈y = 2c sin θ cos θ θ̇p θ̇y / (J_y0 − c sin²θ).
  const PlantModel m(coupled);
  const double s = std::sin(0.3), c = std::cos(0.3), cf = p.rigid.centrifugal_kg_m2;
  EXPECT_NEAR(m.body_derivative(StateVector(0.3, 0.0, 0.5, 1.0), InputVector::Zero())[kYawRate],
              2.0 * cf * s * c * 0.5 / (p.rigid.j_y0_kg_m2 - cf * s * s), 1e-12);
  // The beam cannot hold more yaw inertia than there is.
  coupled.rigid.centrifugal_kg_m2 = p.rigid.j_y0_kg_m2;
  EXPECT_THROW(PlantModel{coupled}, std::invalid_argument);
}

// thrust_friction: the yaw's dry friction grows by μ |F| D with each rotor's thrust moment;
// coasting, it is the Coulomb level as before.
TEST(PlantModel, ThrustFrictionGrowsWithTheRotorsThrust) {
  PlantParams p = thesis_params();
  set_part(p, "thrust_friction", 1, {{"gain", 0.5}});
  // 12 V on the tail: F(12)·D = 0.0104 N m moves the thesis' yaw (Coulomb 0.00538) but not
  // this one, whose friction is 0.00538 + 0.5·0.0104 = 0.0106 N m.
  EXPECT_EQ(settle(p, StateVector::Zero(), InputVector(0.0, 12.0), 2.0)[kYawRate], 0.0);
  EXPECT_GT(settle(thesis_params(), StateVector::Zero(), InputVector(0.0, 12.0), 2.0)[kYawRate],
            0.1);
  const PlantModel m(p);
  const FrictionParams& f = p.friction[1];
  const double d = p.rigid.arm_m, j = p.rigid.j_y0_kg_m2, w = 0.5;
  const double damping = f.viscous * w + f.quadratic * w * w;
  const auto acc = [&](const InputVector& v) {
    return m.body_derivative(StateVector(0.0, 0.0, 0.0, w), v)[kYawRate];
  };
  // At 16 V the tail's thrust moment less its own share of the friction.
  const double f16 = m.thrust_n(16.0) * d;
  EXPECT_NEAR(acc(InputVector(0.0, 16.0)), (f16 - f.coulomb - 0.5 * f16 - damping) / j, 1e-12);
  // Coasting: the Coulomb level alone.
  EXPECT_NEAR(acc(InputVector::Zero()), (-f.coulomb - damping) / j, 1e-12);
  // The main rotor's own gain: its thrust loads the bearings too, its cross-torque drives.
  PlantParams q = thesis_params();
  set_part(q, "thrust_friction", 0, {{"gain", 0.3}});
  const PlantModel mq(q);
  const double f10 = mq.thrust_n(10.0) * d;
  EXPECT_NEAR(mq.body_derivative(StateVector(0.0, 0.0, 0.0, w), InputVector(10.0, 0.0))[kYawRate],
              (-f10 - f.coulomb - 0.3 * f10 - damping) / j, 1e-12);
  PlantParams l = linear_params(SystemMatrix::Zero(), InputMatrix::Zero());
  l.motor[1].yaw_friction_gain = 0.1;
  EXPECT_THROW(PlantModel{l}, std::invalid_argument);
}

TEST(PlantModel, LinearPitchOscillatesAtSqrt145) {
  const auto plant = config::load_plant(kPlantDir + "linear.pbtxt");
  const Eigen::Matrix2d pitch_block =
      (Eigen::Matrix2d() << 0, 1, (*plant.a)(2, 0), (*plant.a)(2, 2)).finished();
  const Eigen::Vector2cd poles = pitch_block.eigenvalues();
  // Natural frequency |λ| = sqrt(1.45) rad/s.
  EXPECT_NEAR(std::abs(poles[0]), std::sqrt(1.45), 1e-12);
  // And the simulated free oscillation has the damped period 2π/sqrt(1.45 − 0.09²).
  const PlantSimulator sim(plant.model, 0.002, 2);
  StateVector x(0.2, 0.0, 0.0, 0.0);
  std::vector<double> crossings;
  double prev = x[kPitch];
  for (int i = 1; i < 20000; ++i) {
    x = sim.advance_body(x, InputVector::Zero());
    if (prev > 0 && x[kPitch] <= 0) crossings.push_back(i * 0.002);
    prev = x[kPitch];
  }
  ASSERT_GE(crossings.size(), 3u);
  const double period = (crossings.back() - crossings.front()) / (crossings.size() - 1);
  EXPECT_NEAR(period, 2 * kPi / std::sqrt(1.45 - 0.09 * 0.09), 0.004);
  // The linear structure is exactly ẋ = A x + B u: no stop, no friction.
  const StateVector x0(1.4, 0.3, -0.2, 0.5);
  const InputVector u(3.0, -7.0);
  EXPECT_EQ(plant.model->body_derivative(x0, u), (*plant.a) * x0 + (*plant.b) * u);
}

TEST(PlantModel, AllThesisModelsLoad) {
  for (const char* name : {"linear", "linearized", "quanser", "linear_damaged"}) {
    const auto plant = config::load_plant(kPlantDir + name + ".pbtxt");
    ASSERT_TRUE(plant.a.has_value()) << name;
    EXPECT_FALSE(plant.rigid()) << name;
    // Pitch is a stable pendulum in every one of them.
    EXPECT_LT((*plant.a)(2, 0), 0.0) << name;
  }
  const auto lin = config::load_plant(kPlantDir + "linearized.pbtxt");
  EXPECT_NEAR((*lin.a)(2, 0), -0.0031 * 9.81 * 0.89 / 0.0215, 1e-3);  // Eq. 151
  EXPECT_NEAR((*lin.a)(3, 3), -0.002028 / 0.0235, 1e-4);              // −M_Dy/J_y
  for (const char* name : {"nonlinear", "nonlinear_damaged"}) {
    EXPECT_TRUE(config::load_plant(kPlantDir + name + ".pbtxt").rigid()) << name;
  }
}

// What plant_text writes, load_plant reads back to the same parameters, every part included.
TEST(PlantConfig, WrittenModelLoadsBackWithEveryPart) {
  PlantParams p = thesis_params();
  set_part(p, "motor_lag", 0, {{"time_constant_s", 0.07}, {"speed_gain_rad_s_v", 19.5}});
  set_part(p, "motor_lag", 1, {{"time_constant_s", 0.21}});
  set_part(p, "rotor_reaction", 1, {{"inertia_kg_m2", 3.1e-5}});
  set_part(p, "thrust_inflow", 1, {{"inflow_s_rad", 0.12}});
  set_part(p, "input_delay", 0, {{"delay_s", 0.006}});
  set_part(p, "stribeck_friction", 1, {{"breakaway_n_m", 0.009}, {"velocity_rad_s", 0.4}});
  set_part(p, "sensor_offset", 0, {{"offset_rad", 0.013}});
  set_part(p, "inertia_coupling", 1, {});
  set_part(p, "thrust_friction", 0, {{"gain", 0.2}});
  p.friction[0].quadratic = 1.5e-4;
  p.motor[1].thrust_gain_negative = 0.7;
  const std::string path = testing::TempDir() + "/written_plant.pbtxt";
  write(path, config::plant_text(p, "written", "every part"));
  const config::LoadedPlant back = config::load_plant(path);
  const PlantParams& q = back.params;
  EXPECT_EQ(q.motor[0].time_constant_s, 0.07);
  EXPECT_EQ(q.motor[0].speed_gain_rad_s_v, 19.5);
  EXPECT_TRUE(q.motor[1].lag && q.motor[1].reaction && q.motor[1].inflow);
  EXPECT_EQ(q.motor[1].rotor_inertia_kg_m2, 3.1e-5);
  EXPECT_EQ(q.motor[1].inflow_s_rad, 0.12);
  EXPECT_EQ(q.motor[0].delay_s, 0.006);
  EXPECT_EQ(q.friction[1].breakaway, 0.009);
  EXPECT_EQ(q.friction[1].stribeck_velocity_rad_s, 0.4);
  EXPECT_EQ(q.sensor_offset_rad, 0.013);
  EXPECT_TRUE(q.rigid.inertia_coupling);
  EXPECT_EQ(q.motor[0].yaw_friction_gain, 0.2);
  EXPECT_EQ(q.motor[1].yaw_friction_gain, 0.0);
  EXPECT_EQ(q.friction[0].quadratic, 1.5e-4);
  EXPECT_EQ(q.motor[1].thrust_gain_negative, 0.7);
  EXPECT_EQ(parts_on(q).size(), parts_on(p).size());
  // And it flies as the parameters it was written from.
  const PlantSimulator a(model_of(p), 0.002), b(back.model, 0.002);
  EXPECT_EQ(settle(a, a.at_rest(), InputVector(12.0, 9.0), 3.0).s,
            settle(b, b.at_rest(), InputVector(12.0, 9.0), 3.0).s);
}

TEST(PlantConfig, BadFileNamesFileLineAndField) {
  const std::string path = testing::TempDir() + "/bad_plant.pbtxt";
  write(path, "name: \"x\"\nnonlinear {\n  j_p_kg_m2 { value: 0.0219 }\n}\n");
  try {
    config::load_plant(path);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path + ":2: field 'nonlinear.j_y0_kg_m2' is missing"), std::string::npos)
        << what;  // the first missing field, at its block's line
  }
  write(path, "name: \"x\"\nnonlinear {\n  j_p_kg_m2 { value: -0.1 }\n}\n");
  try {
    config::load_plant(path);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path + ":3: field 'nonlinear.j_p_kg_m2.value' is -0.1; must be in (0, 1]"),
              std::string::npos)
        << what;
  }
  write(path,
        "name: \"x\"\nlinear {\n  a { rows: 4 cols: 4 data: [1] }\n  b { rows: 4 cols: 2 }\n}\n");
  try {
    config::load_plant(path);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3: field 'linear.a'"), std::string::npos)
        << e.what();
  }
  write(path, "name: \"x\"\nnonlinar { }\n");
  try {
    config::load_plant(path);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":2:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nonlinar"), std::string::npos) << e.what();
  }
}

// A part the model does not have, or one it cannot take on that body, is refused at its own
// line: nothing is dropped in silence.
TEST(PlantConfig, UnknownOrMisplacedPartIsRefusedAtItsLine) {
  const std::string path = testing::TempDir() + "/part_plant.pbtxt";
  const std::string body = config::read_file(kPlantDir + "nonlinear.pbtxt");
  const auto refused = [&](const std::string& effects, const std::string& expected) {
    write(path, body + effects);
    try {
      config::load_plant(path);
      ADD_FAILURE() << "no error for " << effects;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  const int first = static_cast<int>(std::count(body.begin(), body.end(), '\n')) + 1;
  refused(
      "effects { name: \"motor_lag\" axis: \"v1\" params { key: \"time_constant_s\" value: 0.1 } "
      "}\n"
      "effects { name: \"warp_drive\" axis: \"v0\" }\n",
      path + ":" + std::to_string(first + 1) + ": field 'effects[1]'");
  refused("effects { name: \"warp_drive\" axis: \"v0\" }\n", "'warp_drive' is not a part");
  refused("effects { name: \"dead_zone\" axis: \"v0\" params { key: \"dead_zone_v\" value: 2 } }\n",
          "dead_zone is not a part of a nonlinear");
  refused("effects { name: \"motor_lag\" axis: \"pitch\" }\n", "motor_lag applies to v0 or v1");
  refused("effects { name: \"input_delay\" axis: \"v0\" params { key: \"seconds\" value: 0.2 } }\n",
          "input_delay has no parameter 'seconds'");
  refused(
      "effects { name: \"rotor_reaction\" axis: \"v1\" params { key: \"inertia_kg_m2\" value: 1e-5 "
      "} }\n",
      "rotor_reaction v1 needs motor_lag v1");
  refused(
      "effects { name: \"motor_lag\" axis: \"v1\" params { key: \"time_constant_s\" value: -1 } "
      "}\n",
      "outside");
}

// The rigid body's linear design against the thesis' own regression, Eq. 158: the pitch
// stiffness and the four input gains within 15 % of it, the same signs. The damping is not
// Eq. 158's: the regression puts the joints' Coulomb friction into it as its average over
// the box (the yaw's friction, 7 mN m over a rate of ±0.5 rad/s, triples it). A linear model
// without parts comes back unchanged.
TEST(LinearDesign, RigidBodyGivesEq158sGainsAndALinearModelItself) {
  const auto linear = config::load_plant(kPlantDir + "linear.pbtxt");
  ASSERT_TRUE(linear.a && linear.b);
  const LinearDesign d = linear_design(*model_of(thesis_params()));
  const SystemMatrix& a = *linear.a;
  const InputMatrix& b = *linear.b;
  EXPECT_NEAR(d.a(2, 0), a(2, 0), 0.15 * std::abs(a(2, 0)));
  for (int r = 2; r < 4; ++r) {
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(d.b(r, c), b(r, c), 0.15 * std::abs(b(r, c))) << "B(" << r << "," << c << ")";
    }
  }
  EXPECT_LT(d.a(2, 2), 0.0);
  EXPECT_LT(d.a(3, 3), 0.0);
  EXPECT_GT(d.r2[0], 0.9);
  EXPECT_GT(d.r2[1], 0.9);
  const LinearDesign same = linear_design(*model_of(linear.params));
  EXPECT_EQ(same.a, a);
  EXPECT_EQ(same.b, b);
}

}  // namespace
}  // namespace aero
