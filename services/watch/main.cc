// aero_watch: the live view of a running loop. Follows the run on the DDS domain (read-only)
// and serves a page on 127.0.0.1: pitch and yaw against the command, the applied voltages and
// every controller's command, the scoreboard; with --foxglove, every topic and the rig in 3D to
// Foxglove (foxglove.websocket.v1); with --operator, selects from the page's buttons or a
// Foxglove client's aero/select, through aero_ctl select, the operator's path. README, "Watch a
// run live"; docs/DESIGN.md, "The live view" and "Foxglove, live".
#include <arpa/inet.h>
#include <fcntl.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "aero/config/tool_output.pb.h"
#include "aero/report/json.h"
#include "aero/service/args.h"
#include "aero/service/config_paths.h"
#include "aero/service/lifecycle.h"
#include "foxglove_feed.h"
#include "foxglove_server.h"
#include "operator_select.h"
#include "watch_node.h"
#include "web_server.h"

using namespace aero;
using Clock = std::chrono::steady_clock;

namespace {

// The folder of this program (build/bin): aero_ctl sits beside it.
std::string program_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  return std::filesystem::path(std::string(buf, n)).parent_path().string();
}

// What the page sent, read against its schema (WatchSelect): the order of a select, or "" for
// anything else.
std::string select_of(const std::string& text) {
  aero::report::WatchSelect select;
  try {
    aero::report::parse_strict(text, &select);
  } catch (const aero::report::JsonSchemaError& e) {
    spdlog::warn("ignored a message from the page: {}", e.what());
    return "";
  }
  return select.select();
}

std::string select_answer(const std::string& order, int exit_code, const std::string& text) {
  aero::report::WatchSelectAnswer answer;
  answer.set_type("select_answer");
  answer.set_order(order);
  answer.set_exit(exit_code);
  answer.set_text(text);
  return aero::report::to_json(answer, aero::report::JsonLayout::kCompact);
}

// setns(2) into the network namespace of `file` for this thread and every thread it makes.
void join_netns(const std::string& file) {
  const int fd = open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || setns(fd, CLONE_NEWNET) != 0) {
    throw std::runtime_error("cannot join the network namespace " + file + ": " +
                             std::strerror(errno));
  }
  close(fd);
}

bool is_ip_address(const std::string& s) {
  unsigned char buf[sizeof(in6_addr)];
  return inet_pton(AF_INET, s.c_str(), buf) == 1 || inet_pton(AF_INET6, s.c_str(), buf) == 1;
}

// A Foxglove client's publish (only offered with --operator): a select on aero/select, through
// aero_ctl as the page's; the plant's answer goes back to that client as a status.
watch::FoxgloveServer::OnPublish select_on_publish(watch::OperatorSelect& selects) {
  return [&selects](const std::string& topic, const std::string& encoding,
                    const std::string& payload, watch::FoxgloveServer::Reply reply) {
    using foxglove::StatusLevel;
    if (topic != watch::kSelectTopic || encoding != "json") {
      reply(StatusLevel::kError, "only " + std::string(watch::kSelectTopic) +
                                     " (json) can be published here, not " + topic);
      return;
    }
    std::string why;
    const auto order = watch::select_order_of(payload, why);
    if (!order) {
      reply(StatusLevel::kError, "select: " + why);
      return;
    }
    spdlog::info("select {} from a Foxglove client", *order);
    selects.select(*order, [reply](const watch::SelectAnswer& a) {
      spdlog::info("select {}: exit {}: {}", a.order, a.exit_code, a.text);
      reply(a.exit_code == 0 ? StatusLevel::kInfo : StatusLevel::kError,
            "select " + a.order + ": " + a.text);
    });
  };
}

std::vector<cli::Option> options() {
  return {
      {"--port", "PORT", "8470", "the page's TCP port (0: any free port, printed)"},
      {"--foxglove", "", "",
       "also serve the loop to Foxglove (WebSocket foxglove.websocket.v1) on --foxglove-port"},
      {"--foxglove-port", "PORT", "8765", "the Foxglove server's TCP port (0: any free port)"},
      {"--listen", "ADDR", "127.0.0.1",
       "the address both servers listen on (README: what another one exposes)"},
      {"--controllers", "ID,ID,...", "cascade", "the run's controllers"},
      {"--controller-configs", "NAME,NAME,...", "",
       "their config files, for the shadows' predicted index (none: no prediction)"},
      {"--model", "NAME|FILE", "nonlinear", "plant model the shadows are predicted on"},
      {"--design-model", "FILE", "", "the controllers' replaced design model (aero_controller)"},
      {"--mode", "MODE", "lockstep", "lockstep or realtime (the run's)"},
      {"--period", "S", "0.002", "the run's control period"},
      {"--frames-per-s", "N", "25", "WebSocket frames a second"},
      {"--history", "S", "10", "plant seconds of plot a page is given when it connects"},
      {"--operator", "", "",
       "allow selects from the page and from Foxglove clients (with --secure: as --identity)"},
      {"--identity", "NAME", "operator", "the lab identity aero_ctl selects as"},
      {"--reader-identity", "NAME", "recorder",
       "with --secure: the lab identity this watch reads as (one that reads every topic)"},
      {"--netns", "FILE", "",
       "join this network namespace (/proc/PID/ns/net of the run's launcher) for DDS, after "
       "opening the page's port here: the page stays on this 127.0.0.1"},
      {"--web", "DIR", "",
       "the page's files (default: $AERO_WEB_DIR, else share/aero/web beside this program's "
       "bin/: in the build tree a link to web/, with node_modules from setup)"},
      {"--log-level", "LEVEL", "info", "trace, debug, info, warn, error"}};
}

// As the configs are found (service::config_dir): told, else beside the program. No path is
// compiled in, so an installed watch never reads the source tree.
std::string web_dir(const std::string& told) {
  if (!told.empty()) return told;
  const char* env = std::getenv("AERO_WEB_DIR");
  if (env != nullptr && *env != '\0') return env;
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("web") : (exe.parent_path().parent_path() / "share/aero/web").string();
}

// The run the watch follows, from its options.
watch::WatchConfig watch_config(const service::Args& args) {
  watch::WatchConfig cfg;
  cfg.controllers = args.list("--controllers");
  for (const auto& c : args.list("--controller-configs")) {
    cfg.controller_configs.push_back(service::resolve_config(c, "controllers"));
  }
  cfg.plant_path = service::resolve_config(args.get("--model"), "plant");
  cfg.design_model = args.get("--design-model");
  cfg.timing = service::loop_timing(args);
  cfg.period_s = args.number("--period", 1e-4, 0.1);
  cfg.history_s = args.number("--history", 1.0, 3600.0);
  cfg.operator_mode = args.flag("--operator");
  return cfg;
}

// The Foxglove server (--foxglove): a client may publish only with --operator.
std::unique_ptr<watch::FoxgloveServer> foxglove_server(const service::Args& args,
                                                       const watch::WatchConfig& cfg,
                                                       const std::string& address,
                                                       std::uint16_t port) {
  if (!args.flag("--foxglove")) return nullptr;
  watch::FoxgloveServer::Options options;
  options.client_publish = cfg.operator_mode;
  options.refusal =
      "publishing is refused: this aero_watch was started without --operator (read-only)";
  options.metadata = {{"controllers", args.get("--controllers")},
                      {"mode", args.get("--mode")},
                      {"period_s", args.get("--period")},
                      {"operator", cfg.operator_mode ? "true" : "false"}};
  return std::make_unique<watch::FoxgloveServer>(address, port, options);
}

// The page: a select from it goes through aero_ctl (only with --operator), the answer back.
watch::WebServer::Handlers page_handlers(watch::WatchNode& node, const watch::WatchConfig& cfg,
                                         watch::OperatorSelect& selects) {
  watch::WebServer::Handlers handlers;
  handlers.on_open = [&node] { return node.hello(); };
  handlers.on_message = [&cfg, &selects](const std::string& text,
                                         std::function<void(std::string)> reply) {
    const std::string order = select_of(text);
    if (order.empty()) return;
    if (!cfg.operator_mode) {
      reply(select_answer(order, 2, "read-only: this watch was started without --operator"));
      return;
    }
    spdlog::info("select {} from the page", order);
    selects.select(order, [reply](const watch::SelectAnswer& a) {
      spdlog::info("select {}: exit {}: {}", a.order, a.exit_code, a.text);
      reply(select_answer(a.order, a.exit_code, a.text));
    });
  };
  return handlers;
}

// Frames to the page at --frames-per-s until a stop is asked; the node polled between them.
void serve(watch::WatchNode& node, watch::WebServer& server, double frames_per_s) {
  const auto frame_period = std::chrono::duration<double>(1.0 / frames_per_s);
  auto next_frame = Clock::now();
  while (!service::StopSignal::instance().requested()) {
    node.poll();
    if (Clock::now() < next_frame) continue;
    next_frame += std::chrono::duration_cast<Clock::duration>(frame_period);
    if (next_frame < Clock::now()) next_frame = Clock::now();
    server.broadcast(node.frame());
  }
}

}  // namespace

int main(int argc, char** argv) {
  service::StopSignal::instance();
  service::Args args(
      argc, argv, "aero_watch",
      "The live view of a running loop: serves a page on 127.0.0.1:PORT (WebSocket push, the\n"
      "plots and the scoreboard) and, with --foxglove, the loop to Foxglove on\n"
      "ws://127.0.0.1:FOXGLOVE-PORT (every topic, the rig in 3D, the plant's events).\n"
      "Read-only on the DDS domain; with --operator the page and Foxglove clients can select\n"
      "who is in charge, through aero_ctl select (the plant's own answer is shown).",
      options());
  service::init_logging("watch", args.get("--log-level"));
  return service::run_main([&] {
    const std::string secure_dir = args.get("--secure");
    service::secure_as(args, args.get("--reader-identity"));
    const watch::WatchConfig cfg = watch_config(args);
    const double frames_per_s = args.number("--frames-per-s", 1.0, 100.0);
    const std::string web = web_dir(args.get("--web"));
    const std::string vendor = web + "/node_modules/uplot/dist";
    if (!std::filesystem::exists(web + "/index.html") ||
        !std::filesystem::exists(vendor + "/uPlot.iife.min.js")) {
      spdlog::error("the page's files are not in {} (uPlot comes with tools/aero setup)", web);
      return 2;
    }
    // The ports first, in the namespace we were started in (the operator's browser is there);
    // then DDS, and every thread, in the run's. 127.0.0.1 unless told: the page is the lab's,
    // not the network's.
    const auto port = static_cast<std::uint16_t>(args.integer("--port", 0, 65535));
    const auto foxglove_port =
        static_cast<std::uint16_t>(args.integer("--foxglove-port", 0, 65535));
    const std::string address = args.get("--listen");
    if (!is_ip_address(address)) {
      spdlog::error("--listen {} is not an IPv4 or IPv6 address", address);
      return 2;
    }
    watch::WebServer server(address, port, web, vendor);
    std::unique_ptr<watch::FoxgloveServer> foxglove =
        foxglove_server(args, cfg, address, foxglove_port);
    if (address != "127.0.0.1") {
      spdlog::warn("listening on {}: whoever reaches it sees the run{}", address,
                   cfg.operator_mode ? ", and can select who is in charge" : "");
    }
    if (!args.get("--netns").empty()) join_netns(args.get("--netns"));
    watch::WatchNode node(cfg);
    watch::OperatorSelect selects(program_dir() + "/aero_ctl", secure_dir, args.get("--identity"));
    std::unique_ptr<watch::FoxgloveFeed> feed;
    if (foxglove) {
      feed = std::make_unique<watch::FoxgloveFeed>(
          *foxglove, static_cast<std::int64_t>(std::llround(cfg.period_s * 1e9)));
      node.attach(feed.get());
    }
    server.start(page_handlers(node, cfg, selects));
    std::printf("aero_watch: http://%s:%u/ (%s)\n", address.c_str(), server.port(),
                cfg.operator_mode ? "operator: selects allowed" : "read-only");
    if (foxglove) {
      // Only with --operator does the server offer clientPublish; it refuses every publish
      // otherwise, and says so to the client.
      foxglove->start(select_on_publish(selects));
      std::printf("aero_watch: foxglove ws://%s:%u (%s)\n", address.c_str(), foxglove->port(),
                  cfg.operator_mode ? "operator: select on aero/select" : "read-only");
    }
    std::fflush(stdout);
    serve(node, server, frames_per_s);
    if (foxglove) foxglove->stop();  // before the node and the feed its handlers use go
    server.stop();
    service::log_cpu_usage();
    return 0;
  });
}
