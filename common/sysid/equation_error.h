#pragma once
// The equation-error view of a model on records (docs/SYSID.md, "Equation error"): the
// model's own accelerations at the measured states against the measured accelerations, with
// no integration, so a candidate part is fitted and ranked in a fraction of a free run's time.
//
//   measured   θ̈_c = Σ_j g_j Δ²θ(c + j − m) / T²   at centres c one window (2m + 1) apart
//   model      â_c = Σ_j g_j ½ [a(x̂_i, v_{i−1}) + a(x̂_i, v_i)],  i = c + j − m
//   residual   e_c = (θ̈_c − â_c) / σ_axis
//
// g: the kernel for which the cubic Savitzky-Golay second derivative equals g applied to the
// second difference (sg_acceleration_kernel): filtering the model's acceleration by the same
// g makes the comparison exact for inputs that switch inside a window, and the half-and-half
// input is what Δ²θ(i) sees of the voltages held from t(i−1) and from t(i). x̂: the angles and
// rates smoothed over 0.05 s (or the logged rates), the rotor speeds from the voltages (the
// lag is linear), a(·) the model's derivative (plant_model.h): the one model's physics, not a
// second copy of it. Windows that touch the pitch stop are left out. Only records that log
// both angles, with no joint held, take part.
#include <map>
#include <string>
#include <vector>

#include "aero/sysid/fit.h"

namespace aero::sysid {

// One candidate's equation-error fit against the current structure's.
struct EeScore {
  std::size_t candidate = 0;
  PlantParams params;      // the structure with the candidate, fitted by equation error
  double explained = 0.0;  // share of the affected axes' residual it removes
  double delta_j = 0.0;    // Σ RSS/σ² removed over the affected axes
  double f = 0.0, p = 1.0, delta_bic = 0.0;
  bool significant = false;  // p < α / candidates (Bonferroni) and BIC falls
  std::string why;
};

class EquationError {
 public:
  // Prepares every record of `sets` that logs both angles; throws std::invalid_argument when
  // none does, or a record is too short for the window.
  explicit EquationError(const std::vector<FitSet>& sets, double window_s = 0.2);

  // RSS per axis over the estimation centres of p.
  struct Cost {
    double rss[2] = {0.0, 0.0};
    int n[2] = {0, 0};
  };
  Cost cost(const PlantParams& p) const;
  // Gauss-Newton on the equation error from `start`: every value of its structure moves.
  PlantParams fit(const PlantParams& start, const PlantParams& declared, int iterations) const;
  // Ranks the candidates `order` (indices into library) by the residual each removes from the
  // current structure's equation-error fit (each axis weighed by that fit's residual); an
  // input delay by its profile over whole periods up to max_delay.
  std::vector<EeScore> screen(const PlantParams& current, const PlantParams& declared,
                              const std::vector<Candidate>& library,
                              const std::vector<std::size_t>& order, int max_delay,
                              int n_candidates, double alpha = 0.01);

 private:
  struct Prepared {
    const Record* record = nullptr;
    std::size_t est_end = 0;
    int m = 0;
    std::vector<std::size_t> centres;     // estimation ones first
    std::size_t n_est = 0;
    std::vector<double> acc[2];           // measured, at the centres
    std::vector<double> th[2], w[2];      // smoothed state at every sample
    std::vector<double> g;                // the kernel
  };
  // â at the centres of one record for p, both axes.
  void model_acc(const Prepared& d, const PlantParams& p, std::vector<double> out[2]) const;
  std::vector<double> residual(const PlantParams& p, bool estimation) const;

  std::vector<Prepared> data_;
  double sigma_[2] = {1.0, 1.0};
};

}  // namespace aero::sysid
