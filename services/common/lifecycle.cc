#include "lifecycle.h"

#include <fcntl.h>
#include <pthread.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <thread>

#include "aero/config/text_proto.h"
#include "aero/dds/data_sharing.h"
#include "aero/dds/participant.h"
#include "aero/secure/security_files.h"
#include "notify.h"

namespace aero::service {

// SIGINT and SIGTERM are blocked in every thread and taken by one thread with sigwait, so
// the stop can safely wake the waitset (a signal handler could not lock its mutex).
StopSignal::StopSignal() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([this, set] {
    int sig = 0;
    sigwait(&set, &sig);
    stop_ = true;
    guard_.set_trigger_value(true);
  }).detach();
}

StopSignal& StopSignal::instance() {
  static StopSignal s;
  return s;
}

// Fast DDS's own messages go to stderr with ours, never into a tool's stdout (a JSON reply);
// AERO_DDS_LOG=warning (or info) lets through more than its errors, to see what it does.
static void route_fast_dds_log() {
  using eprosima::fastdds::dds::Log;
  auto consumer = std::make_unique<eprosima::fastdds::dds::StdoutErrConsumer>();
  consumer->stderr_threshold(Log::Kind::Info);
  Log::ClearConsumers();
  Log::RegisterConsumer(std::move(consumer));
  const char* env = std::getenv("AERO_DDS_LOG");
  const std::string kind = env == nullptr ? "" : env;
  if (kind == "warning") Log::SetVerbosity(Log::Kind::Warning);
  if (kind == "info") Log::SetVerbosity(Log::Kind::Info);
}

void init_logging(const std::string& process_name, const std::string& level) {
  auto logger = spdlog::stderr_color_mt(process_name);
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(level));
  route_fast_dds_log();
}

void log_cpu_usage() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  spdlog::info("cpu: user {:.3f} s, system {:.3f} s", u.ru_utime.tv_sec + u.ru_utime.tv_usec * 1e-6,
               u.ru_stime.tv_sec + u.ru_stime.tv_usec * 1e-6);
}

namespace {
std::atomic<bool> body_returned{false};  // run_main: the body is done, its teardown too

constexpr int kMaxHandshakeRestarts = 3;
constexpr const char* kRestartsVar = "AERO_HANDSHAKE_RESTARTS";  // set by start_again

int handshake_restarts() {
  const char* env = std::getenv(kRestartsVar);
  return env == nullptr ? 0 : std::atoi(env);
}

// This process again, as it was started (/proc/self: the program and its arguments), in the
// same pid, so the launcher, systemd and a container runtime still know it. The descriptors it
// held go with the old image.
[[noreturn]] void start_again() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  for (std::size_t at = 0; at < cmdline.size();) {
    const std::size_t end = cmdline.find('\0', at);
    args.push_back(cmdline.substr(at, end - at));
    at = end == std::string::npos ? cmdline.size() : end + 1;
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (const auto& fd : std::filesystem::directory_iterator("/proc/self/fd")) {
    const int n = std::atoi(fd.path().filename().c_str());
    if (n > 2) fcntl(n, F_SETFD, FD_CLOEXEC);
  }
  setenv(kRestartsVar, std::to_string(handshake_restarts() + 1).c_str(), 1);
  spdlog::default_logger()->flush();
  execv("/proc/self/exe", argv.data());
  spdlog::error("cannot start again: {}", std::strerror(errno));
  std::_Exit(1);
}

}  // namespace

void restart_if_handshake_stuck(const dds::Participant& p) {
  const auto stuck = p.stuck_handshake();
  if (!stuck) return;
  const int done = handshake_restarts();
  if (done < kMaxHandshakeRestarts) {
    throw HandshakeStuck(fmt::format(
        "DDS-Security: the handshake with '{}' has had no verdict for {:.1f} s (Fast DDS 2.9.1 "
        "can leave one stuck): starting again as a new participant (restart {} of {})",
        stuck->peer, stuck->waited_s, done + 1, kMaxHandshakeRestarts));
  }
  static bool said = false;
  if (!said) {
    spdlog::error(
        "DDS-Security: the handshake with '{}' has had no verdict for {:.1f} s, and {} "
        "restarts did not help: waiting on",
        stuck->peer, stuck->waited_s, done);
    said = true;
  }
}

int bounded_teardown(int code, double limit_s) {
  std::thread([code, limit_s] {
    std::this_thread::sleep_for(std::chrono::duration<double>(limit_s));
    if (body_returned) return;
    spdlog::error(
        "the DDS teardown did not end in {:.1f} s (Fast DDS 2.9.1 can deadlock there when a "
        "secured peer leaves at the same moment); exiting with {} as the run ended",
        limit_s, code);
    spdlog::default_logger()->flush();
    std::_Exit(code);
  }).detach();
  return code;
}

int run_main(const std::function<int()>& body) {
  const int rc = [&] {
    try {
      // What a unit or container gives every process, checked before anything starts: a
      // domain out of range or a DDS profile that is not there is a configuration error
      // (exit 2: systemd does not restart it, RestartPreventExitStatus), not a run failure.
      try {
        dds::domain_id_from_env();
        dds::check_profile();
        dds::handshake_timeout_s_from_env();
        dds::delivery_from_env();
      } catch (const dds::DdsError& e) {
        spdlog::error("{}", e.what());
        return 2;
      }
      const int code = body();
      body_returned = true;
      return code;
    } catch (const HandshakeStuck& e) {
      // Here the body's participants are gone: their peers see them leave.
      if (StopSignal::instance().requested()) return 1;
      spdlog::warn("{}", e.what());
      start_again();
    } catch (const config::ConfigError& e) {
      spdlog::error("{}", e.what());
      return 2;
    } catch (const secure::SecurityError& e) {
      spdlog::error("security: {}", e.what());
      return 2;
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      return 1;
    }
  }();
  Notify::instance().stopping();
  return rc;
}

bool secure_as(const Args& args, const std::string& identity) {
  return secure_as(args.get("--secure"), identity);
}

bool secure_as(std::string dir, const std::string& identity) {
  if (dir.empty()) {
    const char* env = std::getenv("AERO_SECURE_DIR");
    if (env != nullptr) dir = env;
  }
  if (dir.empty()) return false;
  dds::use_security(secure::files_for(dir, identity));
  spdlog::info("DDS-Security on: identity '{}' of {}", identity, dir);
  return true;
}

}  // namespace aero::service
