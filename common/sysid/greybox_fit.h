#pragma once
// Simulation of the grey-box model on measured records and its regularised output-error
// fit over several records at once (issue 14, docs/SYSID.md "Grey-box").
//
// Cost (minimised by Levenberg-Marquardt in z_i = (θ_i − θ_prior,i)/σ_prior,i):
//   J(θ) = Σ_records Σ_channels (1/n) Σ_k ((ŷ_k(θ) − y_k)/s)²  +  w Σ_i z_i²
// ŷ: free run from the start of the record over its estimation part, sampled every
// `sample_s`; channels: the logged angles (and rotor speeds, weighted `rotor_weight`);
// s: the channel's standard deviation over the record, so each channel counts as its
// squared NRMSE. w (`prior_weight`): a one-σ move from the prior costs as much as an NRMSE²
// of w on one channel. The free run is exact from the start: the records start at rest.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "aero/sysid/greybox.h"
#include "aero/sysid/record.h"

namespace aero::sysid {

// The model's input at sample i of a record: V(i − δ), 0 before the record.
double delayed_input(const Record& r, int motor, std::size_t i, int delay_periods);

struct Trajectory {
  std::vector<double> pitch, yaw, rotor[2];  // the state at each sample of [start, end)
};
int substeps_for(double period_s);  // RK4 steps of at most 2 ms per period

// Free run from the rest state at sample 0 (the first readings, zero rates and rotor
// speeds), all states kept (index i: the state at sample i).
std::vector<GreyState> own_states(const GreyBoxModel& model, const Record& r, std::size_t end);
// Free run over [start, end) from x0.
Trajectory simulate(const GreyBoxModel& model, const Record& r, std::size_t start, std::size_t end,
                    const GreyState& x0);
// The state at sample i as measured where it is logged (angles, their rates from a cubic
// Savitzky-Golay fit over ±0.1 s, rotor speeds) and the model's own elsewhere.
GreyState measured_state(const Record& r, std::size_t i, const GreyState& own);

struct FitSet {
  const Record* record = nullptr;
  std::size_t est_end = 0;  // estimation part [0, est_end); validation [est_end, size)
};

struct FitOptions {
  double prior_weight = 0.01;
  double sample_s = 0.02;
  double rotor_weight = 0.1;
  int max_iterations = 12;
  std::function<void(const std::string&)> progress;  // one line per iteration (stderr)
};

struct FitResult {
  GreyBoxParams params;
  std::vector<Param> free;
  double cost = 0.0, data_cost = 0.0, prior_cost = 0.0;
  // Posterior standard deviation (Laplace, each channel's residual counted as n_eff
  // independent samples with its own variance); the prior's where the data say nothing.
  std::vector<double> posterior_sd;
  double n_eff = 0.0;               // effective independent samples of the data term
  std::vector<double> channel_mse;  // mean square normalised error per channel (estimation)
  int iterations = 0;
};

// Fits the free parameters of `start` (its structure). Throws std::invalid_argument on an
// empty set.
FitResult fit_greybox(const GreyBoxParams& start, const std::vector<FitSet>& sets,
                      const FitOptions& options);

// Data cost of a parameter set: over the estimation parts (free run from 0) or over the
// validation parts (free run from the measured state at est_end).
double data_cost(const GreyBoxParams& p, const std::vector<FitSet>& sets, bool validation,
                 const FitOptions& options, std::vector<double>* channel_mse = nullptr,
                 std::vector<double>* channel_n_eff = nullptr);

}  // namespace aero::sysid
