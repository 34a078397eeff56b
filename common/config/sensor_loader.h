#pragma once
// Sensor models by configuration: deploy/config/sensors/NAME.pbtxt (aero.config.SensorParams)
// → a SensorModel for the simulated plant.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "aero/config/aero_config.pb.h"
#include "aero/estimation/aero_sensors.h"

namespace aero::config {

struct LoadedSensors {
  std::string name;
  std::string path;
  aero::AeroSensorConfig config;
  SensorParams proto;
};

// Reads and validates a sensor file. Throws ConfigError naming file, line and field.
LoadedSensors load_sensors(const std::string& path);

// A path when it ends in ".pbtxt" or names a directory; otherwise
// config_dir/<kind>/<name>.pbtxt (kind: "sensors", "estimators", ...).
std::string resolve_config_path(const std::string& path_or_name, const std::string& config_dir,
                                const std::string& kind);

}  // namespace aero::config

namespace aero {

// "aero", "ideal" or a file. `seed` replaces the file's seed (e.g. one per run of a sweep).
std::unique_ptr<SensorModel> make_sensor_model(const std::string& path_or_name,
                                               const std::string& config_dir,
                                               std::optional<std::uint64_t> seed = std::nullopt);

}  // namespace aero
