#pragma once
// The whole loop in one process: plant → sensors → estimator → controller → gate → plant,
// in exactly the order the DDS services run it in lockstep, so that both give the same
// numbers (a test). Used by unit tests, the results table and shadow prediction.
#include <vector>

#include "aero/control/controller.h"
#include "aero/estimation/estimator.h"
#include "aero/estimation/sensor_model.h"
#include "aero/model/plant_simulator.h"
#include "aero/scenario/setpoint_schedule.h"

namespace aero {

struct TraceSample {
  std::uint64_t k;
  double t_s;
  Reference reference;
  StateVector x_true;
  StateVector x_estimate;
  InputVector u;  // applied over [t_k, t_k+1)
};

struct ClosedLoopResult {
  double performance_index = 0.0;
  std::uint64_t steps = 0;
  std::uint64_t saturated_steps = 0;
  double max_abs_pitch_rad = 0.0;
  std::vector<TraceSample> trace;  // empty unless asked for
};

struct ClosedLoopOptions {
  double voltage_limit_v = 24.0;
  bool keep_trace = false;
  StateVector x0 = StateVector::Zero();
};

// The plant simulates the scenario's period (else std::invalid_argument).
ClosedLoopResult run_closed_loop(const Scenario& scenario, const PlantSimulator& plant,
                                 SensorModel& sensors, StateEstimator& estimator,
                                 Controller& controller, const ClosedLoopOptions& options = {});

}  // namespace aero
