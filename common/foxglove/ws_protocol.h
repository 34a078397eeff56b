#pragma once
// The Foxglove WebSocket protocol, subprotocol "foxglove.websocket.v1" (written from its
// specification, foxglove/ws-protocol docs/spec.md): the messages our server sends and parses,
// as pure functions. No socket here (services/watch/foxglove_server.h carries them).
//
//   server → client, JSON text: serverInfo, advertise, unadvertise, status
//   server → client, binary:    0x01 message data: u32 subscription id, u64 log time (ns),
//                               payload; 0x02 time: u64 ns
//   client → server, JSON text: subscribe, unsubscribe, advertise, unadvertise (the client's
//                               channels, for clientPublish)
//   client → server, binary:    0x01 client message data: u32 client channel id, payload
// Integers in binary messages are little-endian.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace aero::foxglove {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

struct Channel {
  std::uint32_t id = 0;
  std::string topic, encoding, schema_name, schema, schema_encoding;
};

enum class StatusLevel { kInfo = 0, kWarning = 1, kError = 2 };

std::string server_info(const std::string& name, const std::vector<std::string>& capabilities,
                        const std::vector<std::string>& supported_encodings,
                        const std::map<std::string, std::string>& metadata,
                        const std::string& session_id);
std::string advertise(const std::vector<Channel>& channels);
std::string unadvertise(const std::vector<std::uint32_t>& channel_ids);
// `id` "": none (a status that nothing replaces).
std::string status(StatusLevel level, const std::string& message, const std::string& id = "");

std::string message_data(std::uint32_t subscription_id, std::uint64_t log_time_ns,
                         const std::string& payload);
std::string time(std::uint64_t time_ns);

// What a client sent.
struct ClientMessage {
  enum class Op { kSubscribe, kUnsubscribe, kAdvertise, kUnadvertise, kPublish, kOther, kInvalid };
  Op op = Op::kInvalid;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscriptions;  // (id, channel id)
  std::vector<std::uint32_t> ids;  // unsubscribe: subscription ids; unadvertise: channel ids
  std::vector<Channel> channels;   // advertise: the client's channels
  std::uint32_t channel_id = 0;    // publish: the client's channel
  std::string payload;             // publish: the message bytes
  std::string what;                // kOther: the op; kInvalid: what is wrong
};

ClientMessage parse_text(const std::string& text);
ClientMessage parse_binary(const std::string& bytes);

}  // namespace aero::foxglove
