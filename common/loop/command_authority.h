#pragma once
// Who may speak for which controller. A controller's commands go out in a DDS partition of its
// own, "aero.controller.<id>"; the permissions document of controller X lets it publish
// aero/command in partition aero.controller.X only, so with DDS-Security a writer's partition
// is bound to its certificate (docs/DESIGN.md, "DDS-Security"). The plant and the recorder
// read every partition of that form and take a command only when the id inside the sample is
// the id its writer is bound to: a certified controller B that writes controller_id "A" is
// refused, whatever its permissions.
//
// Pure functions: the partitions of a writer come from discovery (dds/participant.h).
#include <optional>
#include <string>
#include <vector>

namespace aero::loop {

inline constexpr const char* kCommandPartitionPrefix = "aero.controller.";
// What the plant and the recorder subscribe to: every controller's partition.
inline constexpr const char* kCommandPartitionPattern = "aero.controller.*";

// A controller id is at most 32 characters of [A-Za-z0-9_-]: it goes into a partition name and
// a permissions pattern, where '*', '?', '[' would be wildcards that match other ids.
bool valid_controller_id(const std::string& id);

std::string command_partition(const std::string& id);

// The ids a controller answers under on the loop: its own, or for a self-tuning controller one
// per slot, "<id>-a" (in charge at the start) and "<id>-b" (its shadow), from one process. Said
// here only: the run's loader, the planner and the controller process ask this.
std::vector<std::string> wire_ids(const std::string& id, bool self_tuning);

// The controller id a writer is bound to by its partitions: exactly one partition, of the form
// aero.controller.<valid id>; otherwise none (no partition, several, a wildcard, another form).
std::optional<std::string> bound_controller(const std::vector<std::string>& partitions);

enum class Authority { kOwn, kImpostor, kUnbound };

// A command claiming `claimed_id` from a writer bound to `bound`: its own id, another's, or
// from a writer bound to none.
inline Authority authority(const std::optional<std::string>& bound, const std::string& claimed_id) {
  if (!bound) return Authority::kUnbound;
  return *bound == claimed_id ? Authority::kOwn : Authority::kImpostor;
}

}  // namespace aero::loop
