#pragma once
// Plant models from deploy/config/plant/*.pbtxt (schema: aero_config.proto, PlantConfig).
#include <memory>
#include <optional>
#include <string>

#include "aero/config/aero_config.pb.h"
#include "aero/model/linear_model.h"
#include "aero/model/nonlinear_model.h"

namespace aero::config {

struct LoadedPlant {
  std::string name;
  std::string path;
  std::shared_ptr<const aero::PlantModel> model;
  std::optional<aero::NonlinearParams> nonlinear;  // set for a nonlinear model
  std::optional<SystemMatrix> a;                   // set for a linear model
  std::optional<InputMatrix> b;
  aero::config::PlantConfig proto;
};

// Throws ConfigError naming file, line and field.
LoadedPlant load_plant(const std::string& path);

}  // namespace aero::config
