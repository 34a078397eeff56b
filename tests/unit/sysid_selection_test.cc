// The selection as a whole (issue 6): nothing is added to a model that lacks nothing, two
// missing effects are both found in order of size, an effect outside the library adds
// nothing spurious and is reported as a residual that is not white, a 120 s record is
// analysed within the 10 s budget, and on the real AERO record the final model predicts the
// held-out part better than the refitted declared model.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "aero/config/plant_loader.h"
#include "aero/config/controller_loader.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/identify.h"
#include "aero/sysid/report.h"

namespace aero::sysid {
namespace {

const std::string kConfigDir = AERO_CONFIG_DIR;

IdentifiedParams eq158_with(std::vector<EffectTerm> effects) {
  const auto lp = config::load_plant(kConfigDir + "/plant/linear.pbtxt");
  IdentifiedParams p;
  p.a = *lp.a;
  p.b = *lp.b;
  p.effects = std::move(effects);
  return p;
}

IdData closed_loop(const IdentifiedParams& truth, ExperimentConfig cfg) {
  auto controller = make_controller(
      load_controller_config(kConfigDir + "/controllers/cascade.pbtxt"), kConfigDir);
  cfg.pitch_range_rad = 0.8;
  return generate_experiment(truth, *controller, cfg);
}

double total(const AxisPair& a) { return a.pitch + a.yaw; }

TEST(SysidSelection, AddsNothingWhenNothingIsMissing) {
  ExperimentConfig cfg;
  cfg.seed = 21;
  const SysidResult r = identify(closed_loop(eq158_with({}), cfg), DeclaredModel{});
  for (const auto& s : r.steps)
    ADD_FAILURE() << "spurious " << s.effect.name << " " << s.effect.axis;
  EXPECT_DOUBLE_EQ(total(r.final.sim_nrmse), total(r.baseline.sim_nrmse));
  // The refit recovers Eq. 158 (a_k −1.45, a_d −0.18, a_y −0.2, B ±0.05).
  EXPECT_NEAR(r.corrected.a(kPitchRate, kPitch), -1.45, 0.1 * 1.45);
  EXPECT_NEAR(r.corrected.a(kYawRate, kYawRate), -0.2, 0.2 * 0.2);
  EXPECT_NEAR(r.corrected.b(kPitchRate, kV0), 0.05, 0.1 * 0.05);
  EXPECT_NEAR(r.corrected.b(kYawRate, kV0), -0.05, 0.1 * 0.05);
  // A good model of the truth: its free run follows the held-out pitch within a few %.
  EXPECT_LT(r.final.sim_nrmse.pitch, 0.05);
}

TEST(SysidSelection, FindsTwoEffectsInOrderOfSize) {
  ExperimentConfig cfg;
  cfg.seed = 22;
  // Alone, the motor lag explains ~95% of the residual, the pitch friction ~40%.
  const IdentifiedParams truth =
      eq158_with({{"motor_lag", "v1", {{"time_constant_s", 0.08}}},
                  {"coulomb_friction", "pitch", {{"coulomb_rad_s2", 0.2}}}});
  const SysidResult r = identify(closed_loop(truth, cfg), DeclaredModel{});
  for (const auto& s : r.steps)
    std::printf("  + %s %s\n", s.effect.name.c_str(), s.effect.axis.c_str());
  ASSERT_EQ(r.steps.size(), 2u);
  EXPECT_EQ(r.steps[0].effect.name, "motor_lag");
  EXPECT_EQ(r.steps[0].effect.axis, "v1");
  EXPECT_EQ(r.steps[1].effect.name, "coulomb_friction");
  EXPECT_EQ(r.steps[1].effect.axis, "pitch");
  EXPECT_GT(r.steps[0].score.delta_j, r.steps[1].score.delta_j);
  const auto& fx = r.corrected.effects;
  ASSERT_EQ(fx.size(), 2u);
  EXPECT_NEAR(fx[0].params.at("time_constant_s"), 0.08, 0.2 * 0.08);
  EXPECT_NEAR(fx[1].params.at("coulomb_rad_s2"), 0.2, 0.2 * 0.2);
  EXPECT_LT(total(r.steps[0].after.sim_nrmse), total(r.baseline.sim_nrmse));
  EXPECT_LT(total(r.final.sim_nrmse), total(r.steps[0].after.sim_nrmse));
}

TEST(SysidSelection, AnEffectOutsideTheLibraryAddsNothingAndIsReportedAsNotWhite) {
  ExperimentConfig cfg;
  cfg.seed = 23;
  // A periodic moment on the pitch (an unbalanced rotor beating at 0.35 Hz): a function of
  // time, not of the state or the inputs, so no candidate can explain it.
  cfg.extra_acceleration = [](double t, const StateVector&) {
    return Eigen::Vector2d(0.4 * std::sin(2.0 * kPi * 0.35 * t), 0.0);
  };
  const SysidResult r = identify(closed_loop(eq158_with({}), cfg), DeclaredModel{});
  for (const auto& s : r.steps)
    ADD_FAILURE() << "spurious " << s.effect.name << " " << s.effect.axis;
  EXPECT_LT(r.final.whiteness_p.pitch, 0.01);
  EXPECT_NE(r.unexplained.find("pitch residual is not white"), std::string::npos) << r.unexplained;
  EXPECT_NE(r.unexplained.find("No library candidate is significant and improves"),
            std::string::npos);
}

TEST(SysidSelection, AnalysesA120SecondRecordWithinTenSeconds) {
  ExperimentConfig cfg;
  cfg.seed = 24;
  cfg.duration_s = 120.0;
  const IdData d =
      closed_loop(eq158_with({{"coulomb_friction", "yaw", {{"coulomb_rad_s2", 0.3}}}}), cfg);
  ASSERT_EQ(d.size(), 60000u);
  const SysidResult r = identify(d, DeclaredModel{});
  std::printf("120 s at 500 Hz: %.2f s\n", r.seconds);
  EXPECT_LT(r.seconds, 10.0);
  ASSERT_FALSE(r.steps.empty());
  EXPECT_EQ(r.steps[0].effect.name, "coulomb_friction");
}

TEST(SysidSelection, DeclaredNonlinearModelOnTheNonlinearPlantNeedsNothing) {
  // The thesis' nonlinear plant (Eq. 18-19), declared as such: the structure is complete, so
  // nothing is added, and the fitted centrifugal gain is the plant's c/J_p = 0.018/0.0219.
  const auto plant = config::load_plant(kConfigDir + "/plant/nonlinear.pbtxt");
  auto controller = make_controller(
      load_controller_config(kConfigDir + "/controllers/cascade.pbtxt"), kConfigDir);
  ExperimentConfig cfg;
  cfg.seed = 25;
  cfg.pitch_range_rad = 0.8;
  const IdData d = generate_experiment(plant.model, *controller, cfg);
  const SysidResult r = identify(d, declared_model("nonlinear", kConfigDir));
  for (const auto& s : r.steps)
    ADD_FAILURE() << "spurious " << s.effect.name << " " << s.effect.axis;
  bool found = false;
  for (const auto& e : r.corrected.effects) {
    if (e.name != "centrifugal") continue;
    found = true;
    EXPECT_NEAR(e.params.at("centrifugal_gain"), 0.018 / 0.0219, 0.2 * 0.018 / 0.0219);
  }
  EXPECT_TRUE(found);
  EXPECT_LT(r.final.sim_nrmse.pitch, 0.06);
}

TEST(SysidSelection, RealAeroFinalModelBeatsTheRefittedDeclaredModel) {
  const std::string path = std::string(AERO_DATA_DIR) + "/real-aero/model_verification.csv";
  const IdData d = load_id_csv(path);
  ASSERT_EQ(d.size(), 17501u);
  const DeclaredModel linear = declared_model("linear", kConfigDir);
  // Defaults: the held-out free-run error over both axes goes down.
  const SysidResult def = identify(d, linear);
  EXPECT_LT(total(def.final.sim_nrmse), total(def.baseline.sim_nrmse));
  // This record is slow (pitch period 4.5 s, accelerations ~0.3 rad/s² against 3 mrad
  // encoder steps): a 0.4 s window gives the derivatives 4× less noise (docs/SYSID.md).
  SysidOptions slow;
  slow.smooth_window_s = 0.4;
  const SysidResult r = identify(d, linear, slow);
  std::printf("real AERO: baseline sim NRMSE %.3f/%.3f -> final %.3f/%.3f (%zu effects, %.2f s)\n",
              r.baseline.sim_nrmse.pitch, r.baseline.sim_nrmse.yaw, r.final.sim_nrmse.pitch,
              r.final.sim_nrmse.yaw, r.steps.size(), r.seconds);
  ASSERT_GE(r.steps.size(), 2u);
  // The yaw stops dead at t = 29.5 s while still turning: dry friction, found first; then the
  // pitch sinks while the yaw spins fast (t = 21-26 s): the centrifugal moment.
  EXPECT_EQ(r.steps[0].effect.name, "coulomb_friction");
  EXPECT_EQ(r.steps[0].effect.axis, "yaw");
  EXPECT_EQ(r.steps[1].effect.name, "centrifugal");
  EXPECT_LT(r.final.sim_nrmse.pitch, r.baseline.sim_nrmse.pitch);
  EXPECT_LT(r.final.sim_nrmse.yaw, r.baseline.sim_nrmse.yaw);
  // Quanser's own parameters (Eq. 156-157 as given) are far off on this other unit.
  ASSERT_TRUE(r.as_given_sim_nrmse.has_value());
  EXPECT_GT(total(*r.as_given_sim_nrmse), total(r.final.sim_nrmse));
  // The corrected model, written and declared again, is a fixed point: nothing to add, the
  // same held-out error.
  const std::string file = ::testing::TempDir() + "sysid_real_corrected.pbtxt";
  std::ofstream(file) << plant_pbtxt(r.corrected, "identified", "test", true);
  const SysidResult again = identify(d, declared_model(file, kConfigDir), slow);
  EXPECT_TRUE(again.steps.empty());
  EXPECT_NEAR(again.baseline.sim_nrmse.pitch, r.final.sim_nrmse.pitch, 0.01);
  EXPECT_NEAR(again.baseline.sim_nrmse.yaw, r.final.sim_nrmse.yaw, 0.01);
}

}  // namespace
}  // namespace aero::sysid
