// Every controller of deploy/config/controllers on the nonlinear model, in-process: Test 1
// is tracked without instability, within the ±60° stop, none more than 1.5x the best PI;
// shadow mode makes a swap bumpless; impossible tunings fail at start-up naming the pbtxt
// field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "aero/config/controller_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/text_proto.h"
#include "aero/control/mpc.h"
#include "aero/estimation/estimator.h"
#include "aero/estimation/sensor_model.h"
#include "aero/sim/closed_loop.h"

namespace aero {
namespace {

const std::string kConfig = AERO_CONFIG_DIR;
const std::vector<std::string> kControllers = {"cascade",
                                               "lqr",
                                               "mpc",
                                               "mrac",
                                               "mrac_mit",
                                               "mrac_normalized",
                                               "mrac_fixed",
                                               "lqr_self_tuning",
                                               "mpc_self_tuning"};

std::unique_ptr<Controller> make(const std::string& name, const std::string& dir = kConfig) {
  return make_controller(load_controller_config(dir + "/controllers/" + name + ".pbtxt"), dir);
}

TEST(ControllersClosedLoop, AllTrackTest1OnTheNonlinearModelWithin1_5xOfTheBest) {
  const auto plant = config::load_plant(kConfig + "/plant/nonlinear.pbtxt");
  const Scenario test1 = config::load_scenario(kConfig + "/scenarios/test1.pbtxt");
  const PlantSimulator sim(plant.model, test1.period_s);
  std::vector<double> pi;
  for (const std::string& name : kControllers) {
    auto controller = make(name);
    IdealSensors sensors;
    PassthroughEstimator estimator;
    ClosedLoopOptions options;
    options.keep_trace = true;
    const ClosedLoopResult r =
        run_closed_loop(test1, sim, sensors, estimator, *controller, options);
    std::printf("%-16s PI %.3f  max |pitch| %.1f deg  saturated %.1f %%\n", name.c_str(),
                r.performance_index, rad_to_deg(r.max_abs_pitch_rad),
                100.0 * r.saturated_steps / r.steps);
    ASSERT_TRUE(std::isfinite(r.performance_index)) << name;
    EXPECT_LT(rad_to_deg(r.max_abs_pitch_rad), 59.0) << name << " hit the mechanical stop";
    // Tracking, not only boundedness: the last 2 s of each hold are within 3° (the error
    // before the next step).
    for (const auto& s : r.trace) {
      const double t = s.t_s;
      const bool settled = (t > 13 && t < 15) || (t > 23 && t < 25) || (t > 38 && t < 40) ||
                           (t > 48 && t < 50) || (t > 68 && t < 70);
      if (!settled) continue;
      ASSERT_LT(std::abs(s.reference.pitch_rad - s.x_true[kPitch]), deg_to_rad(3))
          << name << " t " << t;
      ASSERT_LT(std::abs(s.reference.yaw_rad - s.x_true[kYaw]), deg_to_rad(3))
          << name << " t " << t;
    }
    pi.push_back(r.performance_index);
  }
  const double best = *std::min_element(pi.begin(), pi.end());
  for (std::size_t i = 0; i < pi.size(); ++i) {
    EXPECT_LE(pi[i], 1.5 * best) << kControllers[i] << " PI " << pi[i] << ", best " << best;
  }
}

// Cascade in charge until 12 s (pitch held at 20°), the candidate in shadow fed with what
// was applied; then the candidate takes charge. Its first output must continue the applied
// voltages, where a controller without tracking jumps.
TEST(ControllersClosedLoop, ShadowTrackingMakesTheSwapBumpless) {
  const auto plant = config::load_plant(kConfig + "/plant/nonlinear.pbtxt");
  const PlantSimulator sim(plant.model, 0.002, 2);
  const Scenario test1 = config::load_scenario(kConfig + "/scenarios/test1.pbtxt");
  const std::uint64_t swap_k = 6000;
  for (const std::string& name : kControllers) {
    if (name == "cascade") continue;
    auto cascade = make("cascade");
    auto candidate = make(name);
    StateVector x = StateVector::Zero();
    InputVector applied = InputVector::Zero();
    double bump = 0.0;
    for (std::uint64_t k = 0; k < swap_k + 1000; ++k) {  // 14 s: before the 15 s step
      ControlInput in;
      in.k = k;
      in.x = x;
      in.reference = test1.schedule.at(static_cast<std::int64_t>(k) * test1.period_ns());
      in.applied = applied;
      const InputVector u_cascade = cascade->step(in).u;
      const InputVector u_candidate = candidate->step(in).u;
      const InputVector u = k < swap_k ? u_cascade : u_candidate;
      if (k == swap_k) bump = (u - applied).cwiseAbs().maxCoeff();
      x = sim.advance_body(x, u);
      applied = u;
    }
    std::printf("%-16s swap bump %.3f V\n", name.c_str(), bump);
    EXPECT_LT(bump, 0.5) << name;
    // After the swap it keeps holding the command.
    EXPECT_LT(std::abs(x[kPitch] - deg_to_rad(20)), deg_to_rad(3)) << name;
  }
}

class BadTuning : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() / ("aero_bad_tuning_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_ / "controllers");
    std::filesystem::create_directories(dir_ / "plant");
    std::filesystem::copy_file(kConfig + "/plant/linear.pbtxt", dir_ / "plant/linear.pbtxt");
    std::filesystem::copy_file(kConfig + "/plant/nonlinear.pbtxt", dir_ / "plant/nonlinear.pbtxt");
    // The design model without any yaw authority: (A, B) uncontrollable.
    std::ofstream(dir_ / "plant/no_yaw.pbtxt")
        << "name: \"no_yaw\"\nlinear {\n a { rows: 4 cols: 4 data: [0,0,1,0, 0,0,0,1, "
           "-1.45,0,-0.18,0, 0,0,0,-0.2] }\n b { rows: 4 cols: 2 data: [0,0, 0,0, 0.05,0.05, "
           "0,0] }\n}\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Writes controllers/NAME.pbtxt from the deployed one with `from` replaced by `to`, builds
  // it, and returns the error message.
  std::string error_of(const std::string& name, const std::string& from, const std::string& to) {
    std::string text = config::read_file(kConfig + "/controllers/" + name + ".pbtxt");
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at == std::string::npos) return "";
    text.replace(at, from.size(), to);
    std::ofstream(dir_ / "controllers" / (name + ".pbtxt")) << text;
    try {
      make(name, dir_.string());
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "no error";
  }

  std::filesystem::path dir_;
};

TEST_F(BadTuning, ImpossibleDesignsFailAtStartUpNamingTheField) {
  const auto check = [](const std::string& msg, const std::string& field) {
    EXPECT_NE(msg.find("field '" + field + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(".pbtxt:"), std::string::npos) << msg;  // file:line
  };
  check(error_of("lqr", "r_diag: [0.01, 0.01]", "r_diag: [0.01, -1]"), "lqr.r_diag[1]");
  check(error_of("lqr", "plant/linear.pbtxt", "plant/no_yaw.pbtxt"), "lqr.design_model");
  check(error_of("mpc", "laguerre_a: [0.85, 0.85]", "laguerre_a: [0.85, 1.0]"),
        "mpc.laguerre_a[1]");
  check(error_of("mpc", "du_max_v: 12", "du_max_v: -1"), "mpc.du_max_v");
  check(error_of("mpc", "u_min_v: -24", "u_min_v: 30"), "mpc.u_min_v");
  check(error_of("mpc", "plant/linear.pbtxt", "plant/no_yaw.pbtxt"), "mpc.design_model");
  check(error_of("mrac_normalized", "alpha: 1.0", "alpha: 0.0"), "mrac.pitch.alpha");
}

TEST(ControllersClosedLoop, MpcQpIsCheapOnTest1) {
  const auto plant = config::load_plant(kConfig + "/plant/nonlinear.pbtxt");
  const Scenario test1 = config::load_scenario(kConfig + "/scenarios/test1.pbtxt");
  const PlantSimulator sim(plant.model, 0.002, 2);
  auto controller = make("mpc");
  auto* mpc = dynamic_cast<MpcController*>(controller.get());
  ASSERT_NE(mpc, nullptr);
  StateVector x = StateVector::Zero();
  InputVector applied = InputVector::Zero();
  int max_iterations = 0, constrained = 0;
  for (std::uint64_t k = 0; k < test1.steps(); ++k) {
    ControlInput in;
    in.k = k;
    in.x = x;
    in.reference = test1.schedule.at(static_cast<std::int64_t>(k) * test1.period_ns());
    in.applied = applied;
    applied = controller->step(in).u;
    if (k % 10 == 0) {
      max_iterations = std::max(max_iterations, mpc->last_qp_iterations());
      constrained += mpc->last_qp_status() != QpStatus::kUnconstrained;
      EXPECT_NE(mpc->last_qp_status(), QpStatus::kIterationLimit) << "k " << k;
    }
    x = sim.advance_body(x, applied);
  }
  std::printf("mpc: %d of %llu samples constrained, max %d active-set iterations\n", constrained,
              static_cast<unsigned long long>(test1.steps() / 10), max_iterations);
  EXPECT_GT(constrained, 0);
  EXPECT_LE(max_iterations, 40);
}

}  // namespace
}  // namespace aero
