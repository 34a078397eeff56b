#include "mcap_export.h"

#include <cmath>
#include <map>

#include "aero/log/loop_channels.h"
#include "aero/log/mcap_writer.h"
#include "aero/log/run_log.h"

namespace aero {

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
    const std::string type = log::idl_type_of(s.topic());
    if (type.empty()) return;  // a topic this export does not know: not guessed at
    const std::string topic = log::channel_of(s.topic(), s.writer());
    auto ch = channels.find(topic);
    if (ch == channels.end()) {
      auto schema = schemas.find(type);
      if (schema == schemas.end()) {
        schema = schemas.emplace(type, mcap.add_schema(type, log::kSchemaEncoding, log::idl_text()))
                     .first;
      }
      ch =
          channels
              .emplace(topic, Channel{mcap.add_channel(schema->second, topic, log::kMessageEncoding,
                                                       {{"writer", s.writer()}})})
              .first;
    }
    const std::uint64_t t = log::plant_time_ns(s.topic(), s.t_ns(), s.k(), period_ns);
    mcap.write(ch->second.id, ++ch->second.sequence, t, t, s.cdr());
  });
  mcap.close();
  result.messages = mcap.messages();
  result.channels = channels.size();
  result.truncated = read.truncated;
  return result;
}

}  // namespace aero
