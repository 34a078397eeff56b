#pragma once
// Controllers by configuration: deploy/config/controllers/NAME.pbtxt → a Controller.
#include <memory>
#include <string>
#include <vector>

#include "aero/config/aero_config.pb.h"
#include "aero/control/controller.h"

namespace aero {

struct LoadedController {
  std::string id;         // controller id on the wire
  std::string algorithm;  // "cascade", ...
  std::string path;
  aero::config::ControllerConfig proto;
  std::string text;  // the file's text: make_controller designs from it
};

// Reads and validates a controller file. Throws config::ConfigError (file, line, field).
LoadedController load_controller_config(const std::string& path);
// The same for a tuning's text that is not a file (a candidate of the tuner); `path` names it
// in messages and resolves nothing.
LoadedController load_controller_text(const std::string& path, const std::string& text);

// Builds the controller; `config_dir` resolves model paths named in the tuning (e.g. the
// design model). `design_model`, when given, is a plant file LQR and MPC are designed against
// instead of the tuning's (a linear model as it is; a nonlinear one, an identified model.pbtxt
// too, by its linear design, aero/model/linearise.h); the other algorithms have no design
// model. Throws config::ConfigError naming the parameter on an impossible design.
std::unique_ptr<Controller> make_controller(const LoadedController& loaded,
                                            const std::string& config_dir,
                                            const std::string& design_model = "");

// The algorithms this build knows.
std::vector<std::string> known_algorithms();

}  // namespace aero
