#pragma once
// Derivative-free minimisation over the unit box [0, 1]^n: CMA-ES (Hansen's (μ/μ_w, λ) with
// rank-one and rank-μ covariance updates and cumulative step-size control). Chosen because the
// objective (a controller's worst ratio to the bound over runs of 80 s) has no gradient, is a
// maximum (kinks) and is noisy in its parameters at the 1e-4 level, and because each
// generation's λ points are independent: one batch, run in parallel by the caller.
//
// Deterministic: the same seed, x0 and objective give the same points and result whatever
// evaluates the batch (the generator is our own, not the library's distributions).
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

namespace aero::tuner {

struct SearchOptions {
  int evaluations = 300;  // budget, x0's own included
  int population = 0;     // λ; 0: 4 + ⌊3 ln n⌋
  double sigma0 = 0.15;   // first step, in units of the box
  std::uint64_t seed = 1;
};

struct SearchProgress {
  int generation = 0;
  int evaluations = 0;
  double best = 0.0;
  double sigma = 0.0;
};

struct SearchResult {
  Eigen::VectorXd best_x;
  double best_f = 0.0;
  int evaluations = 0;
  int generations = 0;
};

// f evaluates a batch of points (each in the box) and returns one value per point; +inf
// rejects one. x0 is evaluated first, so the result is never worse than it.
using BatchObjective = std::function<std::vector<double>(const std::vector<Eigen::VectorXd>&)>;
SearchResult minimise(const BatchObjective& f, const Eigen::VectorXd& x0,
                      const SearchOptions& options,
                      const std::function<void(const SearchProgress&)>& progress = {});

}  // namespace aero::tuner
