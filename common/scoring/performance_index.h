#pragma once
// Performance index of the thesis, Eq. 159:  PI = ∫₀^T (e_pitch² + e_yaw²) dt,
// e = command signal − plant output [rad], summed at the control period (rectangle rule,
// the value at t_k held over [t_k, t_k+1)).
#include "aero/model/types.h"

namespace aero {

class PerformanceIndex {
 public:
  void add(const Reference& ref, double pitch_rad, double yaw_rad, double period_s) {
    const double ep = ref.pitch_rad - pitch_rad;
    const double ey = ref.yaw_rad - yaw_rad;
    value_ += (ep * ep + ey * ey) * period_s;
    ++samples_;
  }
  double value() const { return value_; }
  long samples() const { return samples_; }

 private:
  double value_ = 0.0;
  long samples_ = 0;
};

}  // namespace aero
