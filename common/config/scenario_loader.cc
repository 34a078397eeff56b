#include "aero/config/scenario_loader.h"

#include <algorithm>
#include <cmath>

#include "aero/config/text_proto.h"
#include "aero/model/rig.h"

namespace aero::config {

aero::Scenario load_scenario(const std::string& path, aero::config::ScenarioConfig* proto_out) {
  aero::config::ScenarioConfig proto;
  TextProtoFile file(path, &proto);
  aero::Scenario s;
  s.name = proto.name();
  if (s.name.empty()) file.fail("name", "is missing");
  if (!proto.has_duration_s()) file.fail("duration_s", "is missing");
  s.duration_s = proto.duration_s();
  s.period_s = proto.period_s();
  if (!(s.duration_s > 0.0) || !std::isfinite(s.duration_s)) {
    file.fail("duration_s", "must be a positive number of seconds");
  }
  if (!(s.period_s >= 1e-4 && s.period_s <= 0.1)) {
    file.fail("period_s", "must be within [0.0001, 0.1] s");
  }
  std::vector<aero::SetpointStep> steps;
  for (int i = 0; i < proto.steps_size(); ++i) {
    const auto& st = proto.steps(i);
    const std::string field = "steps[" + std::to_string(i) + "]";
    if (!st.has_t_s() || !std::isfinite(st.t_s()) || st.t_s() < 0.0) {
      throw ConfigError(file.where("steps") + ": field '" + field + ".t_s' must be a time >= 0 s");
    }
    if (!std::isfinite(st.pitch_deg()) ||
        std::abs(deg_to_rad(st.pitch_deg())) > rig::kPitchStop_rad + 1e-12) {
      throw ConfigError(file.where("steps") + ": field '" + field +
                        ".pitch_deg' must be within ±60 deg (the mechanical stops)");
    }
    if (!std::isfinite(st.yaw_deg())) {
      throw ConfigError(file.where("steps") + ": field '" + field + ".yaw_deg' is not finite");
    }
    steps.push_back(
        {std::llround(st.t_s() * 1e9), {deg_to_rad(st.pitch_deg()), deg_to_rad(st.yaw_deg())}});
  }
  try {
    s.schedule = SetpointSchedule(std::move(steps));
  } catch (const std::invalid_argument& e) {
    file.fail("steps", e.what());
  }
  for (int i = 0; i < proto.selects_size(); ++i) {
    const auto& sel = proto.selects(i);
    const std::string field = "selects[" + std::to_string(i) + "]";
    if (!sel.has_t_s() || !(sel.t_s() >= 0.0) || sel.t_s() > s.duration_s) {
      throw ConfigError(file.where("selects") + ": field '" + field +
                        ".t_s' must be a time within the run");
    }
    if (sel.order_size() == 0) {
      throw ConfigError(file.where("selects") + ": field '" + field +
                        ".order' needs at least one controller id");
    }
    s.selects.push_back({std::llround(sel.t_s() * 1e9), {sel.order().begin(), sel.order().end()}});
  }
  std::stable_sort(s.selects.begin(), s.selects.end(),
                   [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; });
  if (proto_out) *proto_out = proto;
  return s;
}

}  // namespace aero::config
