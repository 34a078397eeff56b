#include "aero/bound/performance_bound.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "aero/bound/box_lq.h"

namespace aero {
namespace {

// What a segment's optimiser needs of the plant: the model over one period with the voltages
// at the motors (the delay is taken out: the first periods of a delayed motor are fixed by its
// delay line), and which of them are fixed.
struct SegmentPlant {
  const PlantModel& model;
  double period_s;
  int substeps;
  // Per period and motor: the voltage the delay line already holds, or NaN when it is free.
  std::vector<InputVector> fixed;

  void advance(ModelState& s, InputVector v, int period) const {
    if (period < static_cast<int>(fixed.size())) {
      for (int m = 0; m < 2; ++m) {
        if (std::isfinite(fixed[period][m])) v[m] = fixed[period][m];
      }
    }
    model.integrate(s, v, period_s, substeps);
  }
  bool is_fixed(int period, int motor) const {
    return period < static_cast<int>(fixed.size()) && std::isfinite(fixed[period][motor]);
  }
};

SegmentPlant segment_plant(const PlantSimulator& plant, const PlantState& start) {
  SegmentPlant sp{plant.model(), plant.period_s(), plant.substeps(), {}};
  const int d0 = plant.model().delay_periods(0, plant.period_s());
  const int d1 = plant.model().delay_periods(1, plant.period_s());
  InputDelayLine line = start.pending;
  for (int j = 0; j < std::max(d0, d1); ++j) {
    const InputVector v = line.push(InputVector::Zero(), d0, d1);
    sp.fixed.push_back(InputVector(j < d0 ? v[0] : NAN, j < d1 ? v[1] : NAN));
  }
  return sp;
}

// Held inputs (stages) → one input per period.
std::vector<InputVector> per_period(const std::vector<InputVector>& stages, int hold, int total) {
  std::vector<InputVector> u(total);
  for (int p = 0; p < total; ++p) u[p] = stages[p / hold];
  return u;
}

// The states at the start of every period (total + 1) under per-period inputs.
std::vector<ModelState> simulate(const SegmentPlant& plant, const ModelState& s0,
                                 const std::vector<InputVector>& u) {
  std::vector<ModelState> s(u.size() + 1);
  s[0] = s0;
  for (std::size_t p = 0; p < u.size(); ++p) {
    s[p + 1] = s[p];
    plant.advance(s[p + 1], u[p], static_cast<int>(p));
  }
  return s;
}

double index_of(const std::vector<ModelState>& s, const Reference& r, double period_s,
                int periods) {
  double j = 0.0;
  for (int p = 0; p < periods; ++p) {
    const double ep = r.pitch_rad - s[p][kPitch];
    const double ey = r.yaw_rad - s[p][kYaw];
    j += (ep * ep + ey * ey) * period_s;
  }
  return j;
}

// The Gauss-Newton QP in δu around (s̄, ū): each held input is linearised by central
// differences of the simulator over its periods, J_j = ∂s(period j of the stage)/∂(s_k, u_k)
// over the first NX state components, and its cost Σ_j T |e_j − C J_j δz|² gives
// H = 2T Σ J_jᵀCᵀC J_j, g = −2T Σ J_jᵀCᵀ e_j. A fixed input (in the delay line) has no column.
template <int NX>
typename BoxLq<NX>::Problem linearise(const SegmentPlant& plant, const Reference& r,
                                      const std::vector<ModelState>& s,
                                      const std::vector<InputVector>& u, int hold, int total,
                                      const BoundOptions& o) {
  using Jac = Eigen::Matrix<double, NX, NX + 2>;
  typename BoxLq<NX>::Problem qp;
  qp.stages.resize(u.size());
  std::vector<Jac> jac(hold + 1);
  for (std::size_t k = 0; k < u.size(); ++k) {
    const int first = static_cast<int>(k) * hold;
    const int len = std::min(hold, total - first);
    for (int d = 0; d < NX + 2; ++d) {
      jac[0].col(d).setZero();
      if (d < NX) jac[0](d, d) = 1.0;
      if (d >= NX && plant.is_fixed(first, d - NX)) {
        for (int j = 1; j <= len; ++j) jac[j].col(d).setZero();
        continue;
      }
      const double step = d < NX ? o.state_step : o.input_step_v;
      ModelState sp = s[first], sm = s[first];
      InputVector up = u[k], um = u[k];
      if (d < NX) {
        sp[d] += step;
        sm[d] -= step;
      } else {
        up[d - NX] += step;
        um[d - NX] -= step;
      }
      for (int j = 1; j <= len; ++j) {
        plant.advance(sp, up, first + j - 1);
        plant.advance(sm, um, first + j - 1);
        // Across a kink of the simulator (stiction snapping a joint to rest, the stop, the
        // dead-zone edge) the two one-sided differences disagree and the central one is a
        // spurious large slope that the LQ recursion would compound over thousands of
        // stages; there the smaller one-sided slope is taken.
        const ModelState& base = s[first + j];
        for (int i = 0; i < NX; ++i) {
          const double fwd = (sp[i] - base[i]) / step, bwd = (base[i] - sm[i]) / step;
          const bool kink =
              std::abs(fwd - bwd) > 0.1 * std::max(std::abs(fwd), std::abs(bwd)) + 1e-6;
          jac[j](i, d) = kink ? (std::abs(fwd) < std::abs(bwd) ? fwd : bwd) : 0.5 * (fwd + bwd);
        }
      }
    }
    auto& st = qp.stages[k];
    st.a = jac[len].template leftCols<NX>();
    st.b = jac[len].template rightCols<2>();
    st.h.setZero();
    st.g.setZero();
    for (int j = 0; j < len; ++j) {
      const Eigen::Matrix<double, 2, NX + 2> cj = jac[j].template topRows<2>();  // (θp, θy)
      const Eigen::Vector2d e(r.pitch_rad - s[first + j][kPitch], r.yaw_rad - s[first + j][kYaw]);
      st.h += 2.0 * plant.period_s * cj.transpose() * cj;
      st.g -= 2.0 * plant.period_s * cj.transpose() * e;
    }
    st.lo = InputVector::Constant(-o.voltage_limit_v) - u[k];
    st.hi = InputVector::Constant(o.voltage_limit_v) - u[k];
  }
  return qp;
}

// The SQP from one first guess (already one input per stage, within the limits).
template <int NX>
SegmentBound descend(const SegmentPlant& plant, const Reference& reference, const PlantState& start,
                     int periods, std::vector<InputVector> u, const BoundOptions& o) {
  const int total = periods + o.tail_periods;
  const int hold = o.hold_periods;
  const int stages = static_cast<int>(u.size());
  const std::vector<InputVector> first_guess = u;
  SegmentBound out;
  out.reference = reference;
  out.periods = periods;
  out.start = start;
  std::vector<ModelState> s = simulate(plant, start.s, per_period(u, hold, total));
  double cost = index_of(s, reference, plant.period_s, total);
  out.seed_performance_index = index_of(s, reference, plant.period_s, periods);
  out.status = "iteration limit";
  BoxLqOptions qp_options;
  qp_options.tolerance = 1e-10;
  // Trust radius on δu [V]: the full box first; quartered when the line search fails, since a
  // dead zone, stiction or the stop make the linearisation wrong far from ū.
  double radius_v = 2.0 * o.voltage_limit_v;
  for (int it = 0; it < o.max_sqp_iterations; ++it) {
    if (cost <= o.absolute_tolerance) {
      out.converged = true;
      out.status = "converged";
      out.last_predicted_decrease = 0.0;
      break;
    }
    auto qp = linearise<NX>(plant, reference, s, u, hold, total, o);
    for (auto& st : qp.stages) {
      st.lo = st.lo.cwiseMax(-radius_v);
      st.hi = st.hi.cwiseMin(radius_v);
    }
    const auto step = solve_box_lq<NX>(qp, qp_options);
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
    out.last_predicted_decrease = cost > 0.0 ? std::max(predicted, 0.0) / cost : 0.0;
    if (predicted <= std::max(o.tolerance * cost, o.absolute_tolerance)) {
      out.converged = true;
      out.status = "converged";
      out.last_predicted_decrease = 0.0;
      break;
    }
    // A fixed input (in the delay line) does not move.
    std::vector<InputVector> du = step.u;
    for (int k = 0; k < stages; ++k) {
      for (int m = 0; m < 2; ++m) {
        if (plant.is_fixed(k * hold, m)) du[k][m] = 0.0;
      }
    }
    // Directional derivative of the true cost along δ (the QP's linear term), for Armijo.
    double slope = 0.0;
    for (int k = 0; k < stages; ++k) {
      typename BoxLq<NX>::Z dz;
      dz << step.x[k], du[k];
      slope += qp.stages[k].g.dot(dz);
    }
    bool accepted = false;
    for (double alpha = 1.0; alpha > 0.05; alpha *= 0.5) {
      std::vector<InputVector> trial(stages);
      for (int k = 0; k < stages; ++k) trial[k] = u[k] + alpha * du[k];
      std::vector<ModelState> st = simulate(plant, start.s, per_period(trial, hold, total));
      const double c = index_of(st, reference, plant.period_s, total);
      if (c <= cost + 1e-4 * alpha * slope) {
        u = std::move(trial);
        s = std::move(st);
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
  out.performance_index = index_of(s, reference, plant.period_s, periods);
  // Optimised with a tail or a hold, the index inside the segment may end above its first
  // guess's; any input is an upper estimate of the optimum, so the lower one is kept.
  if (out.seed_performance_index < out.performance_index) {
    u = std::move(first_guess);
    s = simulate(plant, start.s, per_period(u, hold, total));
    out.performance_index = out.seed_performance_index;
    out.status += ", the first guess kept";
  }
  // The result's voltages at the motors, the fixed ones as the delay line holds them.
  std::vector<InputVector> v = per_period(u, hold, total);
  for (int p = 0; p < total; ++p) {
    for (int m = 0; m < 2; ++m) {
      if (plant.is_fixed(p, m)) v[p][m] = plant.fixed[p][m];
    }
  }
  out.end = start;
  out.end.s = s[periods];
  v.resize(periods);
  out.u_per_period = std::move(v);
  return out;
}

}  // namespace

double segment_index(const PlantSimulator& plant, double period_s, const Reference& reference,
                     const PlantState& start, const std::vector<InputVector>& v, int scored_periods,
                     PlantState* end) {
  if (period_s != plant.period_s()) {
    throw std::invalid_argument("segment_index: the plant simulates another period");
  }
  const SegmentPlant sp = segment_plant(plant, start);
  const std::vector<ModelState> s = simulate(sp, start.s, v);
  const int n = std::min<int>(scored_periods, static_cast<int>(v.size()));
  if (end) {
    *end = start;
    end->s = s[n];
  }
  return index_of(s, reference, period_s, n);
}

SegmentBound optimise_segment(const PlantSimulator& plant, double period_s,
                              const Reference& reference, const PlantState& start, int periods,
                              const std::vector<std::vector<InputVector>>& seeds,
                              const BoundOptions& o) {
  if (!(period_s > 0.0) || period_s != plant.period_s() || periods < 1 || o.hold_periods < 1 ||
      o.tail_periods < 0 || !(o.voltage_limit_v > 0.0) || o.max_sqp_iterations < 1) {
    throw std::invalid_argument(
        "optimise_segment: period (the plant's), periods, hold, limit and iterations must be "
        "positive, the tail non-negative");
  }
  if (plant.model().has_delay() && o.hold_periods != 1) {
    throw std::invalid_argument(
        "optimise_segment: a plant with an input delay takes no hold (its delayed periods are "
        "fixed one by one)");
  }
  const int total = periods + o.tail_periods;
  const int hold = o.hold_periods;
  const int stages = (total + hold - 1) / hold;
  const SegmentPlant sp = segment_plant(plant, start);
  SegmentBound best;
  bool have = false;
  const std::vector<std::vector<InputVector>> guesses =
      seeds.empty() ? std::vector<std::vector<InputVector>>{{}} : seeds;
  for (std::size_t g = 0; g < guesses.size(); ++g) {
    const std::vector<InputVector>& seed = guesses[g];
    if (!seed.empty() && static_cast<int>(seed.size()) != total) {
      throw std::invalid_argument("optimise_segment: a seed needs periods + tail inputs");
    }
    // The seed, averaged over each hold and clipped to the limits.
    std::vector<InputVector> u(stages, InputVector::Zero());
    if (!seed.empty()) {
      for (int k = 0; k < stages; ++k) {
        InputVector sum = InputVector::Zero();
        int n = 0;
        for (int p = k * hold; p < std::min(total, (k + 1) * hold); ++p, ++n) sum += seed[p];
        u[k] = (sum / n).cwiseMax(-o.voltage_limit_v).cwiseMin(o.voltage_limit_v);
      }
    }
    SegmentBound r = sp.model.has_lag() ? descend<6>(sp, reference, start, periods, u, o)
                                        : descend<4>(sp, reference, start, periods, u, o);
    r.seed = "seed " + std::to_string(g);
    if (!have || r.performance_index < best.performance_index) {
      best = std::move(r);
      have = true;
    }
  }
  return best;
}

SegmentBound optimise_segment(const PlantSimulator& plant, double period_s,
                              const Reference& reference, const StateVector& x_start, int periods,
                              const std::vector<InputVector>& seed, const BoundOptions& options) {
  return optimise_segment(plant, period_s, reference, plant.at_rest(x_start), periods, {seed},
                          options);
}

BoundSeed bound_seed_from(std::shared_ptr<const PlantSimulator> seed_plant, double period_s,
                          BoundOptions options) {
  options.tail_periods = 0;  // the caller's periods already include its tail
  options.jobs = 1;
  return [seed_plant, period_s, options](const Reference& r, const PlantState& start, int periods) {
    return optimise_segment(*seed_plant, period_s, r, start.body(), periods, {}, options)
        .u_per_period;
  };
}

PerformanceBound compute_bound(const PlantSimulator& plant, const Scenario& scenario,
                               const BoundOptions& options, const StateVector& x0,
                               const BoundSeed& seed, const BoundProgress& progress,
                               const BoundAnchor* anchor) {
  const std::int64_t period_ns = scenario.period_ns();
  const int steps = static_cast<int>(scenario.steps());
  if (anchor && static_cast<int>(anchor->commands.size()) != steps) {
    throw std::invalid_argument("compute_bound: the anchor '" + anchor->name + "' has " +
                                std::to_string(anchor->commands.size()) +
                                " commands for a scenario of " + std::to_string(steps) +
                                " periods");
  }
  if (!anchor && plant.model().has_delay()) {
    throw std::invalid_argument(
        "compute_bound: a plant with an input delay is bounded from an anchor's run (what is "
        "in its delay line at each change)");
  }
  // Segment boundaries: the first period at or after each set-point change.
  std::vector<int> bounds = {0};
  for (const SetpointStep& s : scenario.schedule.steps()) {
    const int k = static_cast<int>((s.t_from_ns + period_ns - 1) / period_ns);
    if (k > bounds.back() && k < steps) bounds.push_back(k);
  }
  bounds.push_back(steps);
  const std::size_t count = bounds.size() - 1;
  PerformanceBound out;
  out.segments.resize(count);
  const auto reference_of = [&](std::size_t i) {
    return scenario.schedule.at(static_cast<std::int64_t>(bounds[i]) * period_ns);
  };
  if (!anchor) {
    PlantState state = plant.at_rest(x0);
    for (std::size_t i = 0; i < count; ++i) {
      const int periods = bounds[i + 1] - bounds[i];
      std::vector<std::vector<InputVector>> guesses;
      if (seed) guesses.push_back(seed(reference_of(i), state, periods + options.tail_periods));
      SegmentBound seg = optimise_segment(plant, scenario.period_s, reference_of(i), state, periods,
                                          guesses, options);
      seg.t_start_s = bounds[i] * scenario.period_s;
      seg.anchor_performance_index = NAN;
      state = seg.end;
      out.segments[i] = std::move(seg);
      if (progress) progress(out.segments[i], i + 1, count);
    }
  } else {
    // The anchor's run replayed: its state at every change and the voltages at its motors.
    out.anchor = anchor->name;
    std::vector<PlantState> starts(count);
    std::vector<InputVector> delivered(steps);
    const int d0 = plant.model().delay_periods(0, plant.period_s());
    const int d1 = plant.model().delay_periods(1, plant.period_s());
    PlantState state = plant.at_rest(x0);
    std::vector<double> anchor_segment(count, 0.0);
    std::size_t next = 0;
    double anchor_index = 0.0;
    for (int k = 0; k < steps; ++k) {
      if (next < count && k == bounds[next]) starts[next++] = state;
      const Reference r = scenario.schedule.at(static_cast<std::int64_t>(k) * period_ns);
      const double ep = r.pitch_rad - state.s[kPitch], ey = r.yaw_rad - state.s[kYaw];
      anchor_index += (ep * ep + ey * ey) * scenario.period_s;
      anchor_segment[next - 1] += (ep * ep + ey * ey) * scenario.period_s;
      PlantState probe = state;
      delivered[k] = probe.pending.push(anchor->commands[k], d0, d1);
      plant.advance(state, anchor->commands[k]);
    }
    out.anchor_index = anchor_index;
    std::mutex lock;
    std::atomic<std::size_t> claimed{0};
    std::size_t done = 0;
    std::exception_ptr failure;
    const auto work = [&]() {
      for (std::size_t i = claimed++; i < count; i = claimed++) try {
          const int periods = bounds[i + 1] - bounds[i];
          const int total = periods + options.tail_periods;
          std::vector<std::vector<InputVector>> guesses(1);
          for (int p = 0; p < total; ++p) {
            guesses[0].push_back(delivered[std::min(bounds[i] + p, steps - 1)]);
          }
          if (seed) guesses.push_back(seed(reference_of(i), starts[i], total));
          SegmentBound seg = optimise_segment(plant, scenario.period_s, reference_of(i), starts[i],
                                              periods, guesses, options);
          seg.t_start_s = bounds[i] * scenario.period_s;
          seg.seed = seg.seed == "seed 0" ? "anchor" : "seed plant";
          seg.anchor_performance_index = anchor_segment[i];
          std::lock_guard<std::mutex> guard(lock);
          out.segments[i] = std::move(seg);
          ++done;
          if (progress) progress(out.segments[i], done, count);
        } catch (...) {
          std::lock_guard<std::mutex> guard(lock);
          if (!failure) failure = std::current_exception();
          claimed = count;
        }
    };
    const int jobs = std::max(1, std::min<int>(options.jobs, static_cast<int>(count)));
    std::vector<std::thread> threads;
    for (int j = 1; j < jobs; ++j) threads.emplace_back(work);
    work();
    for (std::thread& t : threads) t.join();
    if (failure) std::rethrow_exception(failure);
  }
  for (const SegmentBound& seg : out.segments) {
    out.performance_index += seg.performance_index;
    out.converged = out.converged && seg.converged;
    out.gap += seg.last_predicted_decrease * seg.optimised_cost;
  }
  return out;
}

}  // namespace aero
