// The equation-error search finds the one part the declared model lacks: for every part of the
// linear model's library, closed-loop data from the project's simulator (cascade P-PI of
// deploy/config, PRBS dither, 2048/4096-count encoders, random disturbance moment, 90 s) with
// that part added to Eq. 158; the tool, told only "linear" (Eq. 156 as Quanser gives it), must
// name the part and its axis, estimate its value within 20 % and lower the held-out error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "aero/config/controller_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/model/parts.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/identify.h"

namespace aero::sysid {
namespace {

const std::string kConfigDir = AERO_CONFIG_DIR;

PlantParams eq158() { return config::load_plant(kConfigDir + "/plant/linear.pbtxt").params; }
PlantParams quanser() { return config::load_plant(kConfigDir + "/plant/quanser.pbtxt").params; }

Record experiment(const PlantParams& truth, ExperimentConfig cfg = {}, bool open_loop_pitch = false) {
  if (open_loop_pitch) {
    ExcitationController excitation({});
    return closed_loop_record(truth, excitation, cfg);
  }
  auto controller = make_controller(
      load_controller_config(kConfigDir + "/controllers/cascade.pbtxt"), kConfigDir);
  return closed_loop_record(truth, *controller, cfg);
}

SysidResult run(Record record, const PlantParams& declared = quanser(), int max_steps = 6) {
  std::vector<Record> records = {std::move(record)};
  SysidOptions o;
  o.max_steps = max_steps;
  return identify(records, declared, "linear", o);
}

std::string decisions(const SysidResult& r) {
  std::string s;
  for (const PartDecision& d : r.decisions) s += "\n  " + d.part + ": " + d.why;
  return s;
}

const PredictorRow& row(const SysidResult& r, const std::string& name) {
  for (const PredictorRow& p : r.records.front().rows) {
    if (p.name == name) return p;
  }
  throw std::runtime_error("no row " + name);
}

struct Case {
  const char* name;
  const char* axis;
  const char* param;
  double value;
  double pitch_range_rad = 0.8;  // set-points uniform in ±this
  bool open_loop_pitch = false;  // ExcitationController instead of the cascade
  double duration_s = 90.0;
};

class FindsTheMissingPart : public ::testing::TestWithParam<Case> {};

TEST_P(FindsTheMissingPart, NamesItEstimatesItAndLowersTheHeldOutError) {
  const Case c = GetParam();
  const bool offset = std::string(c.name) == "sensor_offset";
  PlantParams truth = eq158();
  const PartSpec& spec = part_spec(c.name);
  const int axis = part_axis(spec, c.axis);
  // A sensor offset is made where it happens, in the encoder, not in the dynamics.
  if (!offset) set_part(truth, c.name, axis, {{c.param, c.value}});
  ExperimentConfig cfg;
  cfg.seed = 7;
  cfg.pitch_range_rad = c.pitch_range_rad;  // large: sin θ and cos θ differ from θ and 1
  if (offset) cfg.pitch_offset_rad = c.value;
  cfg.duration_s = c.duration_s;
  const SysidResult r = run(experiment(truth, cfg, c.open_loop_pitch));
  const std::string label = part_label({c.name, axis});
  ASSERT_FALSE(r.parts.empty()) << "nothing found" << decisions(r);
  EXPECT_EQ(r.parts.front(), label) << decisions(r);
  EXPECT_EQ(r.parts.size(), 1u) << decisions(r);  // the one part explains the data
  const double est = part_values(r.identified, c.name, axis).at(c.param);
  EXPECT_NEAR(est, c.value, 0.2 * std::abs(c.value)) << c.param;
  // The held-out free run of the axes it acts on is better than the declared structure's.
  const AxisScore before = row(r, "refitted").free_run, after = row(r, "identified").free_run;
  const bool pitch = std::string(c.axis) == "pitch", yaw = std::string(c.axis) == "yaw";
  const double b = (yaw ? 0.0 : before.pitch) + (pitch ? 0.0 : before.yaw);
  const double a = (yaw ? 0.0 : after.pitch) + (pitch ? 0.0 : after.yaw);
  std::printf("[%s] %.2f s: %s = %.4g; held-out free run %.3f/%.3f -> %.3f/%.3f\n", label.c_str(),
              r.seconds, c.param, est, before.pitch, before.yaw, after.pitch, after.yaw);
  EXPECT_LT(a, b);
  EXPECT_FALSE(r.kept_as_given) << r.kept_why;
}

INSTANTIATE_TEST_SUITE_P(
    Library, FindsTheMissingPart,
    ::testing::Values(Case{"coulomb_friction", "yaw", "coulomb_rad_s2", 0.3},
                      Case{"coulomb_friction", "pitch", "coulomb_rad_s2", 0.2},
                      Case{"quadratic_damping", "yaw", "quad_damping_1_rad", 0.1},
                      Case{"dead_zone", "v0", "dead_zone_v", 1.5},
                      Case{"quadratic_thrust", "v1", "quad_gain_1_v", 0.03},
                      Case{"thrust_asymmetry", "v1", "negative_gain", 0.4},
                      Case{"input_delay", "v0", "delay_s", 0.03},
                      Case{"motor_lag", "v1", "time_constant_s", 0.08},
                      Case{"gravity_sine", "pitch", "stiffness_rad_s2", 1.45, 0.8, true, 120.0},
                      Case{"centrifugal", "pitch", "centrifugal_gain", 0.8},
                      Case{"yaw_inertia_pitch", "yaw", "exponent", 1.0},
                      Case{"sensor_offset", "pitch", "offset_rad", 0.05}),
    [](const auto& info) { return std::string(info.param.name) + "_" + info.param.axis; });

TEST(SysidSearch, NamesNothingWhenNothingIsMissingAndRecoversEq158) {
  ExperimentConfig cfg;
  cfg.seed = 3;
  const SysidResult r = run(experiment(eq158(), cfg));
  EXPECT_TRUE(r.parts.empty()) << decisions(r);
  const SystemMatrix& a = r.identified.linear.a;
  const InputMatrix& b = r.identified.linear.b;
  EXPECT_NEAR(a(kPitchRate, kPitch), -1.45, 0.1);
  EXPECT_NEAR(b(kPitchRate, kV0), 0.05, 0.005);
  EXPECT_NEAR(b(kYawRate, kV1), 0.05, 0.005);
}

TEST(SysidSearch, FindsTwoPartsInOrderOfSize) {
  PlantParams truth = eq158();
  set_part(truth, "motor_lag", 1, {{"time_constant_s", 0.08}});
  set_part(truth, "coulomb_friction", 0, {{"coulomb_rad_s2", 0.2}});
  ExperimentConfig cfg;
  cfg.seed = 11;
  const SysidResult r = run(experiment(truth, cfg));
  ASSERT_EQ(r.parts.size(), 2u) << decisions(r);
  EXPECT_EQ(r.parts[0], "motor_lag v1") << decisions(r);
  EXPECT_EQ(r.parts[1], "coulomb_friction pitch") << decisions(r);
}

// A 0.35 Hz pitch moment: nothing in the library makes one. Nothing is named for it, and the
// report says what the model leaves on the pitch.
TEST(SysidSearch, APartOutsideTheLibraryIsNotNamedAndIsReportedUnexplained) {
  ExperimentConfig cfg;
  cfg.seed = 5;
  cfg.extra_acceleration = [](double t, const StateVector&) {
    return Eigen::Vector2d(0.4 * std::sin(2.0 * kPi * 0.35 * t), 0.0);
  };
  const SysidResult r = run(experiment(eq158(), cfg));
  EXPECT_TRUE(r.parts.empty()) << decisions(r);
  bool pitch = false;
  for (const Unexplained& u : r.unexplained) pitch |= u.axis == "pitch";
  EXPECT_TRUE(pitch);
}

// Declared nonlinear on the nonlinear plant: the search (free runs) has nothing to add.
TEST(SysidSearch, TheNonlinearModelOnItsOwnPlantNeedsNothing) {
  const PlantParams nl = config::load_plant(kConfigDir + "/plant/nonlinear.pbtxt").params;
  ExperimentConfig cfg;
  cfg.seed = 2;
  cfg.duration_s = 60.0;
  std::vector<Record> records = {experiment(nl, cfg)};
  SysidOptions o;
  o.max_steps = 2;
  const SysidResult r = identify(records, nl, "nonlinear", o);
  EXPECT_EQ(r.search, "free run");
  EXPECT_TRUE(r.parts.empty()) << decisions(r);
  EXPECT_FALSE(r.kept_as_given) << r.kept_why;
}

}  // namespace
}  // namespace aero::sysid
