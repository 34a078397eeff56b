#include "web_server.h"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace aero::watch {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

const char* content_type(const std::string& path) {
  const auto ends = [&](const char* s) {
    const std::string e(s);
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  return "application/octet-stream";
}

// The file a URL names, or "" for none: only plain names under the two folders, nothing
// that climbs out of them.
std::string file_of(const std::string& target, const std::string& page_dir,
                    const std::string& vendor_dir) {
  std::string path = target.substr(0, target.find('?'));
  if (path == "/") path = "/index.html";
  if (path.find("..") != std::string::npos) return "";
  for (const char c : path) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '/' || c == '.' || c == '-' ||
          c == '_')) {
      return "";
    }
  }
  const std::string vendor = "/vendor/";
  if (path.compare(0, vendor.size(), vendor) == 0) {
    return vendor_dir + "/" + path.substr(vendor.size());
  }
  return page_dir + path;
}

}  // namespace

class WebServer::Impl {
 public:
  class Page;

  Impl(const std::string& address, std::uint16_t port, std::string page_dir, std::string vendor_dir)
      : page_dir_(std::move(page_dir)), vendor_dir_(std::move(vendor_dir)), acceptor_(ioc_) {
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
  }
  void start(Handlers handlers) {
    handlers_ = std::move(handlers);
    accept();
    thread_ = std::thread([this] { ioc_.run(); });
  }
  ~Impl() { stop(); }
  void stop() {
    ioc_.stop();
    if (thread_.joinable()) thread_.join();
  }

  void accept() {
    acceptor_.async_accept(net::make_strand(ioc_), [this](beast::error_code ec, tcp::socket s) {
      if (!ec) serve(std::make_shared<beast::tcp_stream>(std::move(s)));
      accept();
    });
  }

  // One HTTP request per connection: a file, or the upgrade to the page's WebSocket.
  void serve(std::shared_ptr<beast::tcp_stream> stream) {
    auto buffer = std::make_shared<beast::flat_buffer>();
    auto req = std::make_shared<http::request<http::string_body>>();
    stream->expires_after(std::chrono::seconds(10));
    http::async_read(
        *stream, *buffer, *req, [this, stream, buffer, req](beast::error_code ec, std::size_t) {
          if (ec) return;
          if (websocket::is_upgrade(*req) && req->target() == "/ws") {
            stream->expires_never();
            open_page(stream->release_socket(), std::move(*req));
            return;
          }
          auto res = std::make_shared<http::response<http::string_body>>();
          res->version(req->version());
          res->keep_alive(false);
          const std::string path = file_of(std::string(req->target()), page_dir_, vendor_dir_);
          std::ifstream in(path, std::ios::binary);
          if (req->method() != http::verb::get || path.empty() || !in) {
            res->result(http::status::not_found);
            res->set(http::field::content_type, "text/plain");
            res->body() = "not found\n";
          } else {
            std::ostringstream body;
            body << in.rdbuf();
            res->result(http::status::ok);
            res->set(http::field::content_type, content_type(path));
            res->set(http::field::cache_control, "no-cache");
            res->body() = body.str();
          }
          res->prepare_payload();
          http::async_write(*stream, *res, [stream, res](beast::error_code, std::size_t) {
            beast::error_code ignored;
            stream->socket().shutdown(tcp::socket::shutdown_send, ignored);
          });
        });
  }

  void open_page(tcp::socket socket, http::request<http::string_body> req);
  void closed(Page* page) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = pages_.begin(); it != pages_.end(); ++it) {
      if (it->get() == page) {
        pages_.erase(it);
        break;
      }
    }
  }
  void broadcast(const std::shared_ptr<const std::string>& text);
  std::size_t pages() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pages_.size();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }

  std::string page_dir_, vendor_dir_;
  Handlers handlers_;
  net::io_context ioc_{1};
  tcp::acceptor acceptor_;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::set<std::shared_ptr<Page>> pages_;
};

// One page's WebSocket: frames go out one at a time, in order, from its own queue.
class WebServer::Impl::Page : public std::enable_shared_from_this<Page> {
 public:
  Page(Impl& server, tcp::socket socket) : server_(server), ws_(std::move(socket)) {}

  void start(http::request<http::string_body> req) {
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return self->server_.closed(self.get());
      if (self->server_.handlers_.on_open) {
        self->send(std::make_shared<const std::string>(self->server_.handlers_.on_open()));
      }
      self->read();
    });
  }

  // Any thread: hands the frame to the page's own executor.
  void send(std::shared_ptr<const std::string> text) {
    net::post(ws_.get_executor(), [self = shared_from_this(), text] {
      if (self->queue_.size() >= kMaxQueued) self->queue_.erase(self->queue_.begin() + 1);
      self->queue_.push_back(text);
      if (self->queue_.size() == 1) self->write();
    });
  }

 private:
  void write() {
    ws_.text(true);
    ws_.async_write(net::buffer(*queue_.front()),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      if (ec) return self->server_.closed(self.get());
                      self->queue_.pop_front();
                      if (!self->queue_.empty()) self->write();
                    });
  }
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->server_.closed(self.get());
      const std::string text = beast::buffers_to_string(self->buffer_.data());
      self->buffer_.consume(self->buffer_.size());
      if (self->server_.handlers_.on_message) {
        std::weak_ptr<Page> weak = self;
        self->server_.handlers_.on_message(text, [weak](std::string answer) {
          if (auto page = weak.lock()) page->send(std::make_shared<const std::string>(answer));
        });
      }
      self->read();
    });
  }

  Impl& server_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::deque<std::shared_ptr<const std::string>> queue_;
};

void WebServer::Impl::open_page(tcp::socket socket, http::request<http::string_body> req) {
  auto page = std::make_shared<Page>(*this, std::move(socket));
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pages_.insert(page);
  }
  page->start(std::move(req));
}

void WebServer::Impl::broadcast(const std::shared_ptr<const std::string>& text) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& page : pages_) page->send(text);
}

WebServer::WebServer(const std::string& address, std::uint16_t port, std::string page_dir,
                     std::string vendor_dir)
    : impl_(std::make_unique<Impl>(address, port, std::move(page_dir), std::move(vendor_dir))) {}
WebServer::~WebServer() = default;

void WebServer::stop() { impl_->stop(); }
void WebServer::start(Handlers handlers) { impl_->start(std::move(handlers)); }

void WebServer::broadcast(std::string text) {
  impl_->broadcast(std::make_shared<const std::string>(std::move(text)));
}
std::uint16_t WebServer::port() const { return impl_->port(); }
std::size_t WebServer::pages() const { return impl_->pages(); }

}  // namespace aero::watch
