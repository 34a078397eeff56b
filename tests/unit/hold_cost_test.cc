// What the hold limit costs on the rig (docs/DESIGN.md, "What the hold limit costs"): in real
// time, when nobody is to blame, the plant applies the last applied command again for up to
// 20 ms. Here, in-process on the nonlinear model, Test 1 with 20 ms holds against the same run
// without: the index and how far the body strays. Two kinds of moment: a stall every 0.5 s
// (the VM's stalls come at no particular moment), and the worst there is, each set-point step
// (the command held is the one from before the step). And two kinds of controller: one told
// the held input (`applied`), as on the loop, whose bumpless tracking then treats the hold as
// another's command and back-calculates onto it; and one told its own output was applied, so
// that what remains is the hold alone: a response 20 ms late.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "aero/config/controller_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/estimation/estimator.h"
#include "aero/estimation/sensor_model.h"
#include "aero/sim/closed_loop.h"

namespace aero {
namespace {

const std::string kConfig = AERO_CONFIG_DIR;
constexpr std::uint64_t kHoldPeriods = 10;  // 20 ms at 500 Hz: the default hold limit
const std::vector<std::string> kControllers = {"cascade", "lqr", "mpc", "mrac"};

enum class Told { kHeldInput, kItsOwn };

// The controller's output, but from each start on the last applied command for kHoldPeriods.
class Held final : public Controller {
 public:
  Held(std::unique_ptr<Controller> inner, std::set<std::uint64_t> starts, Told told)
      : inner_(std::move(inner)), starts_(std::move(starts)), told_(told) {}
  ControlOutput step(const ControlInput& given) override {
    ControlInput in = given;
    // Told its own: what it computed last is what it is told was applied.
    if (told_ == Told::kItsOwn && in.k > 0 && in.k <= until_) in.applied = own_;
    const ControlOutput out = inner_->step(in);
    own_ = out.u;
    if (starts_.count(in.k)) until_ = in.k + kHoldPeriods;
    if (in.k > 0 && in.k < until_) return {given.applied, ControlStatus::kOk};
    return out;
  }
  void reset() override { inner_->reset(); }
  std::string algorithm() const override { return inner_->algorithm(); }

 private:
  std::unique_ptr<Controller> inner_;
  std::set<std::uint64_t> starts_;
  Told told_;
  std::uint64_t until_ = 0;
  InputVector own_ = InputVector::Zero();
};

struct Cost {
  double pi_ratio = 0.0, max_pitch_deg = 0.0, max_yaw_deg = 0.0;
  std::size_t holds = 0;
};

enum class When { kEveryHalfSecond, kAtEveryStep };

Cost cost_of_holds(const std::string& name, When when, Told told) {
  const auto plant = config::load_plant(kConfig + "/plant/nonlinear.pbtxt");
  const Scenario test1 = config::load_scenario(kConfig + "/scenarios/test1.pbtxt");
  const PlantSimulator sim(plant.model, test1.period_s);
  const auto make = [&] {
    return make_controller(load_controller_config(kConfig + "/controllers/" + name + ".pbtxt"),
                           kConfig);
  };
  std::set<std::uint64_t> starts;
  if (when == When::kAtEveryStep) {
    for (const auto& s : test1.schedule.steps()) starts.insert(s.t_from_ns / test1.period_ns());
  } else {
    for (std::uint64_t k = 125; k < test1.steps(); k += 250) starts.insert(k);
  }
  ClosedLoopOptions options;
  options.keep_trace = true;
  IdealSensors s1, s2;
  PassthroughEstimator e1, e2;
  auto plain = make();
  Held held(make(), starts, told);
  const ClosedLoopResult a = run_closed_loop(test1, sim, s1, e1, *plain, options);
  const ClosedLoopResult b = run_closed_loop(test1, sim, s2, e2, held, options);
  Cost c;
  c.holds = starts.size();
  c.pi_ratio = b.performance_index / a.performance_index;
  for (std::size_t i = 0; i < a.trace.size() && i < b.trace.size(); ++i) {
    const StateVector d = b.trace[i].x_true - a.trace[i].x_true;
    c.max_pitch_deg = std::max(c.max_pitch_deg, rad_to_deg(std::abs(d[kPitch])));
    c.max_yaw_deg = std::max(c.max_yaw_deg, rad_to_deg(std::abs(d[kYaw])));
  }
  std::printf(
      "%-8s %3zu holds of 20 ms %-17s %-14s PI x%.4f, the body at most %.2f deg pitch, "
      "%.2f deg yaw from the run without\n",
      name.c_str(), c.holds, when == When::kAtEveryStep ? "at every step," : "every 0.5 s,",
      told == Told::kHeldInput ? "told the hold:" : "not told:", c.pi_ratio, c.max_pitch_deg,
      c.max_yaw_deg);
  return c;
}

TEST(HoldCost, AStallEveryHalfSecondCostsTheIndexNothingMeasurable) {
  for (const auto& name : kControllers) {
    const Cost c = cost_of_holds(name, When::kEveryHalfSecond, Told::kHeldInput);
    EXPECT_EQ(c.holds, 160u);
    EXPECT_NEAR(c.pi_ratio, 1.0, 0.005) << name;
    EXPECT_LT(c.max_pitch_deg, 2.0) << name;
    EXPECT_LT(c.max_yaw_deg, 2.0) << name;
  }
}

// The worst moment: the hold alone is a response 20 ms late at each of the 11 steps.
TEST(HoldCost, AtEveryStepTheHoldAloneDelaysTheResponseAndCostsAFewPercent) {
  for (const auto& name : kControllers) {
    const Cost c = cost_of_holds(name, When::kAtEveryStep, Told::kItsOwn);
    EXPECT_EQ(c.holds, 11u);
    EXPECT_GT(c.pi_ratio, 1.0) << name << ": a late response cannot help";
    EXPECT_LT(c.pi_ratio, 1.05) << name;
    EXPECT_LT(c.max_pitch_deg, 3.0) << name;
    EXPECT_LT(c.max_yaw_deg, 4.0) << name;
  }
}

// On the loop the controller is told the held input and tracks it as another's command (the
// back-calculation that makes a swap bumpless): at a step its integrators take the held
// command as their starting point. That costs more than the hold itself, for LQR far more.
TEST(HoldCost, AtEveryStepTrackingTheHeldCommandCostsMoreThanTheHoldItself) {
  for (const auto& name : kControllers) {
    const Cost told = cost_of_holds(name, When::kAtEveryStep, Told::kHeldInput);
    const Cost alone = cost_of_holds(name, When::kAtEveryStep, Told::kItsOwn);
    EXPECT_GE(told.pi_ratio, alone.pi_ratio - 1e-3) << name;
    EXPECT_LT(told.pi_ratio, 2.5) << name;
  }
}

}  // namespace
}  // namespace aero
