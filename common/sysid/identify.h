#pragma once
// Identification of the one model from records of one rig (docs/SYSID.md):
//   1. the declared model (a PlantConfig: the thesis' nonlinear model, a linear one, or an
//      identified model.pbtxt) gives the structure and the priors;
//   2. every open-loop record is split by excitation (validation_split): its estimation part
//      is fitted, its held-out part judges; a closed-loop record (feedback: its voltages change
//      every period) is fitted whole in runs of `closed_loop_horizon_s` from the measured state,
//      and judged by leaving it out;
//   3. the search adds parts of the model's library one at a time (search.h): a part must
//      lower BIC on the estimation data, lower the error on validation data its fit has not
//      seen by a margin, and have physical values;
//   4. the chosen structure is fitted on every record's estimation part (fit.h);
//   5. never worse than the model as given: the identified model is kept when the mean over
//      the records of both axes' held-out free-run NRMSE is no higher than the model as given
//      has (closed-loop records: their step window, from the fit without them);
//   6. metrics per record (free run, k-step at several horizons, per transient window, the
//      step window) beside the trivial predictors and the model as given; a change of the
//      plant within a record; what the model leaves (unexplained).
#include <functional>
#include <string>
#include <vector>

#include "aero/sysid/fit.h"
#include "aero/sysid/metrics.h"
#include "aero/sysid/record.h"

namespace aero::sysid {

enum class SearchStrategy {
  kAuto,           // free runs for a rigid body, the equation-error screen for a linear one
  kFreeRun,        // each candidate judged by free runs (output error)
  kEquationError,  // candidates screened by equation error, confirmed by free runs
};

struct SysidOptions {
  double est_fraction = 0.6;
  FitOptions fit;
  double max_delay_s = 0.06;
  std::vector<double> horizons_s = {0.1, 0.5, 1.0, 2.0};
  double k_step_every_s = 0.1;
  int max_steps = 6;
  // Selection fits run until an LM step gains < 0.01 in L or this many iterations: candidates
  // are compared at their optimum.
  int selection_max_iterations = 30;
  // The selection's free runs: one RK4 step over up to this much time where the inputs are
  // constant; the final fit and the metrics use the model's 2 ms.
  double selection_step_s = 0.002;
  double min_validation_gain = 0.05;  // share of the validation cost a part must remove
  double unexplained_nrmse = 0.05;    // k-step (0.5 s) residual share above which it is said
  double closed_loop_horizon_s = 5.0;
  double step_window_s = 5.0;  // a closed-loop record's transient: from its step, this long
  bool leave_one_out = true;   // refit without each closed-loop record and score it
  SearchStrategy search = SearchStrategy::kAuto;
  std::vector<std::string> library;  // candidate labels to try (empty: the whole library)
  std::function<void(const std::string&)> progress;
};

struct ParamReport {
  std::string name, unit, part, source;
  double prior = 0.0, prior_sd = 0.0, value = 0.0, posterior_sd = 0.0;
  double phys_lo = 0.0, phys_hi = 0.0;
  bool plausible = true;   // inside the physical range
  bool identified = true;  // the data narrowed it (posterior σ < 0.7 prior σ)
};

struct PartDecision {
  std::string part;
  int round = 0;
  double est_cost = 0.0, val_cost = 0.0, delta_bic = 0.0;
  bool accepted = false;
  std::string why;
};

struct PredictorRow {
  // identified | refitted (the declared structure fitted: the error before) | as_given |
  // final | left_out | hold | constant_velocity
  std::string name;
  AxisScore free_run;
  std::vector<AxisScore> k_step;  // per horizon
};

struct WindowRow {
  std::string what;  // "segment", "step", "held-out"
  double t0_s = 0.0, t1_s = 0.0;
  bool held_out = false;
  std::vector<std::pair<std::string, AxisScore>> free_run;  // per predictor
};

struct RecordReport {
  std::string name;
  bool primary = false, feedback = false;
  std::vector<std::string> notes;
  std::size_t samples = 0;
  double period_s = 0.0, t_split_s = kNotComputed;
  std::string split_why;
  std::string grid[2];  // "2048 counts/rev", "not on a count grid", "not logged"
  HeldAxes held;
  std::vector<PredictorRow> rows;  // over the held-out part (whole closed-loop records)
  std::vector<WindowRow> windows;  // transient windows, the step window
  PlantChange change;
  std::vector<std::string> verdicts;  // plain sentences (no better than extrapolating, …)
};

struct SysidResult {
  std::string declared_name;
  std::vector<RecordReport> records;
  std::vector<ParamReport> params;
  std::vector<PartDecision> decisions;
  std::vector<std::string> parts;  // added by the search
  std::vector<Unexplained> unexplained;
  PlantParams declared, identified, written;  // written: what model.pbtxt holds (final)
  PlantParams refitted;  // the declared structure, fitted on the same data: the error "before"
  bool kept_as_given = false;
  std::string kept_why;
  double guard_identified = kNotComputed, guard_as_given = kNotComputed;  // the means compared
  std::vector<double> horizons_s;
  std::string search;  // the strategy used
  double seconds = 0.0;
};

// records[0] is the primary record. Records with one angle missing and `held` unset get the
// held/free choice that fits the declared model better (said in their notes). Throws
// std::invalid_argument on records too short or no records.
SysidResult identify(std::vector<Record>& records, const PlantParams& declared,
                     const std::string& declared_name, const SysidOptions& options);

// Whether a record is a feedback run: its voltages change in more than one period in 20 once
// they have begun to (an open-loop record's step a handful of times).
bool is_feedback(const Record& r);

}  // namespace aero::sysid
