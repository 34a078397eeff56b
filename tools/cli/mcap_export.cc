#include "mcap_export.h"

#include <cmath>
#include <map>

#include "aero/log/mcap_writer.h"
#include "aero/log/run_log.h"

namespace aero {

extern const char* const kAeroIdlText;

namespace {

// The IDL type of each topic of the run log.
const std::map<std::string, std::string> kTypes = {
    {"aero/sensors", "aero::msg::Sensors"},   {"aero/state", "aero::msg::State"},
    {"aero/command", "aero::msg::Command"},   {"aero/applied", "aero::msg::Applied"},
    {"aero/setpoint", "aero::msg::Setpoint"}, {"aero/status", "aero::msg::Status"},
};

}  // namespace

McapExport export_mcap(const std::string& log_path, const std::string& mcap_path) {
  log::McapWriter mcap(mcap_path, "", "aero_export");
  std::map<std::string, std::uint16_t> schemas;  // by type
  struct Channel {
    std::uint16_t id;
    std::uint32_t sequence = 0;
  };
  std::map<std::string, Channel> channels;  // by channel topic
  // The header (the period) is known once the log has been read: a first pass for it.
  const auto first = log::read_run_log(log_path, [](const log::Sample&) {});
  const std::int64_t period_ns = std::llround(first.header.period_s() * 1e9);
  McapExport result;
  const auto read = log::read_run_log(log_path, [&](const log::Sample& s) {
    const auto type = kTypes.find(s.topic());
    if (type == kTypes.end()) return;  // a topic this export does not know: not guessed at
    const std::string topic =
        s.topic() == "aero/command" ? s.topic() + "/" + s.writer() : s.topic();
    auto ch = channels.find(topic);
    if (ch == channels.end()) {
      auto schema = schemas.find(type->second);
      if (schema == schemas.end()) {
        schema =
            schemas.emplace(type->second, mcap.add_schema(type->second, "omgidl", kAeroIdlText))
                .first;
      }
      ch = channels
               .emplace(topic, Channel{mcap.add_channel(schema->second, topic, "cdr",
                                                        {{"writer", s.writer()}})})
               .first;
    }
    const bool timed = s.topic() == "aero/sensors" || s.topic() == "aero/state" ||
                       s.topic() == "aero/applied" || s.topic() == "aero/setpoint";
    const std::int64_t t_ns = timed ? s.t_ns() : static_cast<std::int64_t>(s.k()) * period_ns;
    const auto t = static_cast<std::uint64_t>(std::max<std::int64_t>(t_ns, 0));
    mcap.write(ch->second.id, ++ch->second.sequence, t, t, s.cdr());
  });
  mcap.close();
  result.messages = mcap.messages();
  result.channels = channels.size();
  result.truncated = read.truncated;
  return result;
}

}  // namespace aero
