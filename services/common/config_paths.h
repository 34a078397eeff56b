#pragma once
// Where a service finds its configs: its --config-dir, else cli::config_dir's search.
#include <string>

namespace aero::service {

// This process's configs: cli::config_dir (aero/cli/config_dir.h) of its --config-dir, said
// once in the log. Throws config::ConfigError as that does.
std::string config_dir();

// "NAME" → config_dir()/subdir/NAME.pbtxt; a path with '/' or ending in ".pbtxt" as given.
std::string resolve_config(const std::string& name_or_path, const std::string& subdir);

// Args sets it from --config-dir (every service takes the option).
void set_config_dir_option(const std::string& dir);

}  // namespace aero::service
