#pragma once
// The estimator comparison (docs/ESTIMATION.md) over a scenario (Test 1) in closed loop with a
// controller: for each estimator, (a) its own closed-loop run, the controller acting on its
// estimate, and (b) a shadow run on the sensor stream of the reference estimator's run, so
// that all estimators are compared on the very same readings against the same truth.
#include <optional>
#include <string>
#include <vector>

#include "aero/studies/evaluation.h"

namespace aero {

struct EstimatorStudySpec {
  std::string config_dir;  // deploy/config
  std::string scenario = "scenarios/test1.pbtxt";
  std::string plant = "plant/nonlinear.pbtxt";
  std::string sensors = "aero";  // name or file
  std::string controller = "controllers/cascade.pbtxt";
  std::vector<std::string> estimators = {"passthrough", "passthrough_calibrated", "kalman",
                                         "kalman_encoder_only", "finite_difference"};
  std::string reference = "kalman";  // whose run gives the shadow sensor stream
  std::optional<std::uint64_t> seed;
  double bias_after_s = 10.0;  // bias error is judged from this time on
};

struct EstimatorStudyRow {
  std::string estimator;
  StateErrors closed_loop;         // in its own closed-loop run
  StateErrors shadow;              // on the reference run's readings
  double performance_index = 0.0;  // Eq. 159 of its own run
  EstimatorCounters counters;
  std::uint64_t saturated_steps = 0;
};

struct EstimatorStudy {
  std::vector<EstimatorStudyRow> rows;
  double ideal_performance_index = 0.0;  // ideal sensors + passthrough: the reference PI
  double pitch_step_rad = 0.0, yaw_step_rad = 0.0;
  // Kalman gyro bias of the reference run: max |b̂ − b| / |b| per axis from bias_after_s
  // on, and the true and estimated bias at the end.
  Eigen::Vector3d bias_relative_error_max = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_true_end = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_estimate_end = Eigen::Vector3d::Zero();
  std::uint64_t steps = 0;
};

// Throws config::ConfigError on a bad file; std::invalid_argument when `reference` is not a
// Kalman estimator among `estimators`.
EstimatorStudy run_estimator_study(const EstimatorStudySpec& spec);

}  // namespace aero
