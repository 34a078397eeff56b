#pragma once
// Estimators by configuration: deploy/config/estimators/NAME.pbtxt (aero.config.
// EstimatorConfig, common/config/estimation.proto) → a StateEstimator.
#include <memory>
#include <string>
#include <vector>

#include "aero/config/estimation.pb.h"
#include "aero/estimation/estimator.h"
#include "aero/estimation/kalman.h"

namespace aero {

struct LoadedEstimator {
  std::string name;
  std::string algorithm;  // "passthrough", "kalman", "finite_difference"
  std::string path;
  PassthroughConfig passthrough;
  KalmanConfig kalman;  // design model loaded from kalman.design_model
  config::EstimatorConfig proto;
};

// `path_or_name`: a .pbtxt file or a name in config_dir/estimators/. Throws
// config::ConfigError naming file, line and field.
LoadedEstimator load_estimator_config(const std::string& path_or_name,
                                      const std::string& config_dir);

std::unique_ptr<StateEstimator> make_estimator(const LoadedEstimator& loaded);
std::unique_ptr<StateEstimator> make_estimator(const std::string& path_or_name,
                                               const std::string& config_dir);

std::vector<std::string> known_estimators();

}  // namespace aero
