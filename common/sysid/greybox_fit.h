#pragma once
// Simulation of the grey-box model on measured records and its regularised output-error
// fit over several records at once (issue 14, docs/SYSID.md "Grey-box").
//
// Cost: the negative log posterior, minimised by Levenberg-Marquardt in
// z_i = (θ_i − θ_prior,i)/σ_prior,i:
//   L(θ) = ½ Σ_channels n_c ln mse_c(θ)  +  ½ Σ_i z_i²
//   mse_c = (1/N_c) Σ_k ((ŷ_k(θ) − y_k)/s_c)²
// ŷ: free run from the start of the record over its estimation part, sampled every
// `sample_s`; channels: the logged angles and rotor speeds; s_c: the channel's standard
// deviation over the record (mse_c is its squared NRMSE). Each channel's error variance is
// unknown and profiled out (Gaussian errors), and its N_c samples count as n_c independent
// ones (lag-1 autocorrelation of the starting model's residual, fixed within a fit). So no
// weight is chosen by hand: a channel weighs n_c / mse_c (how much and how well it is
// explained), the prior weighs 1 per σ. The free run is exact from the start: the records
// start at rest.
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
// The free run sampled: the state at start, start + stride, ... < end, from x0 (at start);
// *x_end (if given) the state at end. Where both delayed inputs stay constant (an open-loop
// record's steps), one RK4 step spans up to max_step_s (whole periods, cut at every
// sample kept and input change); max_step_s <= 2 ms gives the steps of simulate().
Trajectory simulate_sampled(const GreyBoxModel& model, const Record& r, std::size_t start,
                            std::size_t end, const GreyState& x0, std::size_t stride,
                            double max_step_s, GreyState* x_end = nullptr);
// The state at sample i as measured where it is logged (angles, their rates from a cubic
// Savitzky-Golay fit over ±0.1 s, rotor speeds) and the model's own elsewhere.
GreyState measured_state(const Record& r, std::size_t i, const GreyState& own);

struct FitSet {
  const Record* record = nullptr;
  std::size_t est_end = 0;  // estimation part [0, est_end); validation [est_end, size)
};

struct FitOptions {
  double sample_s = 0.02;
  // Longest RK4 step where the inputs are constant (simulate_sampled): 2 ms is the model's
  // own integration (what predict and the metrics use); the selection screens with longer.
  double max_step_s = 0.002;
  int max_iterations = 12;
  std::vector<Param> fixed;  // held at their start values (an axis kept as given)
  bool posterior = true;     // the Laplace σ (np more simulations; candidates skip it)
  std::function<void(const std::string&)> progress;  // one line per iteration (stderr)
};

struct FitResult {
  GreyBoxParams params;
  std::vector<Param> free;
  double cost = 0.0, data_cost = 0.0, prior_cost = 0.0;  // L, its data and prior terms
  // Posterior standard deviation (Laplace: Hessian of L in z); the prior's where the data
  // say nothing, and for fixed parameters.
  std::vector<double> posterior_sd;
  double n_eff = 0.0;                 // Σ n_c
  std::vector<double> channel_mse;    // mean square normalised error per channel (estimation)
  std::vector<double> channel_n_eff;  // the n_c the fit used
  int iterations = 0;
};

// Fits the free parameters of `start` (its structure) but options.fixed. n_eff: the n_c of
// each channel (as channel_errors lists them) to use; empty: those of `start`'s residual.
// Throws std::invalid_argument on an empty set.
FitResult fit_greybox(const GreyBoxParams& start, const std::vector<FitSet>& sets,
                      const FitOptions& options, const std::vector<double>& n_eff = {});

// Each channel's error over the estimation parts (free run from 0) or over the validation
// parts (free run from the measured state at est_end).
struct ChannelError {
  const Record* record = nullptr;
  int kind = 0;  // 0 pitch, 1 yaw, 2 rotor 0, 3 rotor 1
  double mse = 0.0, n_eff = 0.0;
};
std::vector<ChannelError> channel_errors(const GreyBoxParams& p, const std::vector<FitSet>& sets,
                                         bool validation, const FitOptions& options);
// Σ mse over the angle channels: the squared NRMSE the metrics are about.
double angle_cost(const std::vector<ChannelError>& e);
// Σ n_c ln mse_c with the given n_c (twice L's data term).
double neg2ll(const std::vector<ChannelError>& e, const std::vector<double>& n_eff);

}  // namespace aero::sysid
