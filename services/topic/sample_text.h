#pragma once
// One line of text per sample of each topic, as `aero topic echo` prints it: field=value,
// the fields in IDL order, units in the names.
#include <sstream>
#include <string>

#include "aero/dds/convert.h"
#include "aero/loop/loop_event.h"
#include "aero/msg/aero.h"

namespace aero::topic {

class Line {
 public:
  template <class V>
  Line& operator()(const char* name, const V& value) {
    out_ << (first_ ? "" : " ") << name << '=' << value;
    first_ = false;
    return *this;
  }
  std::string str() const { return out_.str(); }

 private:
  std::ostringstream out_;
  bool first_ = true;
};

inline std::string text(const msg::Sensors& m) {
  return Line()("k", m.k())("t_ns", m.t_ns())("pitch_rad", m.pitch_rad())("yaw_rad", m.yaw_rad())(
             "has_gyro", m.has_gyro())("gyro_x_rad_s", m.gyro_x_rad_s())(
             "gyro_y_rad_s", m.gyro_y_rad_s())("gyro_z_rad_s", m.gyro_z_rad_s())(
             "current0_a", m.current0_a())("current1_a", m.current1_a())(
             "applied_v0_v", m.applied_v0_v())("applied_v1_v", m.applied_v1_v())
      .str();
}

inline std::string text(const msg::State& m) {
  return Line()("k", m.k())("t_ns", m.t_ns())("pitch_rad", m.pitch_rad())("yaw_rad", m.yaw_rad())(
             "pitch_rate_rad_s", m.pitch_rate_rad_s())("yaw_rate_rad_s", m.yaw_rate_rad_s())(
             "quality", m.quality())("applied_v0_v", m.applied_v0_v())("applied_v1_v",
                                                                       m.applied_v1_v())
      .str();
}

inline std::string text(const msg::Setpoint& m) {
  return Line()("index", m.index())("count", m.count())("t_from_ns", m.t_from_ns())(
             "pitch_ref_rad", m.pitch_ref_rad())("yaw_ref_rad", m.yaw_ref_rad())
      .str();
}

inline std::string text(const msg::Command& m) {
  return Line()("controller_id", m.controller_id().to_string())("k", m.k())("v0_v", m.v0_v())(
             "v1_v", m.v1_v())("compute_ns", m.compute_ns())("status", static_cast<int>(m.status()))
      .str();
}

inline std::string text(const msg::Applied& m) {
  return Line()("k", m.k())("t_ns", m.t_ns())("controller_id", m.controller_id().size() == 0
                                                                   ? std::string("(safe)")
                                                                   : m.controller_id().to_string())(
             "v0_v", m.v0_v())("v1_v", m.v1_v())("saturated", m.saturated())(
             "mode", dds::to_string(m.mode()))
      .str();
}

inline std::string text(const msg::Status& m) {
  std::string order;
  for (const auto& id : m.order()) order += (order.empty() ? "" : ",") + id.to_string();
  return Line()("k", m.k())(
             "active", m.active().size() == 0 ? std::string("(safe)") : m.active().to_string())(
             "mode", dds::to_string(m.mode()))("order", order.empty() ? "(none)" : order)(
             "deadline_misses", m.deadline_misses())("failovers", m.failovers())(
             "event", '"' + loop::describe(dds::from_msg(m.event())) + '"')
      .str();
}

inline std::string text(const msg::Select& m) {
  std::string order;
  for (const auto& id : m.order()) order += (order.empty() ? "" : ",") + id.to_string();
  return Line()("request_id", m.request_id())("order", order.empty() ? "(none)" : order).str();
}

inline std::string text(const msg::PeerReport& m) {
  std::string endpoints;
  for (const auto& e : m.endpoints()) {
    endpoints += (endpoints.empty() ? "" : ",") + e.topic().to_string() +
                 (e.is_writer() ? ">" : "<") + std::to_string(e.matched());
  }
  return Line()("process", m.process().to_string())("endpoints", endpoints)(
             "recording", m.recording())("recorded_k", m.recorded_k())
      .str();
}

}  // namespace aero::topic
