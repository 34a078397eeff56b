#pragma once
// Estimation error against the simulator's truth: record one closed-loop run's sensor stream
// with its truth, replay it through any estimator, and summarise the errors per state
// component. Also the synthetic sensor stream `tools/aero bench` times.
#include <array>
#include <vector>

#include "aero/estimation/aero_sensors.h"
#include "aero/estimation/estimator.h"
#include "aero/sim/closed_loop.h"

namespace aero {

struct ErrorStats {
  double rms = 0.0;
  double max_abs = 0.0;
};

// Errors of x̂ − x per component (kPitch, kYaw, kPitchRate, kYawRate) over samples [from, n).
// Samples whose estimate is invalid are left out (they are never published).
struct StateErrors {
  std::array<ErrorStats, 4> component;
  std::size_t samples = 0;
};
StateErrors state_errors(const std::vector<StateVector>& truth,
                         const std::vector<Estimate>& estimates, std::size_t from = 0);
StateErrors state_errors(const std::vector<TraceSample>& trace, std::size_t from = 0);

// One closed-loop run with the readings, the true state at each reading and the true gyro
// bias, so that other estimators can be run on the very same sensor stream afterwards.
struct RecordedRun {
  ClosedLoopResult result;  // with the trace
  std::vector<SensorReading> readings;
  std::vector<StateVector> truth;
  std::vector<Eigen::Vector3d> gyro_bias_rad_s;
};
RecordedRun run_recorded(const Scenario& scenario, const PlantSimulator& plant,
                         AeroSensors& sensors, StateEstimator& estimator, Controller& controller,
                         const ClosedLoopOptions& options = {});

// Runs an estimator (after reset) over recorded readings.
std::vector<Estimate> replay(StateEstimator& estimator, const std::vector<SensorReading>& readings);

// A realistic sensor stream without a plant: smooth pitch and yaw sweeps through the sensor
// model, for timing update() (no I/O, deterministic).
std::vector<SensorReading> bench_readings(std::size_t samples, const AeroSensorConfig& sensors,
                                          double period_s = 0.002);

}  // namespace aero
