#pragma once
// How a service process starts, runs and ends: the stop signal, logging, DDS-Security for its
// participants, main()'s errors and exit codes, the restart of a stuck handshake, a bounded
// teardown.
#include <fastrtps/rtps/common/Time_t.h>

#include <atomic>
#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <functional>
#include <stdexcept>
#include <string>

#include "aero/dds/participant.h"
#include "aero/service/args.h"

namespace aero::service {

// SIGINT/SIGTERM set the stop flag and wake the waitset through the guard condition.
// Call instance() first thing in main(), before any DDS thread exists.
class StopSignal {
 public:
  bool requested() const { return stop_.load(); }
  eprosima::fastdds::dds::GuardCondition& condition() { return guard_; }
  static StopSignal& instance();

 private:
  StopSignal();
  std::atomic<bool> stop_{false};
  eprosima::fastdds::dds::GuardCondition guard_;
};

// main()'s body: a configuration error (file, line, field), a refused security file, an
// AERO_DOMAIN_ID out of range or an AERO_DDS_PROFILE that does not load exits 2, any other
// error 1; each is said once, by this process. Says STOPPING=1 to systemd (notify.h).
// HandshakeStuck from the body starts the process again (below).
int run_main(const std::function<int()>& body);

// For the body's last line, `return service::bounded_teardown(node.run());`: once the run's work
// is done and said, the DDS entities going away must not hold the process. Fast DDS 2.9.1 can
// deadlock there in a secured participant when a peer leaves at the same moment (its discovery
// thread holds the security manager and waits for the event thread, stuck on a lock: DESIGN.md,
// "DDS-Security"). If
// run_main has not seen the body return within `limit_s`, the process says so and ends with
// `code`, as it would have.
int bounded_teardown(int code, double limit_s = 10.0);

// DDS-Security: a handshake of this process's participant had no verdict in time
// (secure/handshake_watch.h). run_main, once the body has let go of every DDS entity, starts
// the process again as it was started (same program, arguments and pid), so it is discovered
// as a new participant and handshakes afresh; at most 3 times, and never once a stop is asked.
class HandshakeStuck : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// Throws HandshakeStuck if a handshake of `p` is stuck and restarts are left (once none are, says
// so once and returns). Only a process that has not begun its part of the run calls it: the
// plant before period 0, the others while they report their matches (peer_reporter.h).
void restart_if_handshake_stuck(const dds::Participant& p);

// DDS-Security for this process: with --secure DIR (default: $AERO_SECURE_DIR), every
// participant it creates authenticates as `identity` of the lab in DIR (tools/aero secure
// init) and is held to that identity's permissions. Checks the files first; throws
// secure::SecurityError naming the file and field refused. Returns whether it is secured.
// Call it before the first participant is created.
bool secure_as(const Args& args, const std::string& identity);
// The same for a program without Args (aero_ctl): `dir` empty means $AERO_SECURE_DIR.
bool secure_as(std::string dir, const std::string& identity);

// How long a process's waitset waits: briefly during the start handshake (a match does not
// wake it, and its peer report should go out soon), longer once the run has begun.
inline eprosima::fastrtps::Duration_t wait_period(bool started) {
  return eprosima::fastrtps::Duration_t(0, started ? 200000000u : 20000000u);
}

// spdlog to stderr, one line per event, with the process name.
void init_logging(const std::string& process_name, const std::string& level = "info");

// Logs this process's CPU time (getrusage), one line, for the benchmark.
void log_cpu_usage();

}  // namespace aero::service
