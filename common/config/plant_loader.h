#pragma once
// The one loader and writer of plant models (deploy/config/plant/*.pbtxt, identification's
// model.pbtxt; schema: aero_config.proto, PlantConfig): a body and its parts, the parameters
// of the one model (aero/model/plant_model.h). Every part a file names is flown; one the model
// does not have, or a value it cannot take, is refused naming file, line and field.
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "aero/config/aero_config.pb.h"
#include "aero/model/plant_model.h"

namespace aero::config {

struct LoadedPlant {
  std::string name;
  std::string path;
  PlantParams params;
  std::shared_ptr<const PlantModel> model;
  std::optional<SystemMatrix> a;  // a linear body's A and B (design models)
  std::optional<InputMatrix> b;
  aero::config::PlantConfig proto;
  std::map<std::string, double> uncertainty;  // identified values' posterior σ, by name
  bool rigid() const { return params.body == BodyKind::kRigid; }
};

// Throws ConfigError naming file, line and field.
LoadedPlant load_plant(const std::string& path);

// PlantConfig text of p. source(field) gives each value's source ("" leaves it out); the
// parts that are on become `effects` entries; `uncertainty` the posterior σ of values.
using SourceOf = std::function<std::string(const std::string& field)>;
std::string plant_text(const PlantParams& p, const std::string& name,
                       const std::string& description, const SourceOf& source = {},
                       const std::map<std::string, double>& uncertainty = {});

}  // namespace aero::config
