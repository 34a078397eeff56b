#pragma once
// How a process tells its supervisor it is up and alive, the one place the services do.
// systemd (sd_notify(3)): READY=1 once the process has matched what it needs (its unit's
// start job, and so aero.target, wait for that), WATCHDOG=1 from its loop (a process whose
// loop stalls is killed, and its unit's restart policy applies), STOPPING=1 when it leaves
// (run_main). docker-compose's health check: with AERO_HEALTH_FILE set, the same two facts
// as that file, touched from the loop once ready and removed at start and at exit
// (deploy/compose/docker-compose.yml).
// Without NOTIFY_SOCKET and AERO_HEALTH_FILE, every call does nothing.
#include <chrono>
#include <string>

namespace aero::service {

class Notify {
 public:
  static Notify& instance();

  // From the process's loop, every turn: READY=1 with `status` the first time `ready` is
  // true; then WATCHDOG=1 (and the health file) at most every quarter of the unit's
  // WatchdogSec (every second for the file without it).
  void loop(bool ready, const std::string& status);
  void stopping();

 private:
  Notify();
  void touch_health_file();

  bool systemd_ = false;     // NOTIFY_SOCKET is set
  std::string health_file_;  // AERO_HEALTH_FILE
  bool ready_ = false;
  std::chrono::steady_clock::duration watchdog_every_{};  // zero: systemd asked for none
  std::chrono::steady_clock::duration alive_every_{};
  std::chrono::steady_clock::time_point last_alive_{};
};

}  // namespace aero::service
