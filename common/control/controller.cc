#include "aero/control/controller.h"

#include <cmath>

namespace aero {

ControlOutput finish_output(const InputVector& raw_u, double limit_v) {
  ControlOutput out;
  if (!raw_u.allFinite()) {
    out.u.setZero();
    out.status = ControlStatus::kInvalidInput;
    return out;
  }
  out.u = raw_u.cwiseMax(-limit_v).cwiseMin(limit_v);
  out.status = (out.u != raw_u) ? ControlStatus::kSaturated : ControlStatus::kOk;
  return out;
}

bool is_finite(const ControlInput& in) {
  return in.x.allFinite() && in.applied.allFinite() && std::isfinite(in.reference.pitch_rad) &&
         std::isfinite(in.reference.yaw_rad);
}

}  // namespace aero
