#include "aero/config/scenario_loader.h"

#include <algorithm>
#include <cmath>

#include "aero/config/rules.h"
#include "aero/config/text_proto.h"
#include "aero/model/types.h"

namespace aero::config {

// Each value's range is the schema's rule (check_rules); what is left here is what one
// entry means against the others: a step or an action after the end is never reached.
aero::Scenario load_scenario(const std::string& path, aero::config::ScenarioConfig* proto_out) {
  aero::config::ScenarioConfig proto;
  const TextProtoFile file(path, &proto);
  check_rules(file, proto);
  aero::Scenario s;
  s.name = proto.name();
  s.duration_s = proto.duration_s();
  s.period_s = proto.period_s();
  if (s.period_s >= s.duration_s) file.fail("period_s", "must be shorter than duration_s");
  std::vector<aero::SetpointStep> steps;
  for (int i = 0; i < proto.steps_size(); ++i) {
    const auto& st = proto.steps(i);
    const std::string field = "steps[" + std::to_string(i) + "]";
    if (st.t_s() >= s.duration_s) {
      file.fail(field + ".t_s", "is at or after the end of the run (duration_s " +
                                    std::to_string(s.duration_s) + " s): it is never reached");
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
    if (sel.t_s() > s.duration_s) file.fail(field + ".t_s", "must be a time within the run");
    s.selects.push_back({std::llround(sel.t_s() * 1e9), {sel.order().begin(), sel.order().end()}});
  }
  std::stable_sort(s.selects.begin(), s.selects.end(),
                   [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; });
  if (proto_out) *proto_out = proto;
  return s;
}

}  // namespace aero::config
