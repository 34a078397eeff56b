#pragma once
// What the tuner may move in each controller family, over which range, and how each value is
// read from and written to the tuning (its ControllerConfig). What it never moves is as much
// a decision: the voltage limits, the MPC's constraints (u, Δu, the constrained samples), its
// sample time, the design model, the feed-forward model.
#include <functional>
#include <string>
#include <vector>

#include "aero/config/aero_config.pb.h"

namespace aero::tuner {

struct TunedParameter {
  std::string name;  // the field as the file spells it: "lqr.q_diag[0]"
  double lo = 0.0, hi = 1.0;
  bool log_scale = false;  // searched in log(value): lo > 0
  bool integer = false;
  std::function<double(const config::ControllerConfig&)> get;
  std::function<void(config::ControllerConfig&, double)> set;
};

// The parameters of the tuning's algorithm (cascade, lqr, mpc, mrac), ranges around the given
// tuning's values. Throws std::invalid_argument for another algorithm.
std::vector<TunedParameter> parameter_space(const config::ControllerConfig& tuning);

// Value ↔ position in [0, 1] of its range (log or linear; integers rounded).
double to_unit(const TunedParameter& p, double value);
double from_unit(const TunedParameter& p, double unit);

}  // namespace aero::tuner
