// Bumpless transfer: every ordered pair (A, B) of {cascade, lqr, mpc, mrac}
// in a hover at pitch 20° on the nonlinear model. A is in charge until the hover has
// settled, B computes in shadow with the applied input; then B takes charge. Asserted:
//   - the voltage changes by less than 0.5 V in the first period after the swap;
//   - the tracking error after the swap shows no transient beyond what B alone has: over
//     the 4 s after the swap, max |e| ≤ max(|e| at the swap, max |e| of B in charge all
//     along over the same window) + 0.05°, on both axes;
//   - the voltages move by less than 0.5 V per period over that window (no kick later, e.g.
//     when the MPC's next sample comes or MRAC resumes adapting).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "aero/config/controller_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/model/plant_simulator.h"
#include "aero/sim/closed_loop.h"

namespace aero {
namespace {

const std::string kConfig = AERO_CONFIG_DIR;
const std::vector<std::string> kControllers = {"cascade", "lqr", "mpc", "mrac"};
constexpr double kPeriodS = 0.002;
constexpr std::uint64_t kSwapK = 5000;  // 10 s: the hover has settled
constexpr std::uint64_t kAfter = 2000;  // 4 s observed after the swap
const Reference kHover{deg_to_rad(20.0), 0.0};

std::unique_ptr<Controller> make(const std::string& name) {
  return make_controller(load_controller_config(kConfig + "/controllers/" + name + ".pbtxt"),
                         kConfig);
}

ControlInput input(std::uint64_t k, const StateVector& x, const InputVector& applied) {
  ControlInput in;
  in.k = k;
  in.period_s = kPeriodS;
  in.x = x;
  in.reference = kHover;
  in.applied = applied;
  return in;
}

struct Window {
  double max_pitch_err_rad = 0.0, max_yaw_err_rad = 0.0;
  double first_du_v = 0.0;  // the change of the voltage in the first period
  double max_du_v = 0.0;    // largest change of the voltage from one period to the next
};

// B in charge from (x, applied) at k_from for kAfter periods.
Window run_after(Controller& b, const PlantSimulator& sim, std::uint64_t k_from, StateVector x,
                 InputVector applied) {
  Window w;
  for (std::uint64_t k = k_from; k < k_from + kAfter; ++k) {
    w.max_pitch_err_rad = std::max(w.max_pitch_err_rad, std::abs(kHover.pitch_rad - x[kPitch]));
    w.max_yaw_err_rad = std::max(w.max_yaw_err_rad, std::abs(kHover.yaw_rad - x[kYaw]));
    const InputVector u = b.step(input(k, x, applied)).u;
    const double du = (u - applied).cwiseAbs().maxCoeff();
    if (k == k_from) w.first_du_v = du;
    w.max_du_v = std::max(w.max_du_v, du);
    x = sim.advance_body(x, u);
    applied = u;
  }
  return w;
}

TEST(Bumpless, EveryOrderedPairSwapsInAHoverAtPitch20WithoutABump) {
  const auto plant = config::load_plant(kConfig + "/plant/nonlinear.pbtxt");
  const PlantSimulator sim(plant.model, kPeriodS);

  // B in charge all along: its own error over the window after the swap time.
  std::map<std::string, Window> alone;
  for (const std::string& b : kControllers) {
    auto c = make(b);
    StateVector x = StateVector::Zero();
    InputVector applied = InputVector::Zero();
    for (std::uint64_t k = 0; k < kSwapK; ++k) {
      applied = c->step(input(k, x, applied)).u;
      x = sim.advance_body(x, applied);
    }
    alone[b] = run_after(*c, sim, kSwapK, x, applied);
  }

  const double tol_rad = deg_to_rad(0.05);
  std::printf("%-8s -> %-8s  bump [V]  max|e_p| after [deg] (at swap, B alone)  max dV [V]\n", "A",
              "B");
  for (const std::string& a : kControllers) {
    // A in charge, every other controller in shadow on the same measured loop.
    auto in_charge = make(a);
    std::map<std::string, std::unique_ptr<Controller>> shadows;
    for (const std::string& b : kControllers) {
      if (b != a) shadows[b] = make(b);
    }
    StateVector x = StateVector::Zero();
    InputVector applied = InputVector::Zero();
    for (std::uint64_t k = 0; k < kSwapK; ++k) {
      const ControlInput in = input(k, x, applied);
      const InputVector u = in_charge->step(in).u;
      for (auto& [name, s] : shadows) s->step(in);
      x = sim.advance_body(x, u);
      applied = u;
    }
    const double e_pitch_at_swap = std::abs(kHover.pitch_rad - x[kPitch]);
    const double e_yaw_at_swap = std::abs(kHover.yaw_rad - x[kYaw]);
    ASSERT_LT(e_pitch_at_swap, deg_to_rad(2.0)) << a << " has not settled the hover";
    for (auto& [b, shadow] : shadows) {
      const Window w = run_after(*shadow, sim, kSwapK, x, applied);
      const double bump = w.first_du_v;
      const Window& ref = alone.at(b);
      std::printf("%-8s -> %-8s  %.4f    %.3f (%.3f, %.3f)  %.3f\n", a.c_str(), b.c_str(), bump,
                  rad_to_deg(w.max_pitch_err_rad), rad_to_deg(e_pitch_at_swap),
                  rad_to_deg(ref.max_pitch_err_rad), w.max_du_v);
      EXPECT_LT(bump, 0.5) << a << " -> " << b;
      EXPECT_LE(w.max_pitch_err_rad, std::max(e_pitch_at_swap, ref.max_pitch_err_rad) + tol_rad)
          << a << " -> " << b << ": pitch transient after the swap";
      EXPECT_LE(w.max_yaw_err_rad, std::max(e_yaw_at_swap, ref.max_yaw_err_rad) + tol_rad)
          << a << " -> " << b << ": yaw transient after the swap";
      EXPECT_LT(w.max_du_v, 0.5) << a << " -> " << b << ": a kick after the swap";
    }
  }
}

}  // namespace
}  // namespace aero
