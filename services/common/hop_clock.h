#pragma once
// The clock of the per-hop latency budget: the *_ns fields idl/aero.idl marks "diagnostic
// only" (never control). steady_clock is CLOCK_MONOTONIC on Linux, one clock for every process
// of a host, so a time written by one process and read by another gives the hop between them.
#include <chrono>
#include <cstdint>

namespace aero::service {

inline std::int64_t hop_clock_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace aero::service
