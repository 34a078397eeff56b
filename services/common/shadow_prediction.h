#pragma once
// A shadow predictor (common/sim/shadow_predictor.h) for one controller of a run, built from
// the files the run names: the controller's config and the plant model to predict on. The
// recorder's end-of-run prediction and the live view (aero_watch) build theirs here, so both
// predict with the same controller, model and gate.
#include <memory>
#include <string>

#include "aero/model/plant_model.h"
#include "aero/scenario/setpoint_schedule.h"
#include "aero/sim/shadow_predictor.h"

namespace aero::service {

// The plant model of a plant config file (deploy/config/plant/NAME.pbtxt). Throws
// config::ConfigError naming file, line and field.
std::shared_ptr<const PlantModel> prediction_model(const std::string& plant_path);

// Throws naming the file when the controller config cannot be loaded or cannot be cloned.
// design_model: the run's replacement of the LQR's and MPC's design model ("" none), so the
// copy is designed as the controller process designed itself.
std::unique_ptr<ShadowPredictor> make_shadow_predictor(const std::string& controller_config,
                                                       std::shared_ptr<const PlantModel> model,
                                                       const SetpointSchedule& schedule,
                                                       double period_s,
                                                       const std::string& design_model = "");

}  // namespace aero::service
