#include "aero/tuner/bound_cache.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "aero/config/text_proto.h"

namespace aero::tuner {
namespace {

std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 0xcbf29ce484222325ULL) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

// The text of a named config (a file, or NAME in config_dir/kind), or the name itself.
std::string text_of(const std::string& config_dir, const std::string& kind,
                    const std::string& name) {
  for (const std::string& f : {name, config_dir + "/" + kind + "/" + name + ".pbtxt"}) {
    if (std::filesystem::is_regular_file(f)) return config::read_file(f);
  }
  return name;
}

std::string key_of(const TuneCase& c, const std::vector<LoadedController>& anchors,
                   const RunSetup& setup, const BoundOptions& o) {
  std::ostringstream k;
  k << kBoundMethodVersion << '\0' << config::read_file(c.loaded.spec.plant_file) << '\0'
    << config::read_file(c.loaded.spec.scenario_file) << '\0'
    << text_of(setup.config_dir, "sensors", setup.sensors) << '\0'
    << text_of(setup.config_dir, "estimators", setup.estimator) << '\0'
    << (setup.noise_seed ? std::to_string(*setup.noise_seed) : "-") << '\0' << o.voltage_limit_v
    << ' ' << o.hold_periods << ' ' << o.tail_periods << ' ' << o.max_sqp_iterations << ' '
    << o.tolerance << ' ' << o.absolute_tolerance << ' ' << o.state_step << ' ' << o.input_step_v;
  for (const LoadedController& a : anchors) k << '\0' << a.id << '\0' << a.text;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a(k.str())));
  return hex;
}

}  // namespace

std::string default_bound_cache() {
  if (const char* d = std::getenv("AERO_CACHE_DIR"); d && *d) return std::string(d) + "/bounds";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/aero/bounds";
  return "";
}

void bound_cases_cached(std::vector<TuneCase>& cases, const std::vector<LoadedController>& anchors,
                        const RunSetup& setup, const BoundOptions& options, const std::string& dir,
                        const std::function<void(const std::string&)>& say) {
  for (TuneCase& c : cases) {
    const std::string file = dir.empty() ? "" : dir + "/" + key_of(c, anchors, setup, options);
    if (!file.empty()) {
      std::ifstream in(file);
      int converged = 0, exact = 0;
      if (in >> c.bound >> converged >> exact >> c.bound_relative_gap >> c.anchor) {
        c.bound_converged = converged != 0;
        c.bound_exact = exact != 0;
        if (say) say("bound on " + c.loaded.spec.name + " from " + file);
        continue;
      }
    }
    std::vector<TuneCase> one;
    one.push_back(c);
    bound_cases(one, anchors, setup, options, say);
    c = std::move(one[0]);
    if (!file.empty()) {
      std::filesystem::create_directories(dir);
      const std::string tmp = file + ".tmp";
      {
        std::ofstream out(tmp);
        out.precision(17);
        out << c.bound << ' ' << int(c.bound_converged) << ' ' << int(c.bound_exact) << ' '
            << c.bound_relative_gap << ' ' << c.anchor << '\n';
      }
      std::filesystem::rename(tmp, file);
    }
  }
}

}  // namespace aero::tuner
