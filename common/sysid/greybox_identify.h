#pragma once
// Grey-box identification over several records of one rig (issue 14, docs/SYSID.md):
//   1. the declared model is the thesis' Eq. 18-19 (greybox.h), its values the priors;
//   2. the split of the primary record is chosen by excitation (validation_split);
//   3. every record is split once more by excitation (the primary one within its estimation
//      part): the selection fits see the first part only, and the second (validation) part
//      judges them, so the primary record's held-out part is never used to choose. The
//      declared structure is fitted (posterior mode, greybox_fit.h), then each library
//      effect (motor_lag, rotor_reaction, thrust_inflow per motor, input_delay per motor)
//      is tried, warm-started, and fitted to its optimum when promising (a delay by its
//      profile over a grid); of those whose BIC falls, whose validation cost of the angles
//      falls by at least min_validation_gain and whose values are physical, the one with the
//      lowest validation cost is added; repeat. The chosen structure is then fitted on all
//      estimation data;
//   4. per axis, the result is kept only where it is no worse on held-out data than the
//      declared model as given; an axis that is worse gets its own parameters as given and
//      the rest is refitted; if still worse, the model as given is kept (the report says why);
//   5. metrics (free run, k-step at several horizons, per transient segment) beside the
//      trivial predictors (hold, constant velocity) and the model as given; a change of the
//      plant within a record is looked for in the k-step residual; what the model leaves
//      is described (axis, signal, lag, times) as unexplained.
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "aero/sysid/greybox_fit.h"
#include "aero/sysid/record.h"

namespace aero::sysid {

inline constexpr double kNotComputed = std::numeric_limits<double>::quiet_NaN();

struct AxisScore {
  double pitch = kNotComputed, yaw = kNotComputed;  // NaN: not logged / not computable
};

enum class Predictor { kModel, kHold, kConstantVelocity };

// Free-run NRMSE over [start, end): ‖y − ŷ‖/‖y − mean y‖, from the measured state at start.
// model is used for kModel only.
AxisScore free_run_nrmse(const Record& r, std::size_t start, std::size_t end, Predictor kind,
                         const GreyBoxParams* model);
// k-step NRMSE at horizon h: predictions from the measured state at starts every `every_s`
// in [start, end − h]; ‖y(t0+h) − ŷ(t0+h)‖ / ‖Δy − mean Δy‖ with Δy = y(t0+h) − y(t0): the
// share of the motion over h the predictor misses (hold scores about 1).
AxisScore k_step_nrmse(const Record& r, std::size_t start, std::size_t end, double horizon_s,
                       double every_s, Predictor kind, const GreyBoxParams* model);
// The k-step residual series y(t0+h) − ŷ(t0+h) (model) with its start times.
struct KStepResidual {
  std::vector<double> t0_s, e[2];
};
KStepResidual k_step_residual(const Record& r, double horizon_s, double every_s,
                              const GreyBoxParams& model);

// Transient segments: from each input change (> 0.5 V) to the next (or the end).
struct Segment {
  std::size_t begin = 0, end = 0;
};
std::vector<Segment> transient_segments(const Record& r);

// Where the estimation part of a record ends: the requested fraction of its time, moved
// back to the last input change before it when the validation part would hold no
// excitation (no input change and less than 10 encoder counts of motion on every logged
// axis), or forward when the estimation part would hold no input change.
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

// What the model leaves on one axis of one record.
struct Unexplained {
  std::string record, axis;
  double nrmse = 0.0;  // of the k-step residual against the motion over the horizon
  std::string signal;  // the signal it correlates with most ("" none beyond the bound)
  double correlation = 0.0, lag_s = 0.0, bound99 = 0.0;
  std::vector<std::pair<double, double>> windows_s;  // where |e| is largest
  std::string text;
};

struct GreyOptions {
  double est_fraction = 0.6;
  FitOptions fit;
  double max_delay_s = 0.06;
  std::vector<double> horizons_s = {0.1, 0.5, 1.0, 2.0};
  double k_step_every_s = 0.1;
  int max_steps = 6;
  // Selection fits (the declared one, each candidate after screening) run until an LM step
  // gains < 0.01 in L or this many iterations: candidates are compared at their optimum.
  int selection_max_iterations = 30;
  // The selection's free runs: one RK4 step over up to this much time where the inputs are
  // constant (FitOptions::max_step_s); the final fit and the metrics use the model's 2 ms.
  double selection_step_s = 0.004;
  double min_validation_gain = 0.05;  // share of the validation cost an effect must remove
  double unexplained_nrmse = 0.05;    // k-step (0.5 s) residual share above which it is said
  std::function<void(const std::string&)> progress;
};

struct ParamReport {
  std::string name, unit, effect, source;
  double prior = 0.0, prior_sd = 0.0, value = 0.0, posterior_sd = 0.0;
  double phys_lo = 0.0, phys_hi = 0.0;
  bool plausible = true;   // inside the physical range
  bool identified = true;  // the data narrowed it (posterior σ < 0.7 prior σ)
};

struct EffectDecision {
  std::string effect;
  int round = 0;
  double est_cost = 0.0, val_cost = 0.0, delta_bic = 0.0;
  bool accepted = false;
  std::string why;
};

struct PredictorRow {
  std::string name;  // identified | as_given | hold | constant_velocity
  AxisScore free_run;
  std::vector<AxisScore> k_step;  // per horizon
};

struct SegmentRow {
  double t0_s = 0.0, t1_s = 0.0;
  bool held_out = false;
  std::vector<AxisScore> free_run;  // identified, as_given, hold, constant_velocity
};

struct RecordReport {
  std::string name;
  bool primary = false;
  std::vector<std::string> notes;
  std::size_t samples = 0;
  double period_s = 0.0, t_split_s = kNotComputed;
  std::string split_why;
  std::string grid[2];  // "2048 counts/rev", "not on a count grid", "not logged"
  HeldAxes held;
  std::vector<PredictorRow> rows;
  std::vector<SegmentRow> segments;
  PlantChange change;
  std::vector<std::string> verdicts;  // plain sentences (no better than extrapolating, …)
};

struct GreyResult {
  std::vector<RecordReport> records;
  std::vector<ParamReport> params;
  std::vector<EffectDecision> decisions;
  std::vector<std::string> effects;  // kept
  std::vector<Unexplained> unexplained;
  GreyBoxParams declared, identified, written;  // written: what model.pbtxt holds (final)
  bool kept_as_given = false;                   // the whole declared model as given
  bool axis_as_given[2] = {false, false};       // pitch, yaw: that axis's own parameters as given
  std::string kept_why;
  double est_cost_declared_fit = 0.0, est_cost = 0.0, val_cost = 0.0, val_cost_as_given = 0.0;
  std::vector<double> horizons_s;
  double seconds = 0.0;
};

// records[0] is the primary record (its split is the held-out claim); the others are
// fitted whole. Records with one angle missing and `held` unset get the held/free choice
// that fits the declared model better (said in their notes). Throws std::invalid_argument.
GreyResult identify_greybox(std::vector<Record>& records, const NonlinearParams& declared,
                            const GreyOptions& options);

}  // namespace aero::sysid
