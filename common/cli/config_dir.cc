#include "aero/cli/config_dir.h"

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "aero/config/text_proto.h"

namespace aero::cli {

Option config_dir_option() {
  return {"--config-dir", "DIR", "",
          "the configs (plant/, scenarios/, controllers/, ...); default $AERO_CONFIG_DIR, else "
          "<prefix>/etc/aero beside this program, else /etc/aero"};
}

// The search path (README, "Deploying"): what the process is told first, then what it finds
// beside itself, so an installed program never reads the build tree.
std::string config_dir(const std::string& told) {
  namespace fs = std::filesystem;
  const auto checked = [](const std::string& dir, const std::string& by) {
    if (!fs::is_directory(dir)) {
      throw config::ConfigError(by + " " + dir + ": no such directory (the configs)");
    }
    return dir;
  };
  if (!told.empty()) return checked(told, "--config-dir");
  const char* env = std::getenv("AERO_CONFIG_DIR");
  if (env != nullptr && *env != '\0') return checked(env, "AERO_CONFIG_DIR");
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> search;
  if (!ec) search.push_back(exe.parent_path().parent_path() / "etc" / "aero");
  search.push_back("/etc/aero");
  std::string tried;
  for (const auto& dir : search) {
    if (fs::is_directory(dir)) return dir.string();
    tried += (tried.empty() ? "" : ", ") + dir.string();
  }
  throw config::ConfigError("no configs: give --config-dir DIR or AERO_CONFIG_DIR (looked in " +
                            tried + ")");
}

std::string config_dir(const Args& args) {
  try {
    return config_dir(args.get("--config-dir"));
  } catch (const config::ConfigError& e) {
    args.fail(e.what());
  }
}

bool is_config_path(const std::string& name_or_path) {
  const std::string ext = ".pbtxt";
  return name_or_path.find('/') != std::string::npos ||
         (name_or_path.size() > ext.size() &&
          name_or_path.compare(name_or_path.size() - ext.size(), ext.size(), ext) == 0);
}

std::string resolve_config(const std::string& name_or_path, const std::string& subdir,
                           const std::string& dir) {
  if (is_config_path(name_or_path)) return name_or_path;
  return dir + "/" + subdir + "/" + name_or_path + ".pbtxt";
}

}  // namespace aero::cli
