#include "aero/bound/performance_bound.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "aero/bound/box_lq.h"

namespace aero {
namespace {

using Mat46 = Eigen::Matrix<double, 4, 6>;

// Held inputs (stages) → one input per period.
std::vector<InputVector> per_period(const std::vector<LqInput>& stages, int hold, int total) {
  std::vector<InputVector> u(total);
  for (int p = 0; p < total; ++p) u[p] = stages[p / hold];
  return u;
}

// The states at the start of every period (total + 1) under per-period inputs.
std::vector<StateVector> simulate(const PlantSimulator& plant, double period_s,
                                  const StateVector& x0, const std::vector<InputVector>& u) {
  std::vector<StateVector> x(u.size() + 1);
  x[0] = x0;
  for (std::size_t p = 0; p < u.size(); ++p) x[p + 1] = plant.advance_body(x[p], u[p]);
  return x;
}

double index_of(const std::vector<StateVector>& x, const Reference& r, double period_s,
                int periods) {
  double j = 0.0;
  for (int p = 0; p < periods; ++p) {
    const double ep = r.pitch_rad - x[p][kPitch];
    const double ey = r.yaw_rad - x[p][kYaw];
    j += (ep * ep + ey * ey) * period_s;
  }
  return j;
}

// The Gauss-Newton QP in δu around (x̄, ū): each held input is linearised by central
// differences of the simulator over its periods, J_j = ∂x(period j of the stage)/∂(x_k, u_k),
// and its cost Σ_j T |e_j − C J_j δz|² gives H = 2T Σ J_jᵀCᵀC J_j, g = −2T Σ J_jᵀCᵀ e_j.
BoxLqProblem linearise(const PlantSimulator& plant, double period_s, const Reference& r,
                       const std::vector<StateVector>& x, const std::vector<LqInput>& u, int hold,
                       int total, const BoundOptions& o) {
  BoxLqProblem qp;
  qp.stages.resize(u.size());
  std::vector<Mat46> jac(hold + 1);
  for (std::size_t k = 0; k < u.size(); ++k) {
    const int first = static_cast<int>(k) * hold;
    const int len = std::min(hold, total - first);
    for (int d = 0; d < 6; ++d) {
      const double step = d < 4 ? o.state_step : o.input_step_v;
      StateVector xp = x[first], xm = x[first];
      InputVector up = u[k], um = u[k];
      if (d < 4) {
        xp[d] += step;
        xm[d] -= step;
      } else {
        up[d - 4] += step;
        um[d - 4] -= step;
      }
      jac[0].col(d).setZero();
      if (d < 4) jac[0](d, d) = 1.0;
      for (int j = 1; j <= len; ++j) {
        xp = plant.advance_body(xp, up);
        xm = plant.advance_body(xm, um);
        // Across a kink of the simulator (stiction snapping a joint to rest, the stop, the
        // dead-zone edge) the two one-sided differences disagree and the central one is a
        // spurious large slope that the LQ recursion would compound over thousands of
        // stages; there the smaller one-sided slope is taken.
        const StateVector& base = x[first + j];
        for (int i = 0; i < 4; ++i) {
          const double fwd = (xp[i] - base[i]) / step, bwd = (base[i] - xm[i]) / step;
          const bool kink =
              std::abs(fwd - bwd) > 0.1 * std::max(std::abs(fwd), std::abs(bwd)) + 1e-6;
          jac[j](i, d) = kink ? (std::abs(fwd) < std::abs(bwd) ? fwd : bwd) : 0.5 * (fwd + bwd);
        }
      }
    }
    BoxLqStage& s = qp.stages[k];
    s.a = jac[len].leftCols<4>();
    s.b = jac[len].rightCols<2>();
    s.h.setZero();
    s.g.setZero();
    for (int j = 0; j < len; ++j) {
      const Eigen::Matrix<double, 2, 6> cj = jac[j].topRows<2>();  // C = rows (θp, θy)
      const Eigen::Vector2d e(r.pitch_rad - x[first + j][kPitch], r.yaw_rad - x[first + j][kYaw]);
      s.h += 2.0 * period_s * cj.transpose() * cj;
      s.g -= 2.0 * period_s * cj.transpose() * e;
    }
    s.lo = LqInput::Constant(-o.voltage_limit_v) - u[k];
    s.hi = LqInput::Constant(o.voltage_limit_v) - u[k];
  }
  return qp;
}

}  // namespace

double segment_index(const PlantSimulator& plant, double period_s, const Reference& reference,
                     const StateVector& x_start, const std::vector<InputVector>& u,
                     int scored_periods, StateVector* x_end) {
  const std::vector<StateVector> x = simulate(plant, period_s, x_start, u);
  if (x_end) *x_end = x[std::min<std::size_t>(scored_periods, u.size())];
  return index_of(x, reference, period_s, std::min<int>(scored_periods, u.size()));
}

SegmentBound optimise_segment(const PlantSimulator& plant, double period_s,
                              const Reference& reference, const StateVector& x_start, int periods,
                              const std::vector<InputVector>& seed, const BoundOptions& o) {
  if (plant.has_motor_state()) {
    throw std::invalid_argument("the bound takes a model whose state is its body: '" +
                                plant.model().name() +
                                "' has a motor lag or an input delay, which it cannot optimise over");
  }
  if (!(period_s > 0.0) || periods < 1 || o.hold_periods < 1 || o.tail_periods < 0 ||
      !(o.voltage_limit_v > 0.0) || o.max_sqp_iterations < 1) {
    throw std::invalid_argument(
        "optimise_segment: period, periods, hold, limit and iterations must be positive, the "
        "tail non-negative");
  }
  const int total = periods + o.tail_periods;
  if (!seed.empty() && static_cast<int>(seed.size()) != total) {
    throw std::invalid_argument("optimise_segment: the seed needs periods + tail inputs");
  }
  const int hold = o.hold_periods;
  const int stages = (total + hold - 1) / hold;
  // The seed, averaged over each hold and clipped to the limits.
  std::vector<LqInput> u(stages, LqInput::Zero());
  if (!seed.empty()) {
    for (int k = 0; k < stages; ++k) {
      LqInput sum = LqInput::Zero();
      int n = 0;
      for (int p = k * hold; p < std::min(total, (k + 1) * hold); ++p, ++n) sum += seed[p];
      u[k] = (sum / n).cwiseMax(-o.voltage_limit_v).cwiseMin(o.voltage_limit_v);
    }
  }
  SegmentBound out;
  out.reference = reference;
  out.periods = periods;
  out.x_start = x_start;
  std::vector<StateVector> x = simulate(plant, period_s, x_start, per_period(u, hold, total));
  double cost = index_of(x, reference, period_s, total);
  out.seed_performance_index = index_of(x, reference, period_s, periods);
  out.status = "iteration limit";
  BoxLqOptions qp_options;
  qp_options.tolerance = 1e-10;
  // Trust radius on δu [V]: the full box first; halved when the line search fails, since a
  // dead zone, stiction or the stop make the linearisation wrong far from ū.
  double radius_v = 2.0 * o.voltage_limit_v;
  for (int it = 0; it < o.max_sqp_iterations; ++it) {
    BoxLqProblem qp = linearise(plant, period_s, reference, x, u, hold, total, o);
    for (BoxLqStage& st : qp.stages) {
      st.lo = st.lo.cwiseMax(-radius_v);
      st.hi = st.hi.cwiseMin(radius_v);
    }
    const BoxLqResult step = solve_box_lq(qp, qp_options);
    out.qp_iterations += step.iterations;
    out.sqp_iterations = it + 1;
    // The QP's cost at δ = 0 is 0, so its optimum is minus the predicted decrease; a QP that
    // did not solve, or predicts an increase, is a failed step like a failed line search.
    const double predicted = -step.cost;
    if (step.status != BoxLqStatus::kOptimal || !std::isfinite(predicted) ||
        predicted < -1e-9 * cost) {
      radius_v *= 0.25;
      if (radius_v < 1e-3) {
        out.status = "stalled (QP failed)";
        break;
      }
      continue;
    }
    out.last_predicted_decrease = cost > 0.0 ? predicted / cost : 0.0;
    if (predicted <= o.tolerance * cost) {
      out.converged = true;
      out.status = "converged";
      break;
    }
    // Directional derivative of the true cost along δ (the QP's linear term), for Armijo.
    double slope = 0.0;
    for (int k = 0; k < stages; ++k) {
      Eigen::Matrix<double, 6, 1> dz;
      dz << step.x[k], step.u[k];
      slope += qp.stages[k].g.dot(dz);
    }
    bool accepted = false;
    for (double alpha = 1.0; alpha > 0.05; alpha *= 0.5) {
      std::vector<LqInput> trial(stages);
      for (int k = 0; k < stages; ++k) trial[k] = u[k] + alpha * step.u[k];
      std::vector<StateVector> xt =
          simulate(plant, period_s, x_start, per_period(trial, hold, total));
      const double c = index_of(xt, reference, period_s, total);
      if (c <= cost + 1e-4 * alpha * slope) {
        u = std::move(trial);
        x = std::move(xt);
        cost = c;
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      radius_v *= 0.25;
      // Below a millivolt the linearisation fails to predict the simulator even locally (a
      // kink of the dead zone, stiction, the stop): stationary only approximately.
      if (radius_v < 1e-3) {
        out.status = "stalled (trust radius below 1 mV)";
        break;
      }
      continue;
    }
    radius_v = std::min(2.0 * o.voltage_limit_v, 2.0 * radius_v);
  }
  out.optimised_cost = cost;
  out.performance_index = index_of(x, reference, period_s, periods);
  out.x_end = x[periods];
  out.u_per_period = per_period(u, hold, total);
  out.u_per_period.resize(periods);
  return out;
}

BoundSeed bound_seed_from(std::shared_ptr<const PlantSimulator> seed_plant, double period_s,
                          BoundOptions options) {
  options.tail_periods = 0;  // the caller's periods already include its tail
  return [seed_plant, period_s, options](const Reference& r, const StateVector& x_start,
                                         int periods) {
    return optimise_segment(*seed_plant, period_s, r, x_start, periods, {}, options).u_per_period;
  };
}

PerformanceBound compute_bound(const PlantSimulator& plant, const Scenario& scenario,
                               const BoundOptions& options, const StateVector& x0,
                               const BoundSeed& seed, const BoundProgress& progress) {
  const std::int64_t period_ns = scenario.period_ns();
  const int steps = static_cast<int>(scenario.steps());
  // Segment boundaries: the first period at or after each set-point change.
  std::vector<int> bounds = {0};
  for (const SetpointStep& s : scenario.schedule.steps()) {
    const int k = static_cast<int>((s.t_from_ns + period_ns - 1) / period_ns);
    if (k > bounds.back() && k < steps) bounds.push_back(k);
  }
  bounds.push_back(steps);
  PerformanceBound out;
  StateVector x = x0;
  for (std::size_t i = 0; i + 1 < bounds.size(); ++i) {
    const int periods = bounds[i + 1] - bounds[i];
    const Reference r = scenario.schedule.at(static_cast<std::int64_t>(bounds[i]) * period_ns);
    std::vector<InputVector> guess;
    if (seed) guess = seed(r, x, periods + options.tail_periods);
    SegmentBound seg = optimise_segment(plant, scenario.period_s, r, x, periods, guess, options);
    seg.t_start_s = bounds[i] * scenario.period_s;
    out.performance_index += seg.performance_index;
    out.converged = out.converged && seg.converged;
    x = seg.x_end;
    out.segments.push_back(std::move(seg));
    if (progress) progress(out.segments.back(), i, bounds.size() - 1);
  }
  return out;
}

}  // namespace aero
