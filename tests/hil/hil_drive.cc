// aero_hil_drive: holds fixed voltages on the (emulated) AERO through the HIL backend until
// SIGTERM/SIGINT, then leaves the way the plant does (safe(), then the destructor). For the
// test that a signal never leaves a motor powered, and for the first-run checks on a real
// AERO (docs/HIL.md): it prints the sensors ten times a second.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <string>

#include "aero/cli/args.h"
#include "hil_backend.h"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  const aero::cli::Args args(
      argc, argv, "aero_hil_drive",
      "Holds V0 and V1 on the (emulated) AERO through the HIL backend until SIGTERM/SIGINT, then "
      "leaves as EXIT says; prints the sensors ten times a second.",
      {},
      {{"CONFIG", "the HIL backend's config (.pbtxt)"},
       {"PERIOD_S", "the period, s"},
       {"V0", "the pitch motor's voltage"},
       {"V1", "the yaw motor's voltage"},
       {"EXIT", "safe (default: safe(), then the destructor), destructor or throw", false}});
  const double period_s = args.number("PERIOD_S", 1e-4, 0.1);
  const aero::InputVector u(args.number("V0", -24.0, 24.0), args.number("V1", -24.0, 24.0));
  const std::string exit_mode = args.positional("EXIT").empty()
                                    ? "safe"
                                    : args.choice("EXIT", {"safe", "destructor", "throw"});
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  try {
    auto backend = aero::hil::make_hil_backend(args.positional("CONFIG"), period_s);
    backend->start();
    const auto print_every = static_cast<std::uint64_t>(std::ceil(0.1 / period_s));
    for (std::uint64_t k = 0; !g_stop; ++k) {
      const aero::SensorReading r = backend->read(k, 0);
      backend->write(u);
      if (k % print_every == 0) {
        std::printf(
            "pitch %7.2f deg  yaw %7.2f deg  gyro %+.3f %+.3f %+.3f rad/s  applied %+.2f %+.2f V\n",
            aero::rad_to_deg(r.pitch_rad), aero::rad_to_deg(r.yaw_rad), r.gyro_rad_s.x(),
            r.gyro_rad_s.y(), r.gyro_rad_s.z(), r.applied[0], r.applied[1]);
        std::fflush(stdout);
      }
    }
    if (exit_mode == "throw") throw std::runtime_error("stopped by a signal (exception path)");
    if (exit_mode == "safe") backend->safe();
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "aero_hil_drive: " << e.what() << "\n";
    return 1;
  }
}
