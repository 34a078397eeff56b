#include "loop_channels.h"

#include <algorithm>
#include <map>

namespace aero::log {

extern const char* const kAeroIdlText;  // aero_idl_text.cc, generated from idl/aero.idl

const std::string& idl_text() {
  static const std::string text(kAeroIdlText);
  return text;
}

std::string idl_type_of(const std::string& topic) {
  static const std::map<std::string, std::string> types = {
      {"aero/sensors", "aero::msg::Sensors"},   {"aero/state", "aero::msg::State"},
      {"aero/command", "aero::msg::Command"},   {"aero/applied", "aero::msg::Applied"},
      {"aero/setpoint", "aero::msg::Setpoint"}, {"aero/status", "aero::msg::Status"},
  };
  const auto it = types.find(topic);
  return it == types.end() ? "" : it->second;
}

std::string channel_of(const std::string& topic, const std::string& writer) {
  return topic == "aero/command" ? topic + "/" + writer : topic;
}

std::uint64_t plant_time_ns(const std::string& topic, std::int64_t t_ns, std::uint64_t k,
                            std::int64_t period_ns) {
  const bool timed = topic == "aero/sensors" || topic == "aero/state" || topic == "aero/applied" ||
                     topic == "aero/setpoint";
  const std::int64_t t = timed ? t_ns : static_cast<std::int64_t>(k) * period_ns;
  return static_cast<std::uint64_t>(std::max<std::int64_t>(t, 0));
}

}  // namespace aero::log
