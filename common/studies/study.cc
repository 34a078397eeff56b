#include "aero/studies/study.h"

#include <algorithm>
#include <stdexcept>

#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/estimation/kalman.h"

namespace aero {

EstimatorStudy run_estimator_study(const EstimatorStudySpec& spec) {
  const std::string& dir = spec.config_dir;
  const Scenario scenario = config::load_scenario(dir + "/" + spec.scenario);
  const config::LoadedPlant plant_cfg = config::load_plant(dir + "/" + spec.plant);
  const PlantSimulator plant(plant_cfg.model, scenario.period_s);
  config::LoadedSensors sensors_cfg =
      config::load_sensors(config::resolve_config_path(spec.sensors, dir, "sensors"));
  if (spec.seed) sensors_cfg.config.seed = *spec.seed;
  const LoadedController controller_cfg = load_controller_config(dir + "/" + spec.controller);
  if (std::find(spec.estimators.begin(), spec.estimators.end(), spec.reference) ==
      spec.estimators.end()) {
    throw std::invalid_argument("run_estimator_study: reference '" + spec.reference +
                                "' is not among the estimators");
  }

  EstimatorStudy study;
  study.steps = scenario.steps();
  {
    IdealSensors ideal;
    PassthroughEstimator truth_passthrough;
    auto controller = make_controller(controller_cfg, dir);
    study.ideal_performance_index =
        run_closed_loop(scenario, plant, ideal, truth_passthrough, *controller).performance_index;
  }

  // Closed loop per estimator; the reference run's readings are kept.
  RecordedRun reference_run;
  for (const std::string& name : spec.estimators) {
    auto estimator = make_estimator(name, dir);
    auto controller = make_controller(controller_cfg, dir);
    AeroSensors sensors(sensors_cfg.config);
    study.pitch_step_rad = sensors.pitch_step_rad();
    study.yaw_step_rad = sensors.yaw_step_rad();
    RecordedRun run = run_recorded(scenario, plant, sensors, *estimator, *controller);
    EstimatorStudyRow row;
    row.estimator = name;
    row.closed_loop = state_errors(run.result.trace);
    row.performance_index = run.result.performance_index;
    row.counters = estimator->counters();
    row.saturated_steps = run.result.saturated_steps;
    study.rows.push_back(row);
    if (name == spec.reference) reference_run = std::move(run);
  }

  // Shadow: every estimator on the reference run's readings.
  for (EstimatorStudyRow& row : study.rows) {
    auto estimator = make_estimator(row.estimator, dir);
    const std::vector<Estimate> est = replay(*estimator, reference_run.readings);
    row.shadow = state_errors(reference_run.truth, est);
    if (row.estimator != spec.reference) continue;
    auto* kalman = dynamic_cast<KalmanEstimator*>(estimator.get());
    if (!kalman) {
      throw std::invalid_argument("run_estimator_study: reference '" + spec.reference +
                                  "' is not a Kalman estimator");
    }
    kalman->reset();
    const auto from = static_cast<std::uint64_t>(spec.bias_after_s / scenario.period_s);
    for (std::size_t i = 0; i < reference_run.readings.size(); ++i) {
      kalman->update(reference_run.readings[i]);
      if (i < from) continue;
      const Eigen::Vector3d b = reference_run.gyro_bias_rad_s[i];
      const Eigen::Vector3d rel =
          (kalman->gyro_bias_rad_s() - b).cwiseAbs().cwiseQuotient(b.cwiseAbs());
      study.bias_relative_error_max = study.bias_relative_error_max.cwiseMax(rel);
    }
    study.bias_true_end = reference_run.gyro_bias_rad_s.back();
    study.bias_estimate_end = kalman->gyro_bias_rad_s();
  }
  return study;
}

}  // namespace aero
