#pragma once
// What a service is told on its command line: its options (aero/cli/args.h) and the ones every
// service takes, the loop's timing, the start timeout, an operator tool's security options.
#include <string>
#include <vector>

#include "aero/cli/args.h"
#include "aero/dds/topics.h"

namespace aero::service {

using cli::Option;

// A service's options (aero/cli/args.h) and those every service takes after them: --secure DIR
// (see secure_as), --check and --config-dir. Parses at once: --help exits 0, a refused command
// line 2.
class Args : public cli::Args {
 public:
  Args(int argc, char** argv, std::string program, std::string summary,
       std::vector<Option> options);
  // --check: the process stops once its files are loaded and validated, before any DDS.
  bool check_only() const { return flag("--check"); }
};

// --start-timeout S of a process that waits for the loop's peers (peer_reporter.h). Not given:
// forever under systemd, or when stderr is not a terminal (the launcher's log: the plant's own
// start timeout ends the run), else 60 s. Exits 2 naming the option on a negative value.
Option start_timeout_option();
double start_timeout_s(const Args& args);

// The loop's timing from the options --mode (lockstep|realtime) and --period (s); exits 2
// naming the option on a bad value.
dds::LoopTiming loop_timing(const Args& args);

// An operator's tool (aero_ctl, aero_topic): --secure DIR and --identity NAME (default
// operator), for secure_as(args.get("--secure"), args.get("--identity")).
std::vector<Option> operator_security_options();

}  // namespace aero::service
