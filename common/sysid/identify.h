#pragma once
// Identification with residual analysis (docs/SYSID.md):
//   1. fit the declared structure (Eq. 156 per axis, in acceleration form) by equation error:
//      θ̈ from Savitzky-Golay derivatives of the angles, regressors smoothed by the same filter,
//      all taken at centres one window apart so that residuals are independent;
//   2. residuals on the held-out part: one-step prediction (equation) error and free-run
//      simulation error, whiteness and cross-correlation tests;
//   3./4. rank the candidate library by how much residual each explains on the estimation
//      part, keep the best if its F-test passes (Bonferroni over the candidates), it lowers
//      BIC and it lowers the held-out error; refit and repeat.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aero/sysid/dataset.h"
#include "aero/sysid/identified_model.h"
#include "aero/sysid/statistics.h"

namespace aero::sysid {

// The structure the user declares: Eq. 156, optionally with effects already in it (the
// nonlinear model of Eq. 18-19 is Eq. 156 plus nine of them), and the model as given (its
// own parameter values, simulated unfitted for comparison).
struct DeclaredModel {
  std::string name = "linear";
  std::vector<EffectTerm> effects;  // initial values of the effects already in the structure
  std::shared_ptr<const PlantModel> as_given;
};
// "linear" (Eq. 156, quanser.pbtxt as given), "nonlinear" (nonlinear.pbtxt) or a PlantConfig
// .pbtxt path. Throws ConfigError / std::invalid_argument.
DeclaredModel declared_model(const std::string& spec, const std::string& config_dir);

struct SysidOptions {
  double est_fraction = 0.6;     // first part of the record fits, the rest validates
  double smooth_window_s = 0.2;  // Savitzky-Golay window (cubic)
  double alpha = 0.01;           // family-wise significance, Bonferroni over candidates
  int max_steps = 6;
  int max_lag = 25;            // whiteness and cross-correlation lags (in centres)
  double sim_horizon_s = 0.0;  // 0: one free run over the validation part
  double max_delay_s = 0.2;
  // Output-error refinement (Levenberg-Marquardt on the free-run error of the estimation
  // part, multiple shooting over oe_horizon_s) of every model that is simulated.
  bool output_error = true;
  double oe_horizon_s = 10.0;
  int oe_iterations = 6;
};

struct AxisPair {
  double pitch = 0.0, yaw = 0.0;
};

struct Metrics {
  AxisPair sim_nrmse, pred_nrmse, whiteness_p;
  Whiteness whiteness[2];
  // Cross-correlation of each axis' residual with v0, v1, pitch, yaw, pitch_rate, yaw_rate.
  CrossCorrelation xcorr[2][6];
  std::vector<double> t_sim_s, sim_pitch, sim_yaw;  // free run on the validation part
  std::vector<double> residual[2];                  // validation equation errors
};

struct ParamEstimate {
  std::string name;
  double value = 0.0, ci95 = 0.0;     // value of the written model; 95% half-width (equation error)
  double value_equation_error = 0.0;  // the equation-error estimate the interval belongs to
  bool identifiable = true;           // false: too little excitation (CI wider than |value|)
};

struct CandidateScore {
  std::string effect, axis;
  double shape = 0.0;      // its nonlinear parameter (0 if none)
  double explained = 0.0;  // fraction of the affected residual it removes (estimation)
  double delta_j = 0.0;    // the residual removed, Σ RSS/σ² over the affected axes
  double f = 0.0, p = 1.0, delta_bic = 0.0;
  double val_change = 0.0;  // relative change of the held-out equation error (< 0 better)
  double sim_change = 0.0;  // relative change of the held-out free-run error (the test)
  bool physical = true;     // its coefficient has the sign the physics allows
  bool significant = false, improves_validation = false;
};

struct Step {
  CandidateScore score;
  EffectTerm effect;  // fitted, after the refit
  std::vector<ParamEstimate> estimates;
  Metrics after;
  std::vector<double> regressor, residual_before;  // estimation part, for the plot
  std::string regressor_label;
};

struct SysidResult {
  std::string input, declared;
  std::size_t samples = 0, centres_est = 0, centres_val = 0;
  double period_s = 0.0, t_split_s = 0.0;
  std::vector<std::string> notes;
  std::optional<AxisPair> as_given_sim_nrmse;
  Metrics baseline, final;
  std::vector<ParamEstimate> baseline_params, final_params;
  std::vector<Step> steps;
  std::vector<CandidateScore> last_round;  // scores when the search stopped
  std::string unexplained;
  IdentifiedParams baseline_model, corrected;   // baseline: the declared structure, refitted
  std::vector<double> t_s, pitch_rad, yaw_rad;  // measured, validation part (for plots)
  double seconds = 0.0;
};

// Throws std::invalid_argument when the data are too short for the split and the window.
SysidResult identify(const IdData& data, const DeclaredModel& declared,
                     const SysidOptions& options = {});

// Free run of a model with the measured inputs over samples [start, end) from x0 (the
// actuator stage runs from sample 0); appends the simulated pitch and yaw.
void free_run(const IdentifiedParams& params, const IdData& data, std::size_t start,
              std::size_t end, const StateVector& x0, std::vector<double>* pitch,
              std::vector<double>* yaw, int substeps = 0);  // 0: steps of at most 1 ms

}  // namespace aero::sysid
