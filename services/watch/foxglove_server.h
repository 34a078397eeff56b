#pragma once
// The Foxglove WebSocket server of the live view (subprotocol foxglove.websocket.v1; the
// messages are common/foxglove/ws_protocol.h). Boost.Beast on one thread of its own, as the
// page's server: the DDS side hands it channels and messages and never waits for a client.
//
// A slow client never slows the loop: each client has a queue of at most kMaxQueued
// messages; when it is full the oldest message data (or time) is dropped for the new one,
// counted, and said once a second in the log and, once the client has room again, to the client
// as a status. What is never dropped: serverInfo, (un)advertise and status.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "aero/foxglove/ws_protocol.h"

namespace aero::watch {

class FoxgloveServer {
 public:
  static constexpr std::size_t kMaxQueued = 4096;

  struct Options {
    std::string name = "aero_watch";
    std::map<std::string, std::string> metadata;
    // clientPublish: clients may advertise channels and publish on them (the watch's
    // --operator). Otherwise every advertise and publish is refused, with a status saying so.
    bool client_publish = false;
    std::string refusal = "publishing is refused";
  };
  using Reply = std::function<void(foxglove::StatusLevel, const std::string&)>;
  // A client published `payload` on its channel of `topic` (only with client_publish);
  // `reply` sends a status to that client alone, from any thread, at any time.
  using OnPublish = std::function<void(const std::string& topic, const std::string& encoding,
                                       const std::string& payload, Reply reply)>;

  struct ClientStats {
    std::string peer;  // "127.0.0.1:51234"
    std::uint64_t sent = 0, dropped = 0;
  };

  // Listens on address:port (0: any free port) in the caller's network namespace; throws
  // std::runtime_error when it cannot. Nothing is served before start().
  FoxgloveServer(const std::string& address, std::uint16_t port, Options options);
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  void start(OnPublish on_publish);
  void stop();

  // Every call below is safe from any thread.
  // Advertises a channel to every client (and to each that connects later); its id.
  std::uint32_t add_channel(foxglove::Channel channel);
  // Unadvertises it; its subscriptions end.
  void remove_channel(std::uint32_t id);
  // Message data to every client subscribed to the channel, at log time `log_time_ns`.
  void publish(std::uint32_t channel_id, std::uint64_t log_time_ns, const std::string& payload);
  void time(std::uint64_t time_ns);
  void status(foxglove::StatusLevel level, const std::string& message, const std::string& id = "");
  // Whether any client is subscribed to the channel (to skip work nobody reads).
  bool subscribed(std::uint32_t channel_id) const;

  std::uint16_t port() const;
  std::vector<ClientStats> clients() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aero::watch
