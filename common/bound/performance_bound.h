#pragma once
// The performance bound: the lowest performance index (Eq. 159, PI = Σ_k T (e_pitch² +
// e_yaw²) at the control period T) that a controller without preview of set-point changes
// could reach on a plant and a command signal under the voltage limits. Definition
// (docs/CONTROLLERS.md, "The bound"), per set-point segment [t_i, t_{i+1}):
//
//   PI_i = min over v  Σ_{k: t_k ∈ [t_i, t_{i+1})} T |r_i − C s_k|²
//          s_{k+1} = plant(s_k, v_k) over one period (the model every run flies),
//          |v_k| ≤ U, v the voltage that reaches the motors, held over `hold_periods` periods;
//          what is still in an input delay line at t_i is fixed
//          s at t_i = where the anchor stood at t_i: the best controller's own run (anchored),
//                     or where the bound's own optimum of segment i − 1 left it (chained)
//   PI = Σ_i PI_i,   C s = (θp, θy),  s the body and, with a motor lag, the rotor speeds.
//
// Anchored, each segment's first guess is the anchor's own voltages over it, and the optimiser
// only descends: PI_i ≤ the anchor's index over segment i, so PI ≤ the anchor's index, and the
// anchor is the best controller of the case: no controller of it is below the bound.
//
// Optionally `tail_periods` more periods with the same r_i enter the optimised cost (not the
// index): the controller then does not know when the set-point will change either.
//
// Method: sequential quadratic programming with a Gauss-Newton Hessian. Around the current
// inputs the plant is linearised per held input by central differences of the simulator, the
// cost is the square of the linearised errors, and the box-constrained LQ problem in δv
// (aero/bound/box_lq.h) is solved exactly by an interior point method; a backtracking line
// search on the true (simulated) cost takes the step. Converged when the QP predicts a
// decrease below `tolerance` × the cost (a KKT point of the Gauss-Newton model); on a linear
// plant the first QP is the exact optimum and the second confirms it. Not converged, the
// decrease the last QP still predicted is the segment's gap: how much lower the model says the
// optimum near the result lies.
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "aero/model/plant_simulator.h"
#include "aero/scenario/setpoint_schedule.h"

namespace aero {

struct BoundOptions {
  double voltage_limit_v = 24.0;
  int hold_periods = 1;  // the input is held over this many control periods (≥ 1; 1 with a delay)
  int tail_periods = 0;  // optimised but not scored, after the segment (≥ 0)
  int max_sqp_iterations = 300;
  double tolerance = 1e-6;  // relative predicted decrease at which the SQP stops
  // A cost at or below this is the optimum to within any index printed [rad² s] (a segment that
  // starts on its set-point, where relative decreases are rounding).
  double absolute_tolerance = 1e-12;
  // Central-difference steps of the linearisation [rad, rad/s or V].
  double state_step = 1e-5;
  double input_step_v = 1e-4;
  int jobs = 1;  // anchored segments optimised at once (threads); the result does not change
};

struct SegmentBound {
  Reference reference;
  double t_start_s = 0.0;
  int periods = 0;
  PlantState start;                       // body, rotor speeds, the delay line
  PlantState end;                         // after the segment's last period
  double performance_index = 0.0;         // the segment's part of the bound
  double seed_performance_index = 0.0;    // the same for the best first guess
  std::string seed;                       // which first guess the result came from
  double anchor_performance_index = 0.0;  // the anchor's own index over the segment (NaN: none)
  double optimised_cost = 0.0;            // with the tail, what the optimiser minimised
  double last_predicted_decrease = 0.0;   // of the final QP, relative to the cost: the gap
  int sqp_iterations = 0;
  int qp_iterations = 0;  // interior-point iterations, summed
  bool converged = false;
  std::string status;                     // "converged", or why not
  std::vector<InputVector> u_per_period;  // the voltages at the motors, one per period (no tail)
  StateVector x_start() const { return start.body(); }
  StateVector x_end() const { return end.body(); }
};

struct PerformanceBound {
  double performance_index = 0.0;
  bool converged = true;  // every segment converged
  // Σ_i of each segment's predicted decrease left [rad² s]; 0 when every segment converged.
  double gap = 0.0;
  std::string anchor;         // the controller it was anchored on ("" chained)
  double anchor_index = 0.0;  // that controller's own index on the case
  // Both definitions where both were computed (NaN where not); the bound is the lower.
  double anchored_index = std::numeric_limits<double>::quiet_NaN();
  double chained_index = std::numeric_limits<double>::quiet_NaN();
  std::vector<SegmentBound> segments;
  double relative_gap() const { return performance_index > 0.0 ? gap / performance_index : 0.0; }
};

// A first guess of a segment's voltages at the motors, one per period (periods + tail), from
// its start; an empty vector means zero volts.
using BoundSeed = std::function<std::vector<InputVector>(const Reference& reference,
                                                         const PlantState& start, int periods)>;
using BoundProgress =
    std::function<void(const SegmentBound& done, std::size_t done_count, std::size_t count)>;

// The run a bound is anchored on: the commands a controller's run applied, one per period of
// the scenario, from rest at x0 (ClosedLoopResult::trace's u).
struct BoundAnchor {
  std::string name;
  std::vector<InputVector> commands;
};

// One segment from `start`, from each first guess in `seeds` (voltages at the motors, one per
// period + tail; an empty one is 0 V); the best result is kept. Throws std::invalid_argument on
// a bad option or seed size.
SegmentBound optimise_segment(const PlantSimulator& plant, double period_s,
                              const Reference& reference, const PlantState& start, int periods,
                              const std::vector<std::vector<InputVector>>& seeds,
                              const BoundOptions& options);
// From rest at x_start, one first guess.
SegmentBound optimise_segment(const PlantSimulator& plant, double period_s,
                              const Reference& reference, const StateVector& x_start, int periods,
                              const std::vector<InputVector>& seed, const BoundOptions& options);

// The whole command signal of a scenario. With an anchor, every segment starts where the
// anchor's run stood and is first guessed with its voltages (then `seed` too, when given),
// the segments optimised `options.jobs` at a time; without, segment after segment from rest
// at x0, each from where the last ended. Throws std::invalid_argument when the anchor does
// not have one command per period.
PerformanceBound compute_bound(const PlantSimulator& plant, const Scenario& scenario,
                               const BoundOptions& options,
                               const StateVector& x0 = StateVector::Zero(),
                               const BoundSeed& seed = {}, const BoundProgress& progress = {},
                               const BoundAnchor* anchor = nullptr);

// A seed that is the bound of the same segment (from the same body state, at rest) on another
// plant, e.g. the linear design model for a nonlinear plant: its voltages are mostly at the
// limits, outside the dead zone where the nonlinear plant's input Jacobian vanishes and a
// Gauss-Newton step from zero volts could not move.
BoundSeed bound_seed_from(std::shared_ptr<const PlantSimulator> seed_plant, double period_s,
                          BoundOptions options);

// PI of the voltages at the motors (one per period) from `start` on `plant` against a constant
// reference, and the state after `scored_periods`.
double segment_index(const PlantSimulator& plant, double period_s, const Reference& reference,
                     const PlantState& start, const std::vector<InputVector>& v, int scored_periods,
                     PlantState* end = nullptr);

}  // namespace aero
