#pragma once
// Synthetic open-loop records from the grey-box model, like the AERO's own test records:
// voltage steps on both motors (random levels and holds, rests at 0 V), encoder
// quantisation, rotor speeds when asked. For the tests (one undeclared effect each) and
// `tools/aero bench`.
#include <cstdint>
#include <functional>

#include "aero/sysid/greybox.h"
#include "aero/sysid/record.h"

namespace aero::sysid {

struct OpenLoopConfig {
  double duration_s = 120.0;
  double period_s = 0.002;
  int pitch_counts_per_rev = 2048, yaw_counts_per_rev = 4096;  // 0: not quantised
  double v0_min_v = -6.0, v0_max_v = 16.0, v1_max_abs_v = 16.0;
  double hold_min_s = 1.5, hold_max_s = 5.0;
  double rest_share = 0.25;  // share of holds at 0 V on both motors
  bool rotor_speeds = false;
  // Extra moment outside the model [N m] (pitch, yaw) as a function of t and the state.
  std::function<Eigen::Vector2d(double, const GreyState&)> extra_moment_n_m;
  // A change of the plant at change_t_s (e.g. a mass added): `changed` from then on.
  double change_t_s = -1.0;
  GreyBoxParams changed;
  std::uint64_t seed = 7;
};

Record generate_open_loop(const GreyBoxParams& truth, const OpenLoopConfig& config);

}  // namespace aero::sysid
