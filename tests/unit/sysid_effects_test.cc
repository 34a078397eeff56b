// Identification finds the one effect the declared model lacks (issue 6): for every
// candidate of the library, closed-loop data from the project's simulator (cascade P-PI of
// deploy/config, PRBS dither, 2048/4096-count encoders, random disturbance moment, 90 s) with
// that effect added to Eq. 158; the tool, told only "linear", must name the effect and its
// axis, estimate its parameter within 20% and lower the held-out error.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "aero/config/plant_loader.h"
#include "aero/config/controller_loader.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/identify.h"

namespace aero::sysid {
namespace {

const std::string kConfigDir = AERO_CONFIG_DIR;

// The truth: the design model of Eq. 158 plus the given effects.
IdentifiedParams truth_with(std::vector<EffectTerm> effects) {
  const auto lp = config::load_plant(kConfigDir + "/plant/linear.pbtxt");
  IdentifiedParams p;
  p.a = *lp.a;
  p.b = *lp.b;
  p.effects = std::move(effects);
  return p;
}

IdData experiment(const IdentifiedParams& truth, ExperimentConfig cfg = {},
                  bool open_loop_pitch = false) {
  if (open_loop_pitch) {
    ExcitationController excitation({});
    return generate_experiment(truth, excitation, cfg);
  }
  auto controller = make_controller(
      load_controller_config(kConfigDir + "/controllers/cascade.pbtxt"), kConfigDir);
  return generate_experiment(truth, *controller, cfg);
}

SysidResult run(const IdData& data) {
  DeclaredModel declared;  // "linear": Eq. 156's structure, nothing else
  return identify(data, declared);
}

void print(const std::string& what, const SysidResult& r) {
  std::printf("[%s] %.2f s; baseline sim %.3f/%.3f pred %.3f/%.3f\n", what.c_str(), r.seconds,
              r.baseline.sim_nrmse.pitch, r.baseline.sim_nrmse.yaw, r.baseline.pred_nrmse.pitch,
              r.baseline.pred_nrmse.yaw);
  for (const auto& s : r.steps) {
    std::printf("   + %s %s", s.effect.name.c_str(), s.effect.axis.c_str());
    for (const auto& [k, v] : s.effect.params) std::printf(" %s=%.4g", k.c_str(), v);
    std::printf(" expl %.3f p %.2g -> sim %.3f/%.3f pred %.3f/%.3f\n", s.score.explained, s.score.p,
                s.after.sim_nrmse.pitch, s.after.sim_nrmse.yaw, s.after.pred_nrmse.pitch,
                s.after.pred_nrmse.yaw);
  }
  if (!r.unexplained.empty()) std::printf("   unexplained: %s\n", r.unexplained.c_str());
  for (const auto& c : r.last_round) {
    if (c.p < 0.05) {
      std::printf("   (candidate %s %s expl %.3f p %.2g dBIC %.1f val %.3f)\n", c.effect.c_str(),
                  c.axis.c_str(), c.explained, c.p, c.delta_bic, c.val_change);
    }
  }
}

struct Case {
  const char* name;
  const char* axis;
  const char* param;
  double value;
  double pitch_range_rad = 0.8;  // setpoints uniform in ±this
  bool open_loop_pitch = false;  // ExcitationController instead of the cascade
  double duration_s = 90.0;
};

class FindsTheMissingEffect : public ::testing::TestWithParam<Case> {};

TEST_P(FindsTheMissingEffect, NamesItEstimatesItAndLowersTheHeldOutError) {
  const Case c = GetParam();
  const bool offset = std::string(c.name) == "sensor_offset";
  // A sensor offset is made where it happens, in the encoder, not in the dynamics.
  const IdentifiedParams truth =
      offset ? truth_with({}) : truth_with({{c.name, c.axis, {{c.param, c.value}}}});
  ExperimentConfig cfg;
  cfg.seed = 7;
  cfg.pitch_range_rad = c.pitch_range_rad;  // large: sin θ and cos θ differ from θ and 1
  if (offset) cfg.pitch_offset_rad = c.value;
  cfg.duration_s = c.duration_s;
  const SysidResult r = run(experiment(truth, cfg, c.open_loop_pitch));
  print(std::string(c.name) + "/" + c.axis, r);
  ASSERT_FALSE(r.steps.empty()) << "nothing found; " << r.unexplained;
  EXPECT_EQ(r.steps.front().effect.name, c.name);
  EXPECT_EQ(r.steps.front().effect.axis, c.axis);
  const double est = r.steps.front().effect.params.at(c.param);
  EXPECT_NEAR(est, c.value, 0.2 * std::abs(c.value)) << c.param;
  // The one effect explains the data: nothing spurious after it.
  EXPECT_EQ(r.steps.size(), 1u);
  const bool pitch_axis = std::string(c.axis) == "pitch";
  const bool yaw_axis = std::string(c.axis) == "yaw";
  const double before =
      (yaw_axis ? 0 : r.baseline.pred_nrmse.pitch) + (pitch_axis ? 0 : r.baseline.pred_nrmse.yaw);
  const double after =
      (yaw_axis ? 0 : r.final.pred_nrmse.pitch) + (pitch_axis ? 0 : r.final.pred_nrmse.yaw);
  EXPECT_LT(after, before);
  EXPECT_LE(r.final.sim_nrmse.pitch + r.final.sim_nrmse.yaw,
            r.baseline.sim_nrmse.pitch + r.baseline.sim_nrmse.yaw);
}

INSTANTIATE_TEST_SUITE_P(
    Library, FindsTheMissingEffect,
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

}  // namespace
}  // namespace aero::sysid
