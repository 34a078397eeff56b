#include "aero/service/shadow_prediction.h"

#include "aero/config/controller_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/service/config_paths.h"

namespace aero::service {

std::shared_ptr<const PlantModel> prediction_model(const std::string& plant_path) {
  return config::load_plant(plant_path).model;
}

std::unique_ptr<ShadowPredictor> make_shadow_predictor(const std::string& controller_config,
                                                       std::shared_ptr<const PlantModel> model,
                                                       const SetpointSchedule& schedule,
                                                       double period_s,
                                                       const std::string& design_model) {
  auto controller =
      make_controller(load_controller_config(controller_config), config_dir(), design_model);
  ShadowPredictorConfig pc;
  pc.period_s = period_s;
  return std::make_unique<ShadowPredictor>(std::move(controller), std::move(model), schedule, pc);
}

}  // namespace aero::service
