#pragma once
// The loop's topology, said once: which roles take part, and which topics each writes and
// reads. The start barrier's expectations (who must have matched whom before period 0) and
// the DDS-Security grants (what each identity may publish and subscribe) are both derived
// from this table (run_plan.h); neither says it again.
#include <cstdint>
#include <string>
#include <vector>

#include "aero/loop/start_barrier.h"

namespace aero::plan {

enum class Role { kPlant, kEstimator, kSetpoint, kRecorder, kController, kOperator };

struct Link {
  Role role;
  const char* topic;
  bool writes;
  // Part of the start barrier: both ends matched before period 0. The others (the barrier's
  // own aero/peers, the operator's aero/select) are granted but not waited for.
  bool awaited;
};

// Every link of every role, in the order the grants list them.
const std::vector<Link>& links();

// "plant", "estimator", "setpoint", "recorder", "operator"; a controller's is "controller".
std::string role_name(Role role);

// A process of the run: its role and, for a controller, the id it answers under.
struct Member {
  Role role;
  std::string id;  // a controller's wire id, else empty
  // Its name in the start barrier: "plant", ..., "controller/<id>".
  std::string process() const;
};

// The processes of a run with these controller ids, in start order: recorder, setpoint,
// estimator, the controllers, the plant.
std::vector<Member> members(const std::vector<std::string>& wire_ids);

// How many peers a process of `role` must match on one end of `topic` before period 0, in a
// run of `controllers` controller ids (0: not an awaited link of that role).
std::uint32_t peers_needed(Role role, const std::string& topic, bool writes,
                           std::size_t controllers);

// The start barrier of those processes: every awaited link of each, with as many peers as the
// run has processes on its other end.
loop::StartBarrier start_barrier(const std::vector<std::string>& wire_ids);

// The processes on the other end of `topic` from a writer (its readers) or a reader (its
// writers), in words for a process left waiting: "the plant", "the recorder", "a controller".
std::vector<std::string> counterparts(const std::string& topic, bool is_writer);

// What one identity may do: the topics it publishes and subscribes to but aero/command, which
// has a rule of its own, in partitions (a controller publishes in its own only).
struct Grant {
  std::string identity;  // "plant", ..., "controller.<id>"
  std::vector<std::string> publish, subscribe;
  std::string command_publish;    // a partition, or empty
  std::string command_subscribe;  // a partition pattern, or empty
};

// The grant of a role ("plant", "operator", "controller.<id>"); throws std::invalid_argument
// for a name that is no role or a controller id that is not valid (loop::valid_controller_id).
Grant grant(const std::string& identity);

// The identities of a lab that can run these controllers: the roles, then controller.<id>.
std::vector<std::string> lab_identities(const std::vector<std::string>& controller_ids);

}  // namespace aero::plan
