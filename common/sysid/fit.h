#pragma once
// The one fitter of identification: the posterior mode of the model's values over several
// records at once, by Levenberg-Marquardt in z = (θ − prior)/σ (docs/SYSID.md, "The fit"):
//
//   L(θ) = ½ Σ_channels n_c ln mse_c(θ)  +  ½ Σ_i z_i²
//   mse_c = (1/N_c) Σ_k ((ŷ_k(θ) − y_k)/s_c)²
//
// ŷ: runs of the model on each record's estimation part driven by its logged voltages,
// sampled every `sample_s`: a free run from rest at its start, or (a record's `horizon_s`)
// runs of that length each started from the measured state (multiple shooting: a closed-loop
// record's long holds do not let a small drift of an integrating axis outweigh its steps).
// Channels: each record's logged angles and rotor speeds; s_c the channel's spread over the
// record. Each channel's error variance is unknown and profiled out (Gaussian errors), and its
// N_c samples count as n_c independent ones (lag-1 autocorrelation of the starting model's
// residual, fixed within a fit). So no weight is chosen by hand: a channel weighs n_c / mse_c,
// the prior 1 per σ.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "aero/sysid/fit_params.h"
#include "aero/sysid/record.h"

namespace aero::sysid {

struct FitSet {
  const Record* record = nullptr;
  std::size_t est_end = 0;  // estimation part [0, est_end); validation [est_end, size)
  double horizon_s = 0.0;   // 0: one free run from the start; else runs of this length
};

struct FitOptions {
  double sample_s = 0.02;
  // Longest RK4 step where the inputs are constant (simulate_sampled): 2 ms is the model's
  // own integration (what predict and the metrics use); the selection screens with longer.
  double max_step_s = 0.002;
  int max_iterations = 12;
  std::vector<std::string> fixed;  // names of values held at their start
  bool posterior = true;           // the Laplace σ (np more simulations; candidates skip it)
  // The n_eff given to fit_model are its weights as they are (fit_weights made them), not
  // capped again at the start: fits from several starts then minimise one cost.
  bool weights_given = false;
  std::function<void(const std::string&)> progress;  // one line per iteration (stderr)
};

struct FitResult {
  PlantParams params;
  std::vector<FitParam> free;  // the values the structure has (fixed ones included)
  double cost = 0.0, data_cost = 0.0, prior_cost = 0.0;  // L, its data and prior terms
  // Posterior σ (Laplace: Hessian of L in z); the prior's where the data say nothing, and for
  // fixed values.
  std::vector<double> posterior_sd;
  double n_eff = 0.0;                 // Σ n_c
  std::vector<double> channel_mse;    // mean square normalised error per channel (estimation)
  std::vector<double> channel_n_eff;  // the n_c the fit used
  int iterations = 0;
};

// Fits the values of `start`'s structure (all but options.fixed) with priors from `declared`.
// n_eff: the n_c of each channel (as channel_errors lists them); empty: those of `start`.
// Throws std::invalid_argument on an empty set.
FitResult fit_model(const PlantParams& start, const PlantParams& declared,
                    const std::vector<FitSet>& sets, const FitOptions& options,
                    const std::vector<double>& n_eff = {});

// Each channel's error over the estimation parts or over the validation parts (from the
// measured state at est_end, the model's own state where nothing is measured; in runs of the
// set's horizon when it has one).
struct ChannelError {
  const Record* record = nullptr;
  int kind = 0;  // 0 pitch, 1 yaw, 2 rotor 0, 3 rotor 1
  double mse = 0.0, n_eff = 0.0;
};
std::vector<ChannelError> channel_errors(const PlantParams& p, const std::vector<FitSet>& sets,
                                         bool validation, const FitOptions& options);
// Σ mse over the angle channels: the squared NRMSE the metrics are about.
double angle_cost(const std::vector<ChannelError>& e);
// What angle_cost over the validation parts cannot go below: each logged angle's encoder
// quantisation, q²/12 with q one count (of its count grid, or the AERO's 2048/4096 counts per
// revolution when its readings are not on one), against the channel's spread.
double quantisation_floor(const std::vector<FitSet>& sets);
// Σ n_c ln mse_c with the given n_c (twice L's data term).
double neg2ll(const std::vector<ChannelError>& e, const std::vector<double>& n_eff);
std::vector<double> n_eff_of(const std::vector<ChannelError>& e);
// The n_c a fit weighs its channels by: n_eff_of(e), each rotor channel capped at the mean
// angle channel's weight n_c / mse_c (fit_model, below).
std::vector<double> fit_weights(const std::vector<ChannelError>& e);

}  // namespace aero::sysid
