#pragma once
// The live view's web server: the page's static files over HTTP and a WebSocket (/ws) that
// pushes every frame to every page, on 127.0.0.1 only. Boost.Beast (Debian's libboost-dev,
// header-only) on one thread of its own: the DDS side never waits for a browser.
//
// A page that reads slower than frames come loses frames, never memory: each connection holds
// at most kMaxQueued frames, and a new one replaces the oldest.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace aero::watch {

class WebServer {
 public:
  static constexpr std::size_t kMaxQueued = 8;

  struct Handlers {
    // What a page gets first when it connects (the history so far).
    std::function<std::string()> on_open;
    // A text message from a page; `reply` sends an answer to that page alone (any thread).
    std::function<void(const std::string& text, std::function<void(std::string)> reply)> on_message;
  };

  // Listens on address:port (port 0: any free one) in the network namespace of the caller,
  // for `page_dir` at / and `vendor_dir` at /vendor/. Throws std::runtime_error when it
  // cannot listen there. Nothing is served before start().
  WebServer(const std::string& address, std::uint16_t port, std::string page_dir,
            std::string vendor_dir);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  // Starts serving, on a thread of its own (made in the caller's network namespace then: it
  // may differ from the listening socket's, see aero_watch --netns).
  void start(Handlers handlers);
  // Stops serving (the handlers are not called after it returns). The destructor does too.
  void stop();
  // Sends `text` to every connected page; callable from any thread.
  void broadcast(std::string text);
  std::uint16_t port() const;
  std::size_t pages() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aero::watch
