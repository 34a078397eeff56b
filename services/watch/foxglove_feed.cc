#include "foxglove_feed.h"

#include <nlohmann/json.hpp>

#include "aero/log/loop_channels.h"

namespace aero::watch {
namespace {

using foxglove::StatusLevel;

// Failovers and stops are warnings; refusals errors; the rest (start, end, selects applied
// or deferred) news.
StatusLevel level_of(const loop::LoopEvent& e) {
  switch (e.kind) {
    case loop::EventKind::kFailover:
    case loop::EventKind::kStopped:
    case loop::EventKind::kStoppedAnswering:
      return StatusLevel::kWarning;
    case loop::EventKind::kSelectRefused:
    case loop::EventKind::kCommandRejected:
      return StatusLevel::kError;
    default:
      return StatusLevel::kInfo;
  }
}

}  // namespace

std::optional<std::string> select_order_of(const std::string& json_payload, std::string& why) {
  const auto j = nlohmann::json::parse(json_payload, nullptr, false);
  const auto order = j.is_object() ? j.find("order") : j.end();
  if (j.is_discarded() || !j.is_object() || order == j.end()) {
    why = "a select is JSON {\"order\": [\"lqr\", \"cascade\"]}";
    return std::nullopt;
  }
  if (order->is_string()) return order->get<std::string>();
  std::string out;
  if (!order->is_array()) {
    why = "\"order\" is a list of controller ids";
    return std::nullopt;
  }
  for (const auto& id : *order) {
    if (!id.is_string()) {
      why = "\"order\" holds something other than controller ids";
      return std::nullopt;
    }
    out += (out.empty() ? "" : ",") + id.get<std::string>();
  }
  return out;
}

FoxgloveFeed::FoxgloveFeed(FoxgloveServer& server, std::int64_t period_ns)
    : server_(server), period_ns_(period_ns) {
  for (const char* topic :
       {"aero/sensors", "aero/state", "aero/applied", "aero/setpoint", "aero/status"}) {
    topic_channel(topic, log::idl_type_of(topic));
  }
  transforms_ = server_.add_channel({0, "aero/rig/transforms", "json", "foxglove.FrameTransforms",
                                     foxglove::frame_transforms_schema(), "jsonschema"});
  scene_ = server_.add_channel({0, "aero/rig/scene", "json", "foxglove.SceneUpdate",
                                foxglove::scene_update_schema(), "jsonschema"});
  angles_ = server_.add_channel({0, "aero/rig/angles", "json", "aero.RigAngles",
                                 foxglove::rig_angles_schema(), "jsonschema"});
}

std::uint32_t FoxgloveFeed::topic_channel(const std::string& channel, const std::string& type) {
  const auto it = channels_.find(channel);
  if (it != channels_.end()) return it->second;
  const std::uint32_t id = server_.add_channel(
      {0, channel, log::kMessageEncoding, type, log::idl_text(), log::kSchemaEncoding});
  channels_[channel] = id;
  return id;
}

void FoxgloveFeed::sample(const std::string& topic, const std::string& writer, std::uint64_t k,
                          std::int64_t t_ns, const std::string& cdr) {
  const std::string type = log::idl_type_of(topic);
  if (type.empty()) return;
  const std::uint32_t id = topic_channel(log::channel_of(topic, writer), type);
  server_.publish(id, log::plant_time_ns(topic, t_ns, k, period_ns_), cdr);
}

void FoxgloveFeed::rig(std::int64_t t_ns, const foxglove::RigPose& measured,
                       const std::optional<foxglove::RigPose>& reference) {
  newest_ns_ = std::max(newest_ns_, t_ns);
  if (next_rig_ns_ && t_ns < *next_rig_ns_) return;
  next_rig_ns_ = t_ns + kRigStep_ns;
  const auto t = static_cast<std::uint64_t>(std::max<std::int64_t>(t_ns, 0));
  server_.time(t);
  if (server_.subscribed(transforms_)) {
    server_.publish(transforms_, t, foxglove::frame_transforms(t_ns, measured, reference));
  }
  if (server_.subscribed(angles_)) {
    server_.publish(angles_, t, foxglove::rig_angles(t_ns, measured, reference));
  }
}

void FoxgloveFeed::event(const loop::LoopEvent& e, const std::string& text) {
  server_.status(level_of(e), text);  // describe() names the period
}

void FoxgloveFeed::refresh(const std::set<std::string>& present) {
  const std::string prefix = log::channel_of("aero/command", "");
  for (auto it = channels_.begin(); it != channels_.end();) {
    const bool command = it->first.compare(0, prefix.size(), prefix) == 0;
    if (command && present.count(it->first.substr(prefix.size())) == 0) {
      server_.remove_channel(it->second);
      it = channels_.erase(it);
    } else {
      ++it;
    }
  }
  if (server_.subscribed(scene_)) {
    const auto t = static_cast<std::uint64_t>(std::max<std::int64_t>(newest_ns_, 0));
    server_.publish(scene_, t, foxglove::scene_update(newest_ns_));
  }
}

}  // namespace aero::watch
