#pragma once
// The performance bound of issue 15: the lowest performance index (Eq. 159,
// PI = Σ_k T (e_pitch² + e_yaw²) at the control period T) that a controller without preview
// of set-point changes could reach on a plant and a command signal under the voltage limits.
// Definition (docs/CONTROLLERS.md, "The bound"), per set-point segment [t_i, t_{i+1}):
//
//   PI_i = min over u  Σ_{k: t_k ∈ [t_i, t_{i+1})} T |r_i − C x_k|²
//          x_{k+1} = plant(x_k, u_k) over one period (the simulator every run uses),
//          |u_k| ≤ U, u held over `hold_periods` periods,
//          x at t_i = where the bound's own optimum of segment i − 1 left the plant
//   PI = Σ_i PI_i,   C x = (θp, θy).
//
// Optionally `tail_periods` more periods with the same r_i enter the optimised cost (not the
// index): the controller then does not know when the set-point will change either.
//
// Method: sequential quadratic programming with a Gauss-Newton Hessian. Around the current
// inputs ū the plant is linearised per held input by central differences of the simulator,
// the cost is the square of the linearised errors, and the box-constrained LQ problem in δu
// (aero/bound/box_lq.h) is solved exactly by an interior point method; a backtracking line
// search on the true (simulated) cost takes the step. Converged when the QP predicts a
// decrease below `tolerance` × the cost (a KKT point of the Gauss-Newton model). On a linear
// plant the first QP is the exact optimum and the second confirms it.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "aero/model/plant_simulator.h"
#include "aero/scenario/setpoint_schedule.h"

namespace aero {

struct BoundOptions {
  double voltage_limit_v = 24.0;
  int hold_periods = 1;  // the input is held over this many control periods (≥ 1)
  int tail_periods = 0;  // optimised but not scored, after the segment (≥ 0)
  int max_sqp_iterations = 100;
  double tolerance = 1e-9;  // relative predicted decrease at which the SQP stops
  // Central-difference steps of the linearisation [rad or rad/s, V].
  double state_step = 1e-5;
  double input_step_v = 1e-4;
};

struct SegmentBound {
  Reference reference;
  double t_start_s = 0.0;
  int periods = 0;
  StateVector x_start = StateVector::Zero();
  StateVector x_end = StateVector::Zero();  // after the segment's last period
  double performance_index = 0.0;           // the segment's part of the bound
  double seed_performance_index = 0.0;      // the same for the first guess
  double optimised_cost = 0.0;              // with the tail, what the optimiser minimised
  double last_predicted_decrease = 0.0;     // of the final QP, relative to the cost
  int sqp_iterations = 0;
  int qp_iterations = 0;  // interior-point iterations, summed
  bool converged = false;
  std::string status;                     // "converged", or why not
  std::vector<InputVector> u_per_period;  // the optimal input, one per period (no tail)
};

struct PerformanceBound {
  double performance_index = 0.0;
  bool converged = true;  // every segment converged
  std::vector<SegmentBound> segments;
};

// The first guess of a segment's inputs, one per period (periods + tail); an empty vector
// means zero volts.
using BoundSeed = std::function<std::vector<InputVector>(const Reference& reference,
                                                         const StateVector& x_start, int periods)>;
using BoundProgress =
    std::function<void(const SegmentBound& done, std::size_t index, std::size_t count)>;

// One segment. Throws std::invalid_argument on a bad option or seed size.
SegmentBound optimise_segment(const PlantSimulator& plant, double period_s,
                              const Reference& reference, const StateVector& x_start, int periods,
                              const std::vector<InputVector>& seed, const BoundOptions& options);

// The whole command signal of a scenario, from x0, segment after segment.
PerformanceBound compute_bound(const PlantSimulator& plant, const Scenario& scenario,
                               const BoundOptions& options,
                               const StateVector& x0 = StateVector::Zero(),
                               const BoundSeed& seed = {}, const BoundProgress& progress = {});

// A seed that is the bound of the same segment (from the same state) on another plant, e.g.
// the linear design model for a nonlinear plant: its voltages are mostly at the limits, outside
// the dead zone where the nonlinear plant's input Jacobian vanishes and a Gauss-Newton step
// from zero volts could not move.
BoundSeed bound_seed_from(std::shared_ptr<const PlantSimulator> seed_plant, double period_s,
                          BoundOptions options);

// PI of an input sequence (one per period) from x_start on `plant` against a constant
// reference, and the state after the last period.
double segment_index(const PlantSimulator& plant, double period_s, const Reference& reference,
                     const StateVector& x_start, const std::vector<InputVector>& u,
                     int scored_periods, StateVector* x_end = nullptr);

}  // namespace aero
