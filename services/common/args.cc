#include "args.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>

#include "aero/cli/config_dir.h"
#include "config_paths.h"

namespace aero::service {

Args::Args(int argc, char** argv, std::string program, std::string summary,
           std::vector<Option> options)
    : cli::Args(std::move(program), std::move(summary), std::move(options)) {
  add({"--secure", "DIR", "",
       "DDS-Security: the lab's certificates and permissions (tools/aero secure init; default "
       "$AERO_SECURE_DIR, none: unsecured)"});
  add({"--check", "", "",
       "load and validate every file this process would use (configs, the lab's security "
       "files), then exit: 0 good, 2 bad (file, line, field); no DDS"});
  add(cli::config_dir_option());
  parse(argc, argv);
  set_config_dir_option(get("--config-dir"));
}

Option start_timeout_option() {
  return {"--start-timeout", "S", "",
          "give up after S s without a peer on some link (0: wait forever; default: forever "
          "under systemd or with a log for stderr, 60 s on a terminal)"};
}

double start_timeout_s(const Args& args) {
  if (args.get("--start-timeout").empty()) {
    const bool systemd = std::getenv("NOTIFY_SOCKET") != nullptr;
    return systemd || isatty(STDERR_FILENO) == 0 ? 0.0 : 60.0;
  }
  return args.number("--start-timeout", 0.0);
}

dds::LoopTiming loop_timing(const Args& args) {
  dds::LoopTiming t;
  const std::string& mode = args.choice("--mode", {"lockstep", "realtime"});
  t.mode = mode == "lockstep" ? dds::TimingMode::kLockstep : dds::TimingMode::kRealtime;
  const double period_s = args.number("--period", 1e-4, 0.1);
  t.period_ns = std::llround(period_s * 1e9);
  return t;
}

std::vector<Option> operator_security_options() {
  return {{"--secure", "DIR", "", "DDS-Security with the lab in DIR (default $AERO_SECURE_DIR)"},
          {"--identity", "NAME", "operator", "the lab identity to act as"}};
}

}  // namespace aero::service
