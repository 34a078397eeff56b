#pragma once
// How far a controller's commands were from the input the plant applied (shadow scoring),
// over the periods it was compared in (those it was not in charge of):
//
//   rms_v = sqrt( (1/N) Σ_k |u_cmd(k) − u_applied(k)|² / 2 )   [V]
//
// |·|² / 2 is the mean over the two motors, so rms_v is a per-motor voltage. max_v is the
// largest single-motor difference |u_cmd,i(k) − u_applied,i(k)|. A non-finite command (a
// controller that failed) is not compared: it would make every later number NaN.
// One definition for the recorder's summary (RunScorer) and the live view (LiveScores).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

#include "aero/model/types.h"

namespace aero {

class CommandDifference {
 public:
  void add(const InputVector& command_v, const InputVector& applied_v) {
    const InputVector d = command_v - applied_v;
    const double largest = d.cwiseAbs().maxCoeff();
    if (!std::isfinite(largest)) return;
    sum_sq_v2_ += d.squaredNorm() / 2.0;
    max_v_ = std::max(max_v_, largest);
    ++compared_;
  }
  std::uint64_t compared() const { return compared_; }
  // None before the first comparison: a number that cannot be computed is not 0.
  std::optional<double> rms_v() const {
    if (compared_ == 0) return std::nullopt;
    return std::sqrt(sum_sq_v2_ / static_cast<double>(compared_));
  }
  double max_v() const { return max_v_; }

 private:
  double sum_sq_v2_ = 0.0;
  double max_v_ = 0.0;
  std::uint64_t compared_ = 0;
};

}  // namespace aero
