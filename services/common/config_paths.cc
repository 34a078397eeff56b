#include "config_paths.h"

#include <spdlog/spdlog.h>

#include "aero/cli/config_dir.h"

namespace aero::service {
namespace {

// --config-dir of this process, if given.
std::string& config_dir_option() {
  static std::string dir;
  return dir;
}

}  // namespace

void set_config_dir_option(const std::string& dir) { config_dir_option() = dir; }

std::string config_dir() {
  const std::string dir = cli::config_dir(config_dir_option());
  static bool said = false;  // once: which configs a process runs on is worth one line
  if (!said) spdlog::info("configs from {}", dir);
  said = true;
  return dir;
}

std::string resolve_config(const std::string& name_or_path, const std::string& subdir) {
  if (cli::is_config_path(name_or_path)) return name_or_path;
  return cli::resolve_config(name_or_path, subdir, config_dir());
}

}  // namespace aero::service
