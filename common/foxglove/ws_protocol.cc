#include "ws_protocol.h"

#include <nlohmann/json.hpp>

namespace aero::foxglove {
namespace {

using nlohmann::json;

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
std::uint32_t get_u32(const std::string& in, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(static_cast<unsigned char>(in[at + i])) << (8 * i);
  return v;
}

ClientMessage invalid(std::string what) {
  ClientMessage m;
  m.op = ClientMessage::Op::kInvalid;
  m.what = std::move(what);
  return m;
}

// A JSON number that is a whole uint32, else none.
std::optional<std::uint32_t> u32_of(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_unsigned()) return std::nullopt;
  const auto v = it->get<std::uint64_t>();
  if (v > 0xffffffffull) return std::nullopt;
  return static_cast<std::uint32_t>(v);
}
std::optional<std::string> string_of(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_string()) return std::nullopt;
  return it->get<std::string>();
}

}  // namespace

std::string server_info(const std::string& name, const std::vector<std::string>& capabilities,
                        const std::vector<std::string>& supported_encodings,
                        const std::map<std::string, std::string>& metadata,
                        const std::string& session_id) {
  json j = {{"op", "serverInfo"},
            {"name", name},
            {"capabilities", capabilities},
            {"metadata", metadata},
            {"sessionId", session_id}};
  if (!supported_encodings.empty()) j["supportedEncodings"] = supported_encodings;
  return j.dump();
}

std::string advertise(const std::vector<Channel>& channels) {
  json list = json::array();
  for (const auto& c : channels) {
    json ch = {{"id", c.id},
               {"topic", c.topic},
               {"encoding", c.encoding},
               {"schemaName", c.schema_name},
               {"schema", c.schema}};
    if (!c.schema_encoding.empty()) ch["schemaEncoding"] = c.schema_encoding;
    list.push_back(std::move(ch));
  }
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string unadvertise(const std::vector<std::uint32_t>& channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::string status(StatusLevel level, const std::string& message, const std::string& id) {
  json j = {{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}};
  if (!id.empty()) j["id"] = id;
  // Our texts are ASCII; anything else is replaced, never a throw on the way out.
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string message_data(std::uint32_t subscription_id, std::uint64_t log_time_ns,
                         const std::string& payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out.push_back(0x01);
  put_u32(out, subscription_id);
  put_u64(out, log_time_ns);
  out += payload;
  return out;
}

std::string time(std::uint64_t time_ns) {
  std::string out(1, 0x02);
  put_u64(out, time_ns);
  return out;
}

ClientMessage parse_text(const std::string& text) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return invalid("not a JSON object");
  const auto op = string_of(j, "op");
  if (!op) return invalid("no \"op\"");
  ClientMessage m;
  if (*op == "subscribe") {
    const auto subs = j.find("subscriptions");
    if (subs == j.end() || !subs->is_array()) return invalid("subscribe without \"subscriptions\"");
    for (const auto& s : *subs) {
      const auto id = s.is_object() ? u32_of(s, "id") : std::nullopt;
      const auto channel = s.is_object() ? u32_of(s, "channelId") : std::nullopt;
      if (!id || !channel)
        return invalid("a subscription without a whole \"id\" and \"channelId\"");
      m.subscriptions.emplace_back(*id, *channel);
    }
    m.op = ClientMessage::Op::kSubscribe;
    return m;
  }
  if (*op == "unsubscribe" || *op == "unadvertise") {
    const char* key = *op == "unsubscribe" ? "subscriptionIds" : "channelIds";
    const auto ids = j.find(key);
    if (ids == j.end() || !ids->is_array()) return invalid(*op + " without \"" + key + "\"");
    for (const auto& id : *ids) {
      if (!id.is_number_unsigned() || id.get<std::uint64_t>() > 0xffffffffull) {
        return invalid(std::string("\"") + key + "\" holds something other than ids");
      }
      m.ids.push_back(id.get<std::uint32_t>());
    }
    m.op = *op == "unsubscribe" ? ClientMessage::Op::kUnsubscribe : ClientMessage::Op::kUnadvertise;
    return m;
  }
  if (*op == "advertise") {
    const auto channels = j.find("channels");
    if (channels == j.end() || !channels->is_array())
      return invalid("advertise without \"channels\"");
    for (const auto& c : *channels) {
      const auto id = c.is_object() ? u32_of(c, "id") : std::nullopt;
      const auto topic = c.is_object() ? string_of(c, "topic") : std::nullopt;
      const auto encoding = c.is_object() ? string_of(c, "encoding") : std::nullopt;
      if (!id || !topic || !encoding)
        return invalid("a client channel without id, topic or encoding");
      Channel ch;
      ch.id = *id;
      ch.topic = *topic;
      ch.encoding = *encoding;
      ch.schema_name = string_of(c, "schemaName").value_or("");
      m.channels.push_back(std::move(ch));
    }
    m.op = ClientMessage::Op::kAdvertise;
    return m;
  }
  m.op = ClientMessage::Op::kOther;
  m.what = *op;
  return m;
}

ClientMessage parse_binary(const std::string& bytes) {
  if (bytes.empty()) return invalid("an empty binary message");
  if (static_cast<unsigned char>(bytes[0]) != 0x01) {
    ClientMessage m;
    m.op = ClientMessage::Op::kOther;
    m.what = "binary opcode " + std::to_string(static_cast<unsigned char>(bytes[0]));
    return m;
  }
  if (bytes.size() < 5) return invalid("client message data shorter than its header");
  ClientMessage m;
  m.op = ClientMessage::Op::kPublish;
  m.channel_id = get_u32(bytes, 1);
  m.payload = bytes.substr(5);
  return m;
}

}  // namespace aero::foxglove
