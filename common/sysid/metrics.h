#pragma once
// How well a model predicts a record, beside the trivial predictors (hold, constant velocity):
// free-run and k-step NRMSE, per transient window; where a record's estimation part ends; a
// change of the plant within a record; what a model leaves unexplained.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "aero/model/plant_params.h"
#include "aero/sysid/record.h"

namespace aero::sysid {

inline constexpr double kNotComputed = std::numeric_limits<double>::quiet_NaN();

struct AxisScore {
  double pitch = kNotComputed, yaw = kNotComputed;  // NaN: not logged / not computable
  // The mean of the axes that could be computed (NaN when none).
  double mean() const;
};

enum class Predictor { kModel, kHold, kConstantVelocity };

// Free-run NRMSE over [start, end): ‖y − ŷ‖/‖y − mean y‖, from the measured state at start.
// model is used for kModel only.
AxisScore free_run_nrmse(const Record& r, std::size_t start, std::size_t end, Predictor kind,
                         const PlantParams* model);
// k-step NRMSE at horizon h: predictions from the measured state at starts every `every_s` in
// [start, end − h]; ‖y(t0+h) − ŷ(t0+h)‖ / ‖Δy − mean Δy‖ with Δy = y(t0+h) − y(t0): the share
// of the motion over h the predictor misses (hold scores about 1).
AxisScore k_step_nrmse(const Record& r, std::size_t start, std::size_t end, double horizon_s,
                       double every_s, Predictor kind, const PlantParams* model);
// The k-step residual series y(t0+h) − ŷ(t0+h) of a model with its start times.
struct KStepResidual {
  std::vector<double> t0_s, e[2];
};
KStepResidual k_step_residual(const Record& r, double horizon_s, double every_s,
                              const PlantParams& model);

// Transient segments: from each input change (> 0.5 V) to the next (or the end).
struct Segment {
  std::size_t begin = 0, end = 0;
};
std::vector<Segment> transient_segments(const Record& r);

// The transient of a closed-loop step run: from the first input change to `length_s` after it
// (the step and the seconds after it); empty when the record has no input change.
Segment step_window(const Record& r, double length_s);

// Where the estimation part of a record ends: the requested fraction of its time, moved back
// when the validation part would hold no excitation (no input change and less than 10 encoder
// counts of motion on every logged axis) to the latest point that leaves it some (a
// coast-down's end), at most to the last input change; or forward when the estimation part
// would hold no input change.
struct Split {
  std::size_t index = 0;
  std::string why;
};
Split validation_split(const Record& r, double fraction);

// A change of the plant within a record: a step in the mean square of the k-step residual
// (likelihood ratio of one variance against two, thinned by the horizons' overlap).
struct PlantChange {
  bool detected = false;
  std::string axis;
  double t_s = kNotComputed, statistic = 0.0, mean_before = 0.0, mean_after = 0.0;
};
PlantChange detect_plant_change(const KStepResidual& res, double horizon_s, double every_s);

// What a model leaves on one axis of one record (its 0.5 s k-step residual).
struct Unexplained {
  std::string record, axis;
  double nrmse = 0.0;  // of the k-step residual against the motion over the horizon
  std::string signal;  // the signal it correlates with most ("" none beyond the bound)
  double correlation = 0.0, lag_s = 0.0, bound99 = 0.0;
  std::vector<std::pair<double, double>> windows_s;  // where |e| is largest
  std::string text;
};
// Empty when the residual is below `threshold` of the motion.
std::vector<Unexplained> unexplained(const Record& r, const PlantParams& model, double threshold);

std::string fmt(double v);  // 3 significant digits, "n/a" when not finite

}  // namespace aero::sysid
