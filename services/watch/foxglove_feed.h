#pragma once
// What the live view sends to Foxglove (foxglove_server.h), from the samples the loop observer
// admits (service/loop_observer.h):
//   - every topic as a channel of its own, one per controller for aero/command: idl/aero.idl as
//     the omgidl schema, the samples' own CDR bytes, plant time as log time, as the MCAP export
//     has them (log/loop_channels.h). A controller's channel is advertised with its first
//     command and unadvertised when its writer has left the domain;
//   - the rig in 3D: aero/rig/transforms (foxglove.FrameTransforms, the measured pitch and yaw
//     and the set point's ghost, every kRigStep_ns of plant time) and aero/rig/scene
//     (foxglove.SceneUpdate: the base, the body, the ghost); aero/rig/angles, the same poses as
//     angles in degrees, for plots of the angles against the set point;
//   - the plant time as the server's time, and the plant's notable events as status messages.
// Called from the DDS side only (the watch node's poll, under its lock).
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "aero/foxglove/rig_scene.h"
#include "aero/loop/loop_event.h"
#include "foxglove_server.h"

namespace aero::watch {

// The topic a Foxglove client publishes a select on (with --operator), and its message:
// JSON {"order": ["lqr", "cascade"]} or {"order": "lqr,cascade"}, the first in charge.
inline constexpr const char* kSelectTopic = "aero/select";
// The order as aero_ctl select takes it ("lqr,cascade"); none, with `why`, for anything else.
std::optional<std::string> select_order_of(const std::string& json_payload, std::string& why);

class FoxgloveFeed {
 public:
  static constexpr std::int64_t kRigStep_ns = 20'000'000;  // 50 poses a plant second

  FoxgloveFeed(FoxgloveServer& server, std::int64_t period_ns);

  // An admitted sample of `topic` from `writer` (the controller id for aero/command).
  void sample(const std::string& topic, const std::string& writer, std::uint64_t k,
              std::int64_t t_ns, const std::string& cdr);
  // The measured pose at plant time t_ns, and the set point's then (none before the schedule
  // is in): a pose and the server's time every kRigStep_ns.
  void rig(std::int64_t t_ns, const foxglove::RigPose& measured,
           const std::optional<foxglove::RigPose>& reference);
  // A notable event of the plant, and how it reads.
  void event(const loop::LoopEvent& e, const std::string& text);
  // The controllers whose command writers are still on the domain: the channels of the others
  // go. The scene again for clients that came since (cheap: called a few times a second).
  void refresh(const std::set<std::string>& present);

 private:
  std::uint32_t topic_channel(const std::string& channel, const std::string& type);

  FoxgloveServer& server_;
  std::int64_t period_ns_;
  std::map<std::string, std::uint32_t> channels_;  // by channel name
  std::uint32_t transforms_ = 0, scene_ = 0, angles_ = 0;
  std::optional<std::int64_t> next_rig_ns_;
  std::int64_t newest_ns_ = 0;
};

}  // namespace aero::watch
