#pragma once
// The offline tuner (`tools/aero tune`, docs/CONTROLLERS.md "The tuner"): a controller
// family's weights searched (search.h) over a set of cases for the lowest worst ratio of its
// index to each case's bound, every candidate through the design's own checks first.
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "aero/tuner/cases.h"
#include "aero/tuner/parameter_space.h"
#include "aero/tuner/search.h"

namespace aero::tuner {

enum class Objective {
  kMaxRatio,  // the worst PI / bound over the cases
  kSumRatio,  // Σ PI / bound over the cases
};

struct TuneCase {
  LoadedCase loaded;
  double bound = std::numeric_limits<double>::quiet_NaN();  // the ratio's denominator
  bool bound_converged = false;
  bool bound_exact = false;  // the bound's problem is convex
  std::string anchor;        // the run it was anchored on
  double bound_relative_gap = 0.0;
  bool tuned_on = true;  // in the objective; false: only reported
};

struct CaseScore {
  double pi = std::numeric_limits<double>::quiet_NaN();
  double ratio = std::numeric_limits<double>::quiet_NaN();
  double max_abs_pitch_deg = std::numeric_limits<double>::quiet_NaN();
};

struct Evaluation {
  double objective = std::numeric_limits<double>::infinity();
  std::string rejected;          // why the candidate is refused, "" when it is not
  std::vector<CaseScore> cases;  // one per TuneCase
  std::string check;             // what the design check measured
};

// The design's own checks, beyond what building it already checks (make_controller refuses an
// impossible tuning): LQR: the nominal loop with its observer on the design model stays
// stable for every input gain within [0.5, 2] (6 dB gain margin); MPC: the unconstrained loop's
// and the observer's poles inside the unit circle. "" when it passes, else why not; `what`
// gets the measured margins.
std::string check_design(const LoadedController& candidate, const std::string& config_dir,
                         std::string* what = nullptr);

struct TuneOptions {
  Objective objective = Objective::kMaxRatio;
  SearchOptions search;
  RunSetup setup;
  int jobs = 1;  // runs at once
};

// Every candidate on the cases (all, or those tuned on), the runs `jobs` at a time.
std::vector<Evaluation> evaluate(const std::vector<LoadedController>& candidates,
                                 const std::vector<TuneCase>& cases, const TuneOptions& options,
                                 bool all_cases);

struct TuneResult {
  config::ControllerConfig tuned;
  std::vector<TunedParameter> space;
  std::vector<double> start_values, tuned_values;
  Evaluation start, best;  // on every case
  SearchResult search;
};

// From `start` (the thesis tuning). Throws std::invalid_argument when a tuned-on case has no
// bound, or the family has no parameter space.
TuneResult tune(const LoadedController& start, const std::vector<TuneCase>& cases,
                const TuneOptions& options,
                const std::function<void(const SearchProgress&)>& progress = {});

// The candidate's tuning as a file's text (ControllerConfig), and loaded as one.
std::string tuning_text(const config::ControllerConfig& proto);
LoadedController candidate(const std::string& name, const config::ControllerConfig& proto);

}  // namespace aero::tuner
