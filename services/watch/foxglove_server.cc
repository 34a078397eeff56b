#include "foxglove_server.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <deque>
#include <mutex>
#include <set>
#include <thread>

namespace aero::watch {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using foxglove::StatusLevel;

// One message on its way to a client.
struct Out {
  std::shared_ptr<const std::string> bytes;
  bool binary = false;
  bool droppable = false;  // message data and time; never the protocol's own messages
};

// Whether a Sec-WebSocket-Protocol header offers `wanted` (a comma-separated list).
bool offers(beast::string_view header, const std::string& wanted) {
  std::string h(header);
  std::size_t at = 0;
  while (at <= h.size()) {
    std::size_t end = h.find(',', at);
    if (end == std::string::npos) end = h.size();
    std::string item = h.substr(at, end - at);
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    if (item == wanted) return true;
    at = end + 1;
  }
  return false;
}

}  // namespace

class FoxgloveServer::Impl {
 public:
  class Client;

  Impl(const std::string& address, std::uint16_t port, Options options)
      : options_(std::move(options)), acceptor_(ioc_), timer_(ioc_) {
    const tcp::endpoint endpoint(net::ip::make_address(address), port);
    beast::error_code ec;
    acceptor_.open(endpoint.protocol(), ec);
    if (!ec) acceptor_.set_option(net::socket_base::reuse_address(true), ec);
    if (!ec) acceptor_.bind(endpoint, ec);
    if (!ec) acceptor_.listen(net::socket_base::max_listen_connections, ec);
    if (ec) {
      throw std::runtime_error("cannot listen on " + address + ":" + std::to_string(port) + ": " +
                               ec.message());
    }
    session_id_ = std::to_string(std::chrono::system_clock::now().time_since_epoch() /
                                 std::chrono::milliseconds(1));
  }
  ~Impl() { stop(); }

  void start(OnPublish on_publish) {
    on_publish_ = std::move(on_publish);
    accept();
    report_drops();
    thread_ = std::thread([this] { ioc_.run(); });
  }
  void stop();

  void accept();
  void report_drops();
  void opened(const std::shared_ptr<Client>& client);
  void closed(Client* client);
  void handle(const std::shared_ptr<Client>& client, const std::string& text, bool binary);

  std::uint32_t add_channel(foxglove::Channel channel);
  void remove_channel(std::uint32_t id);
  void broadcast(const Out& out);
  void publish(std::uint32_t channel_id, std::uint64_t log_time_ns, const std::string& payload);
  bool subscribed(std::uint32_t channel_id) const;
  std::vector<ClientStats> clients() const;
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }

  Options options_;
  OnPublish on_publish_;
  std::string session_id_;
  net::io_context ioc_{1};
  tcp::acceptor acceptor_;
  net::steady_timer timer_;
  std::thread thread_;
  mutable std::mutex mutex_;  // channels and clients; taken before any client's own lock
  std::map<std::uint32_t, foxglove::Channel> channels_;
  std::uint32_t next_channel_ = 1;
  std::set<std::shared_ptr<Client>> clients_;
  std::map<std::uint32_t, int> subscribers_;  // per channel: how many clients
};

// One client's WebSocket: messages go out one at a time, in order, from its bounded queue.
class FoxgloveServer::Impl::Client : public std::enable_shared_from_this<Client> {
 public:
  Client(Impl& server, tcp::socket socket) : server_(server), ws_(std::move(socket)) {
    beast::error_code ec;
    const auto remote = ws_.next_layer().socket().remote_endpoint(ec);
    peer_ = ec ? "?" : remote.address().to_string() + ":" + std::to_string(remote.port());
  }

  void start(http::request<http::string_body> req) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, foxglove::kSubprotocol);
    }));
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      self->server_.opened(self);
      self->read();
    });
  }

  // Any thread. A full queue drops its oldest droppable message for this one (or this one,
  // when it is droppable and nothing else is).
  void send(Out out) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;
    if (queue_.size() >= kMaxQueued) {
      auto victim =
          std::find_if(queue_.begin(), queue_.end(), [](const Out& o) { return o.droppable; });
      if (victim != queue_.end()) {
        queue_.erase(victim);
        ++dropped_;
      } else if (out.droppable) {
        ++dropped_;
        return;
      }
    }
    queue_.push_back(std::move(out));
    if (!writing_) {
      writing_ = true;
      net::post(ws_.get_executor(), [self = shared_from_this()] { self->write_next(); });
    }
  }
  void status(StatusLevel level, const std::string& message, const std::string& id = "") {
    send({std::make_shared<const std::string>(foxglove::status(level, message, id)), false, false});
  }

  // Message data for the channel, if this client is subscribed to it.
  void data(std::uint32_t channel_id, std::uint64_t log_time_ns, const std::string& payload) {
    std::uint32_t sub = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = by_channel_.find(channel_id);
      if (it == by_channel_.end()) return;
      sub = it->second;
    }
    send({std::make_shared<const std::string>(foxglove::message_data(sub, log_time_ns, payload)),
          true, true});
  }

  // The subscriptions and client channels: the server's thread only, but data() reads
  // by_channel_ from the DDS side, so both maps are under the client's lock.
  bool subscribe(std::uint32_t sub, std::uint32_t channel, std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (subscriptions_.count(sub) != 0) {
      why = "subscription id " + std::to_string(sub) + " is in use";
      return false;
    }
    if (by_channel_.count(channel) != 0) {
      why = "channel " + std::to_string(channel) + " is subscribed already";
      return false;
    }
    subscriptions_[sub] = channel;
    by_channel_[channel] = sub;
    return true;
  }
  // The channel the subscription was of, or 0 for none.
  std::uint32_t unsubscribe(std::uint32_t sub) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = subscriptions_.find(sub);
    if (it == subscriptions_.end()) return 0;
    const std::uint32_t channel = it->second;
    by_channel_.erase(channel);
    subscriptions_.erase(it);
    return channel;
  }
  // The subscription of a removed channel ends; whether there was one.
  bool drop_channel(std::uint32_t channel) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = by_channel_.find(channel);
    if (it == by_channel_.end()) return false;
    subscriptions_.erase(it->second);
    by_channel_.erase(it);
    return true;
  }
  std::vector<std::uint32_t> subscribed_channels() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::uint32_t> out;
    for (const auto& [channel, sub] : by_channel_) out.push_back(channel);
    return out;
  }
  ClientStats stats() {
    std::lock_guard<std::mutex> lock(mutex_);
    return {peer_, sent_, dropped_};
  }
  // Drops since the last call, and whether the queue has room to be told so.
  std::uint64_t new_drops(bool& has_room) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t n = dropped_ - reported_;
    reported_ = dropped_;
    has_room = queue_.size() < kMaxQueued / 2;
    return n;
  }
  const std::string& peer() const { return peer_; }

  std::map<std::uint32_t, foxglove::Channel> client_channels;  // server thread only

 private:
  void write_next() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.empty() || closed_) {
        writing_ = false;
        return;
      }
      current_ = std::move(queue_.front());
      queue_.pop_front();
    }
    ws_.binary(current_.binary);
    ws_.async_write(net::buffer(*current_.bytes),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      if (ec) return self->close();
                      {
                        std::lock_guard<std::mutex> lock(self->mutex_);
                        ++self->sent_;
                      }
                      self->write_next();
                    });
  }
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->close();
      const std::string bytes = beast::buffers_to_string(self->buffer_.data());
      self->buffer_.consume(self->buffer_.size());
      self->server_.handle(self, bytes, !self->ws_.got_text());
      self->read();
    });
  }
  void close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (closed_) return;
      closed_ = true;
      queue_.clear();
    }
    server_.closed(this);
  }

  Impl& server_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::string peer_;
  std::mutex mutex_;
  std::deque<Out> queue_;
  Out current_;
  bool writing_ = false, closed_ = false;
  std::uint64_t sent_ = 0, dropped_ = 0, reported_ = 0;
  std::map<std::uint32_t, std::uint32_t> subscriptions_, by_channel_;  // sub → channel, back
};

void FoxgloveServer::Impl::stop() {
  if (!thread_.joinable()) return;
  ioc_.stop();
  thread_.join();
  // What each client still connected got, as for one that left.
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& c : clients_) {
    const ClientStats s = c->stats();
    spdlog::info("foxglove client {} left: {} messages sent, {} dropped (the watch stopped)",
                 s.peer, s.sent, s.dropped);
  }
}

void FoxgloveServer::Impl::accept() {
  acceptor_.async_accept(net::make_strand(ioc_), [this](beast::error_code ec, tcp::socket s) {
    if (!ec) {
      auto stream = std::make_shared<beast::tcp_stream>(std::move(s));
      auto buffer = std::make_shared<beast::flat_buffer>();
      auto req = std::make_shared<http::request<http::string_body>>();
      stream->expires_after(std::chrono::seconds(10));
      http::async_read(
          *stream, *buffer, *req, [this, stream, buffer, req](beast::error_code ec, std::size_t) {
            if (ec) return;
            if (websocket::is_upgrade(*req) &&
                offers((*req)[http::field::sec_websocket_protocol], foxglove::kSubprotocol)) {
              stream->expires_never();
              std::make_shared<Client>(*this, stream->release_socket())->start(std::move(*req));
              return;
            }
            // Not a Foxglove client: say what this port speaks.
            auto res = std::make_shared<http::response<http::string_body>>(
                http::status::bad_request, req->version());
            res->set(http::field::content_type, "text/plain");
            res->keep_alive(false);
            res->body() = std::string("this port speaks the WebSocket subprotocol ") +
                          foxglove::kSubprotocol + " (Foxglove)\n";
            res->prepare_payload();
            http::async_write(*stream, *res, [stream, res](beast::error_code, std::size_t) {
              beast::error_code ignored;
              stream->socket().shutdown(tcp::socket::shutdown_send, ignored);
            });
          });
    }
    accept();
  });
}

// Once a second: what each client lost since the last report.
void FoxgloveServer::Impl::report_drops() {
  timer_.expires_after(std::chrono::seconds(1));
  timer_.async_wait([this](beast::error_code ec) {
    if (ec) return;
    std::vector<std::shared_ptr<Client>> clients;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      clients.assign(clients_.begin(), clients_.end());
    }
    for (const auto& c : clients) {
      bool has_room = false;
      const std::uint64_t n = c->new_drops(has_room);
      if (n == 0) continue;
      const ClientStats s = c->stats();
      spdlog::warn(
          "foxglove client {}: {} messages dropped in the last second ({} in all, {} sent): "
          "it reads slower than the loop writes",
          s.peer, n, s.dropped, s.sent);
      if (has_room) {
        c->status(StatusLevel::kWarning,
                  "aero_watch dropped " + std::to_string(s.dropped) +
                      " messages to this client so far: it read slower than the loop writes",
                  "aero/drops");
      }
    }
    report_drops();
  });
}

void FoxgloveServer::Impl::opened(const std::shared_ptr<Client>& client) {
  std::vector<std::string> capabilities = {"time"};
  std::vector<std::string> encodings;
  if (options_.client_publish) {
    capabilities.push_back("clientPublish");
    encodings.push_back("json");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  client->send({std::make_shared<const std::string>(foxglove::server_info(
                    options_.name, capabilities, encodings, options_.metadata, session_id_)),
                false, false});
  std::vector<foxglove::Channel> all;
  for (const auto& [id, c] : channels_) all.push_back(c);
  client->send({std::make_shared<const std::string>(foxglove::advertise(all)), false, false});
  clients_.insert(client);
  spdlog::info("foxglove client {} connected ({} clients)", client->peer(), clients_.size());
}

void FoxgloveServer::Impl::closed(Client* client) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = clients_.begin(); it != clients_.end(); ++it) {
    if (it->get() != client) continue;
    for (const std::uint32_t ch : client->subscribed_channels()) --subscribers_[ch];
    const ClientStats s = client->stats();
    spdlog::info("foxglove client {} left: {} messages sent, {} dropped", s.peer, s.sent,
                 s.dropped);
    clients_.erase(it);
    break;
  }
}

void FoxgloveServer::Impl::handle(const std::shared_ptr<Client>& client, const std::string& bytes,
                                  bool binary) {
  using Op = foxglove::ClientMessage::Op;
  const foxglove::ClientMessage m =
      binary ? foxglove::parse_binary(bytes) : foxglove::parse_text(bytes);
  switch (m.op) {
    case Op::kSubscribe:
      for (const auto& [sub, channel] : m.subscriptions) {
        std::string why;
        std::lock_guard<std::mutex> lock(mutex_);
        if (channels_.count(channel) == 0) {
          why = "no channel " + std::to_string(channel);
        } else if (client->subscribe(sub, channel, why)) {
          ++subscribers_[channel];
          continue;
        }
        client->status(StatusLevel::kError, "subscribe: " + why);
      }
      return;
    case Op::kUnsubscribe:
      for (const std::uint32_t sub : m.ids) {
        std::lock_guard<std::mutex> lock(mutex_);
        const std::uint32_t channel = client->unsubscribe(sub);
        if (channel != 0) --subscribers_[channel];
      }
      return;
    case Op::kAdvertise:
      if (!options_.client_publish) {
        client->status(StatusLevel::kError, options_.refusal, "aero/publish");
        return;
      }
      for (const auto& c : m.channels) client->client_channels[c.id] = c;
      return;
    case Op::kUnadvertise:
      for (const std::uint32_t id : m.ids) client->client_channels.erase(id);
      return;
    case Op::kPublish: {
      if (!options_.client_publish) {
        client->status(StatusLevel::kError, options_.refusal, "aero/publish");
        return;
      }
      const auto c = client->client_channels.find(m.channel_id);
      if (c == client->client_channels.end()) {
        client->status(StatusLevel::kError, "publish on client channel " +
                                                std::to_string(m.channel_id) +
                                                ", which was not advertised");
        return;
      }
      if (!on_publish_) return;
      std::weak_ptr<Client> weak = client;
      on_publish_(c->second.topic, c->second.encoding, m.payload,
                  [weak](StatusLevel level, const std::string& text) {
                    if (auto cl = weak.lock()) cl->status(level, text, "aero/publish");
                  });
      return;
    }
    case Op::kOther:
      client->status(StatusLevel::kWarning, "this server does not support '" + m.what + "'");
      return;
    case Op::kInvalid:
      client->status(StatusLevel::kError, "not understood: " + m.what);
      return;
  }
}

std::uint32_t FoxgloveServer::Impl::add_channel(foxglove::Channel channel) {
  std::lock_guard<std::mutex> lock(mutex_);
  channel.id = next_channel_++;
  channels_[channel.id] = channel;
  const Out out{std::make_shared<const std::string>(foxglove::advertise({channel})), false, false};
  for (const auto& c : clients_) c->send(out);
  return channel.id;
}

void FoxgloveServer::Impl::remove_channel(std::uint32_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (channels_.erase(id) == 0) return;
  subscribers_.erase(id);
  const Out out{std::make_shared<const std::string>(foxglove::unadvertise({id})), false, false};
  for (const auto& c : clients_) {
    c->drop_channel(id);
    c->send(out);
  }
}

void FoxgloveServer::Impl::broadcast(const Out& out) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& c : clients_) c->send(out);
}

void FoxgloveServer::Impl::publish(std::uint32_t channel_id, std::uint64_t log_time_ns,
                                   const std::string& payload) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto n = subscribers_.find(channel_id);
  if (n == subscribers_.end() || n->second <= 0) return;
  for (const auto& c : clients_) c->data(channel_id, log_time_ns, payload);
}

bool FoxgloveServer::Impl::subscribed(std::uint32_t channel_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto n = subscribers_.find(channel_id);
  return n != subscribers_.end() && n->second > 0;
}

std::vector<FoxgloveServer::ClientStats> FoxgloveServer::Impl::clients() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<ClientStats> out;
  for (const auto& c : clients_) out.push_back(c->stats());
  return out;
}

FoxgloveServer::FoxgloveServer(const std::string& address, std::uint16_t port, Options options)
    : impl_(std::make_unique<Impl>(address, port, std::move(options))) {}
FoxgloveServer::~FoxgloveServer() = default;
void FoxgloveServer::start(OnPublish on_publish) { impl_->start(std::move(on_publish)); }
void FoxgloveServer::stop() { impl_->stop(); }
std::uint32_t FoxgloveServer::add_channel(foxglove::Channel channel) {
  return impl_->add_channel(std::move(channel));
}
void FoxgloveServer::remove_channel(std::uint32_t id) { impl_->remove_channel(id); }
void FoxgloveServer::publish(std::uint32_t channel_id, std::uint64_t log_time_ns,
                             const std::string& payload) {
  impl_->publish(channel_id, log_time_ns, payload);
}
void FoxgloveServer::time(std::uint64_t time_ns) {
  impl_->broadcast({std::make_shared<const std::string>(foxglove::time(time_ns)), true, true});
}
void FoxgloveServer::status(foxglove::StatusLevel level, const std::string& message,
                            const std::string& id) {
  impl_->broadcast(
      {std::make_shared<const std::string>(foxglove::status(level, message, id)), false, false});
}
bool FoxgloveServer::subscribed(std::uint32_t channel_id) const {
  return impl_->subscribed(channel_id);
}
std::uint16_t FoxgloveServer::port() const { return impl_->port(); }
std::vector<FoxgloveServer::ClientStats> FoxgloveServer::clients() const {
  return impl_->clients();
}

}  // namespace aero::watch
