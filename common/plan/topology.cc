#include "aero/plan/topology.h"

#include <algorithm>
#include <stdexcept>

#include "aero/loop/command_authority.h"
#include "aero/secure/security_files.h"

namespace aero::plan {
namespace {

constexpr const char* kCommand = "aero/command";
constexpr bool W = true, R = false;

std::vector<Link> make_links() {
  using RL = Role;
  std::vector<Link> l;
  const auto add = [&](Role r, const char* t, bool writes, bool awaited) {
    l.push_back({r, t, writes, awaited});
  };
  // The plant: sensors, the applied input and the run's status out; commands and the
  // operator's selects in; the barrier's reports (aero/peers) both ways.
  for (const char* t : {"aero/sensors", "aero/applied", "aero/status"}) add(RL::kPlant, t, W, true);
  add(RL::kPlant, "aero/peers", W, false);
  add(RL::kPlant, "aero/select", R, false);
  add(RL::kPlant, "aero/peers", R, false);
  add(RL::kPlant, kCommand, R, true);
  add(RL::kEstimator, "aero/state", W, true);
  add(RL::kEstimator, "aero/peers", W, false);
  add(RL::kEstimator, "aero/sensors", R, true);
  add(RL::kEstimator, "aero/status", R, true);
  add(RL::kSetpoint, "aero/setpoint", W, true);
  add(RL::kSetpoint, "aero/peers", W, false);
  add(RL::kSetpoint, "aero/status", R, true);
  add(RL::kRecorder, "aero/peers", W, false);
  for (const char* t :
       {"aero/sensors", "aero/state", "aero/applied", "aero/setpoint", "aero/status"}) {
    add(RL::kRecorder, t, R, true);
  }
  add(RL::kRecorder, kCommand, R, true);
  add(RL::kOperator, "aero/select", W, false);
  add(RL::kOperator, "aero/status", R, false);
  add(RL::kController, "aero/peers", W, false);
  add(RL::kController, "aero/state", R, true);
  // Granted, not waited for: the applied input reaches a controller inside its state.
  add(RL::kController, "aero/applied", R, false);
  add(RL::kController, "aero/setpoint", R, true);
  add(RL::kController, "aero/status", R, true);
  add(RL::kController, kCommand, W, true);
  return l;
}

// The processes of the run of each role: one of each but the controllers.
std::uint32_t count_of(Role role, std::size_t controllers) {
  if (role == Role::kController) return static_cast<std::uint32_t>(controllers);
  return role == Role::kOperator ? 0 : 1;
}

}  // namespace

const std::vector<Link>& links() {
  static const std::vector<Link> kLinks = make_links();
  return kLinks;
}

std::string role_name(Role role) {
  switch (role) {
    case Role::kPlant:
      return "plant";
    case Role::kEstimator:
      return "estimator";
    case Role::kSetpoint:
      return "setpoint";
    case Role::kRecorder:
      return "recorder";
    case Role::kController:
      return "controller";
    case Role::kOperator:
      return "operator";
  }
  return "";
}

std::string Member::process() const {
  return role == Role::kController ? loop::StartBarrier::controller_process(id) : role_name(role);
}

std::vector<Member> members(const std::vector<std::string>& wire_ids) {
  std::vector<Member> out = {{Role::kRecorder, ""}, {Role::kSetpoint, ""}, {Role::kEstimator, ""}};
  for (const auto& id : wire_ids) out.push_back({Role::kController, id});
  out.push_back({Role::kPlant, ""});
  return out;
}

std::uint32_t peers_needed(Role role, const std::string& topic, bool writes,
                           std::size_t controllers) {
  const auto& all = links();
  const bool awaited = std::any_of(all.begin(), all.end(), [&](const Link& l) {
    return l.role == role && l.topic == topic && l.writes == writes && l.awaited;
  });
  if (!awaited) return 0;
  std::uint32_t n = 0;
  for (const Link& l : all) {
    if (l.awaited && l.topic == topic && l.writes != writes) n += count_of(l.role, controllers);
  }
  return n;
}

loop::StartBarrier start_barrier(const std::vector<std::string>& wire_ids) {
  loop::StartBarrier b;
  for (const Member& m : members(wire_ids)) {
    for (const Link& l : links()) {
      if (l.role != m.role || !l.awaited) continue;
      b.expect({m.process(), l.topic, l.writes},
               peers_needed(m.role, l.topic, l.writes, wire_ids.size()));
    }
  }
  return b;
}

std::vector<std::string> counterparts(const std::string& topic, bool is_writer) {
  std::vector<std::string> out;
  // In the order of the barrier's process names (controller/..., estimator, plant, ...).
  for (Role r :
       {Role::kController, Role::kEstimator, Role::kPlant, Role::kRecorder, Role::kSetpoint}) {
    for (const Link& l : links()) {
      if (l.role == r && l.awaited && l.topic == topic && l.writes != is_writer) {
        out.push_back(r == Role::kController ? "a controller" : "the " + role_name(r));
        break;
      }
    }
  }
  return out;
}

Grant grant(const std::string& identity) {
  const std::string prefix = secure::controller_identity("");
  Role role;
  std::string id;
  if (identity.compare(0, prefix.size(), prefix) == 0 && identity.size() > prefix.size()) {
    role = Role::kController;
    id = identity.substr(prefix.size());
    if (!loop::valid_controller_id(id)) {
      throw std::invalid_argument("controller id '" + id +
                                  "' must be 1 to 32 characters of A-Z a-z 0-9 _ - (it names a "
                                  "DDS partition)");
    }
  } else {
    const Role named[] = {Role::kPlant, Role::kEstimator, Role::kSetpoint, Role::kRecorder,
                          Role::kOperator};
    const auto it = std::find_if(std::begin(named), std::end(named),
                                 [&](Role r) { return role_name(r) == identity; });
    if (it == std::end(named))
      throw std::invalid_argument("no permissions for role '" + identity + "'");
    role = *it;
  }
  Grant g;
  g.identity = identity;
  for (const Link& l : links()) {
    if (l.role != role) continue;
    if (l.topic == std::string(kCommand)) {
      (l.writes ? g.command_publish : g.command_subscribe) =
          l.writes ? loop::command_partition(id) : loop::kCommandPartitionPattern;
    } else {
      (l.writes ? g.publish : g.subscribe).push_back(l.topic);
    }
  }
  return g;
}

std::vector<std::string> lab_identities(const std::vector<std::string>& controller_ids) {
  std::vector<std::string> out;
  for (Role r :
       {Role::kPlant, Role::kEstimator, Role::kSetpoint, Role::kRecorder, Role::kOperator}) {
    out.push_back(role_name(r));
  }
  for (const auto& id : controller_ids) out.push_back(secure::controller_identity(id));
  return out;
}

}  // namespace aero::plan
