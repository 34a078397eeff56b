#pragma once
// The plant's last line of defence between any controller and the motors: a non-finite
// command never reaches them (safe output 0 V) and every voltage is clamped to the limit.
#include <cmath>

#include "aero/model/types.h"

namespace aero {

struct GatedInput {
  InputVector u = InputVector::Zero();
  bool saturated = false;
  bool rejected = false;  // the command was non-finite: the safe output was applied
};

inline GatedInput gate_command(const InputVector& command, double limit_v) {
  GatedInput g;
  if (!command.allFinite()) {
    g.rejected = true;
    return g;
  }
  g.u = command.cwiseMax(-limit_v).cwiseMin(limit_v);
  g.saturated = (g.u != command);
  return g;
}

}  // namespace aero
