#pragma once
#include <string>

#include "aero/config/aero_config.pb.h"
#include "aero/scenario/setpoint_schedule.h"

namespace aero::config {

// deploy/config/scenarios/NAME.pbtxt → Scenario. Throws ConfigError naming file, line, field.
Scenario load_scenario(const std::string& path, aero::config::ScenarioConfig* proto_out = nullptr);

}  // namespace aero::config
