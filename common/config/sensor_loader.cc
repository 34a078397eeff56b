#include "aero/config/sensor_loader.h"

#include "aero/config/rules.h"
#include "aero/config/text_proto.h"

namespace aero::config {

std::string resolve_config_path(const std::string& path_or_name, const std::string& config_dir,
                                const std::string& kind) {
  const bool is_path =
      path_or_name.find('/') != std::string::npos ||
      (path_or_name.size() > 6 && path_or_name.compare(path_or_name.size() - 6, 6, ".pbtxt") == 0);
  if (is_path) return path_or_name;
  return config_dir + "/" + kind + "/" + path_or_name + ".pbtxt";
}

LoadedSensors load_sensors(const std::string& path) {
  LoadedSensors out;
  out.path = path;
  const TextProtoFile file(path, &out.proto);
  check_rules(file, out.proto);
  const SensorParams& p = out.proto;
  out.name = p.name();
  aero::AeroSensorConfig& c = out.config;
  c.pitch_counts_per_rev = p.pitch_counts_per_rev();
  c.yaw_counts_per_rev = p.yaw_counts_per_rev();
  c.gyro_present = p.gyro_present();
  c.gyro_noise_rad_s = p.gyro_noise_rad_s();
  c.gyro_bias_walk_rad_s_sqrt_s = p.gyro_bias_walk_rad_s_sqrt_s();
  for (int i = 0; i < p.gyro_bias_initial_rad_s_size(); ++i) {
    c.gyro_bias_initial_rad_s[i] = p.gyro_bias_initial_rad_s(i);
  }
  c.seed = p.seed();
  return out;
}

}  // namespace aero::config

namespace aero {

std::unique_ptr<SensorModel> make_sensor_model(const std::string& path_or_name,
                                               const std::string& config_dir,
                                               std::optional<std::uint64_t> seed) {
  config::LoadedSensors loaded =
      config::load_sensors(config::resolve_config_path(path_or_name, config_dir, "sensors"));
  if (seed) loaded.config.seed = *seed;
  return std::make_unique<AeroSensors>(loaded.config);
}

}  // namespace aero
