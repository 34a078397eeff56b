#include "notify.h"

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include <cstdlib>
#include <fstream>

namespace aero::service {

Notify& Notify::instance() {
  static Notify n;
  return n;
}

Notify::Notify() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  systemd_ = socket != nullptr && *socket != '\0';
  const char* health = std::getenv("AERO_HEALTH_FILE");
  if (health != nullptr) health_file_ = health;
  // A restarted container keeps its files: its dead predecessor's must not say healthy.
  if (!health_file_.empty()) std::remove(health_file_.c_str());
  std::uint64_t usec = 0;
  // > 0 only when WATCHDOG_USEC is set (and WATCHDOG_PID, if set, is ours). A quarter of
  // the interval: a loop that waits up to 200 ms between turns still pings well within it.
  if (systemd_ && sd_watchdog_enabled(0, &usec) > 0) {
    watchdog_every_ = std::chrono::microseconds(usec / 4);
  }
  alive_every_ = watchdog_every_ != std::chrono::steady_clock::duration::zero()
                     ? watchdog_every_
                     : std::chrono::steady_clock::duration(std::chrono::seconds(1));
}

void Notify::loop(bool ready, const std::string& status) {
  if (!systemd_ && health_file_.empty()) return;
  if (ready && !ready_) {
    ready_ = true;
    if (systemd_) {
      const std::string message = "READY=1\nSTATUS=" + status;
      if (sd_notify(0, message.c_str()) < 0) spdlog::warn("sd_notify READY=1 failed");
    }
    spdlog::info("ready: {}", status);
  }
  const auto now = std::chrono::steady_clock::now();
  if (now - last_alive_ < alive_every_) return;
  last_alive_ = now;
  if (systemd_ && watchdog_every_ != std::chrono::steady_clock::duration::zero()) {
    sd_notify(0, "WATCHDOG=1");
  }
  // Healthy is ready and alive: the file exists only once the process is ready.
  if (ready_ && !health_file_.empty()) touch_health_file();
}

void Notify::touch_health_file() {
  // Rewritten, so its time is now: the health check asks for a file younger than 5 s.
  std::ofstream out(health_file_, std::ios::trunc);
  out << "ready\n";
  static bool said = false;  // once: a health check that fails says the rest
  if (!out && !said) {
    spdlog::warn("cannot write the health file {}", health_file_);
    said = true;
  }
}

void Notify::stopping() {
  if (systemd_) sd_notify(0, "STOPPING=1");
  if (!health_file_.empty()) std::remove(health_file_.c_str());
}

}  // namespace aero::service
