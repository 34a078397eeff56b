#include "aero/config/estimator_loader.h"

#include <stdexcept>

#include "aero/config/plant_loader.h"
#include "aero/config/rules.h"
#include "aero/config/sensor_loader.h"
#include "aero/config/text_proto.h"

namespace aero {
namespace {

KalmanConfig read_kalman(const config::TextProtoFile& file, const config::KalmanTuning& t,
                         const std::string& config_dir) {
  KalmanConfig c;
  const std::string model_path = config_dir + "/" + t.design_model();
  config::LoadedPlant plant;
  try {
    plant = config::load_plant(model_path);
  } catch (const config::ConfigError& e) {
    file.fail("kalman.design_model", std::string("cannot be loaded: ") + e.what());
  }
  if (!plant.a || !plant.b) {
    file.fail("kalman.design_model", "must be a linear model (A, B), e.g. plant/linear.pbtxt");
  }
  c.a = *plant.a;
  c.b = *plant.b;
  c.use_gyro = t.use_gyro();
  c.pitch_step_rad = encoder_step_rad(t.pitch_counts_per_rev());
  c.yaw_step_rad = encoder_step_rad(t.yaw_counts_per_rev());
  c.gyro_noise_rad_s = t.gyro_noise_rad_s();
  c.gyro_bias_walk_rad_s_sqrt_s = t.gyro_bias_walk_rad_s_sqrt_s();
  for (int i = 0; i < t.gyro_bias_initial_rad_s_size(); ++i) {
    c.gyro_bias_initial_rad_s[i] = t.gyro_bias_initial_rad_s(i);
  }
  c.gyro_bias_initial_std_rad_s = t.gyro_bias_initial_std_rad_s();
  c.accel_noise_rad_s2_sqrt_s = t.accel_noise_rad_s2_sqrt_s();
  c.disturbance_walk_rad_s2_sqrt_s = t.disturbance_walk_rad_s2_sqrt_s();
  c.initial_rate_std_rad_s = t.initial_rate_std_rad_s();
  c.initial_disturbance_std_rad_s2 = t.initial_disturbance_std_rad_s2();
  c.max_gap_s = t.max_gap_s();
  c.encoder_noise_counts = t.encoder_noise_counts();
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    // "KalmanConfig: <field> must ...": point at the field's line.
    std::string what = e.what();
    const auto colon = what.find(": ");
    std::string rest = colon == std::string::npos ? what : what.substr(colon + 2);
    file.fail("kalman." + rest.substr(0, rest.find(' ')), rest.substr(rest.find(' ') + 1));
  }
  return c;
}

}  // namespace

std::vector<std::string> known_estimators() {
  return {"passthrough", "kalman", "finite_difference"};
}

LoadedEstimator load_estimator_config(const std::string& path_or_name,
                                      const std::string& config_dir) {
  LoadedEstimator out;
  out.path = config::resolve_config_path(path_or_name, config_dir, "estimators");
  config::TextProtoFile file(out.path, &out.proto);
  config::check_rules(file, out.proto);
  const config::EstimatorConfig& p = out.proto;
  out.algorithm = p.algorithm();
  out.name = p.name().empty() ? p.algorithm() : p.name();
  if (out.algorithm == "passthrough") {
    out.passthrough.gyro_calibration_s = p.passthrough().gyro_calibration_s();
  } else if (out.algorithm == "kalman") {
    out.kalman = read_kalman(file, p.kalman(), config_dir);
  } else if (out.algorithm != "finite_difference") {
    std::string list;
    for (const auto& a : known_estimators()) list += (list.empty() ? "" : ", ") + a;
    file.fail("algorithm", "'" + out.algorithm + "' is not one of: " + list);
  }
  return out;
}

std::unique_ptr<StateEstimator> make_estimator(const LoadedEstimator& loaded) {
  if (loaded.algorithm == "passthrough") {
    return std::make_unique<PassthroughEstimator>(loaded.passthrough);
  }
  if (loaded.algorithm == "kalman") return std::make_unique<KalmanEstimator>(loaded.kalman);
  if (loaded.algorithm == "finite_difference") {
    return std::make_unique<FiniteDifferenceEstimator>();
  }
  throw config::ConfigError(loaded.path + ": unknown estimator algorithm '" + loaded.algorithm +
                            "'");
}

std::unique_ptr<StateEstimator> make_estimator(const std::string& path_or_name,
                                               const std::string& config_dir) {
  return make_estimator(load_estimator_config(path_or_name, config_dir));
}

}  // namespace aero
