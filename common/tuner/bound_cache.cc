#include "aero/tuner/bound_cache.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "aero/config/text_proto.h"
#include "aero/util/parallel.h"

namespace aero::tuner {
namespace {

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string key_of(const LoadedCase& c, const BoundAnchor& anchor, const BoundOptions& o) {
  std::ostringstream k;
  k.precision(17);
  k << kBoundMethodVersion << '\0' << config::read_file(c.spec.plant_file) << '\0'
    << config::read_file(c.spec.scenario_file) << '\0' << o.voltage_limit_v << ' ' << o.hold_periods
    << ' ' << o.tail_periods << ' ' << o.max_sqp_iterations << ' ' << o.tolerance << ' '
    << o.absolute_tolerance << ' ' << o.state_step << ' ' << o.input_step_v << '\0' << anchor.name;
  const std::string text = k.str();
  std::uint64_t h = fnv1a(text.data(), text.size(), 0xcbf29ce484222325ULL);
  for (const InputVector& u : anchor.commands) h = fnv1a(u.data(), 2 * sizeof(double), h);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.5g", v);
  return buf;
}

}  // namespace

std::string default_bound_cache() {
  if (const char* d = std::getenv("AERO_CACHE_DIR"); d && *d) return std::string(d) + "/bounds";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/aero/bounds";
  return "";
}

PerformanceBound cached_anchored_bound(const LoadedCase& c, const std::vector<NamedRun>& runs,
                                       const BoundOptions& options, const std::string& dir,
                                       bool* from_cache) {
  if (from_cache) *from_cache = false;
  const NamedRun* best = nullptr;
  for (const NamedRun& r : runs) {
    if (std::isfinite(r.run->performance_index) &&
        (!best || r.run->performance_index < best->run->performance_index)) {
      best = &r;
    }
  }
  if (!best || dir.empty()) return anchored_bound(c, runs, options);
  const std::string file = dir + "/" + key_of(c, anchor_of(best->name, *best->run), options);
  {
    std::ifstream in(file);
    PerformanceBound b;
    int converged = 0;
    std::string anchored, chained;
    if (in >> b.performance_index >> converged >> b.gap >> b.anchor_index >> anchored >> chained >>
        b.anchor) {
      b.converged = converged != 0;
      b.anchored_index = std::strtod(anchored.c_str(), nullptr);
      b.chained_index = std::strtod(chained.c_str(), nullptr);
      if (from_cache) *from_cache = true;
      return b;
    }
  }
  PerformanceBound b = anchored_bound(c, runs, options);
  std::filesystem::create_directories(dir);
  const std::string tmp = file + ".tmp";
  {
    std::ofstream out(tmp);
    out.precision(17);
    out << b.performance_index << ' ' << int(b.converged) << ' ' << b.gap << ' ' << b.anchor_index
        << ' ' << b.anchored_index << ' ' << b.chained_index << ' ' << b.anchor << '\n';
  }
  std::filesystem::rename(tmp, file);
  return b;
}

void bound_cases(std::vector<TuneCase>& cases, const std::vector<LoadedController>& anchors,
                 const RunSetup& setup, const BoundOptions& options, const std::string& dir,
                 const std::function<void(const std::string&)>& say) {
  for (TuneCase& c : cases) {
    std::vector<ClosedLoopResult> runs(anchors.size());
    util::parallel_for(static_cast<int>(anchors.size()), std::max(1, options.jobs),
                       [&](int i) { runs[i] = run_case(c.loaded, anchors[i], setup, true); });
    std::vector<NamedRun> named;
    for (std::size_t i = 0; i < anchors.size(); ++i) named.push_back({anchors[i].id, &runs[i]});
    bool cached = false;
    const PerformanceBound b = cached_anchored_bound(c.loaded, named, options, dir, &cached);
    c.bound = b.performance_index;
    c.bound_converged = b.converged;
    c.bound_exact = bound_is_exact(c.loaded.plant.params);
    c.bound_relative_gap = b.relative_gap();
    c.anchor = b.anchor;
    if (say) {
      say("bound on " + c.loaded.spec.name + ": " + fmt(b.performance_index) +
          (c.bound_exact ? "" : " (an upper estimate)") +
          (b.converged ? "" : ", not converged, gap " + fmt(100.0 * b.relative_gap()) + " %") +
          ", anchored on " + b.anchor + " " + fmt(b.anchor_index) +
          (cached ? " (from " + dir + ")" : ""));
    }
  }
}

}  // namespace aero::tuner
