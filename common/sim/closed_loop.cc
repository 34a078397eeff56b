#include "aero/sim/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "aero/loop/actuation_gate.h"
#include "aero/scoring/performance_index.h"

namespace aero {

ClosedLoopResult run_closed_loop(const Scenario& scenario, const PlantSimulator& plant,
                                 SensorModel& sensors, StateEstimator& estimator,
                                 Controller& controller, const ClosedLoopOptions& options) {
  if (plant.period_s() != scenario.period_s) {
    throw std::invalid_argument("run_closed_loop: the plant simulates periods of " +
                                std::to_string(plant.period_s()) + " s, the scenario has " +
                                std::to_string(scenario.period_s) + " s");
  }
  ClosedLoopResult result;
  PerformanceIndex pi;
  const std::int64_t period_ns = scenario.period_ns();
  const std::uint64_t steps = scenario.steps();
  if (options.keep_trace) result.trace.reserve(steps);
  PlantState plant_state = plant.at_rest(options.x0);
  InputVector applied = InputVector::Zero();
  for (std::uint64_t k = 0; k < steps; ++k) {
    const std::int64_t t_ns = static_cast<std::int64_t>(k) * period_ns;
    const StateVector x = plant_state.body();
    const SensorReading reading = sensors.measure(k, t_ns, x, applied);
    const Estimate estimate = estimator.update(reading);
    const Reference ref = scenario.schedule.at(t_ns);
    ControlInput in;
    in.k = k;
    in.period_s = scenario.period_s;
    in.x = estimate.x;
    in.reference = ref;
    in.applied = applied;
    // An invalid estimate is not published over DDS; the controller then never answers and
    // the plant applies the safe output. Mirror that here.
    const InputVector command =
        estimate.valid ? controller.step(in).u : InputVector(InputVector::Zero());
    const GatedInput gated = gate_command(command, options.voltage_limit_v);
    pi.add(ref, x[kPitch], x[kYaw], scenario.period_s);
    result.saturated_steps += gated.saturated ? 1 : 0;
    result.max_abs_pitch_rad = std::max(result.max_abs_pitch_rad, std::abs(x[kPitch]));
    if (options.keep_trace) {
      result.trace.push_back({k, t_ns * 1e-9, ref, x, estimate.x, gated.u});
    }
    plant.advance(plant_state, gated.u);
    applied = gated.u;
  }
  result.performance_index = pi.value();
  result.steps = steps;
  return result;
}

}  // namespace aero
