#pragma once
// Where a program finds its configs, the one resolver of every program and tool. No path is
// compiled in: the build tree's bin/ (and tools/) find build/etc/aero (and build/tools/etc/aero),
// links to deploy/config made by CMake, the same way an installed bin/ finds <prefix>/etc/aero.
#include <string>

#include "aero/cli/args.h"

namespace aero::cli {

// --config-dir DIR, for every program that reads configs.
Option config_dir_option();

// The configs: `told` (--config-dir) if not empty, else $AERO_CONFIG_DIR, else etc/aero beside
// the program's bin/, else /etc/aero. Throws config::ConfigError naming a directory it was told
// that is not there (never a fall-back to another), or where it looked.
std::string config_dir(const std::string& told);
// A tool's: config_dir(args.get("--config-dir")); refused, exits 2 saying why.
std::string config_dir(const Args& args);

// Whether `name_or_path` names a file (has a '/' or ends in ".pbtxt"), not a config by name.
bool is_config_path(const std::string& name_or_path);
// "NAME" → dir/subdir/NAME.pbtxt; a path with '/' or ending in ".pbtxt" is used as given.
std::string resolve_config(const std::string& name_or_path, const std::string& subdir,
                           const std::string& dir);

}  // namespace aero::cli
