#pragma once
// The budget of one period of the loop: where the time goes between the plant
// writing the sensors sample of period k and taking the command of the controller in charge
// for it, from the diagnostic times the samples carry (service/hop_clock.h):
//
//   sensors_transit   plant writes sensors      → estimator takes them
//   estimator         estimator takes sensors   → writes the state (the Kalman update inside)
//   state_transit     estimator writes state    → controller takes it
//   controller        controller takes state    → writes its command (its step inside)
//   command_transit   controller writes command → plant takes it
//
// Each hop is one process's wake-up and work or one DDS delivery, so the sum is the loop
// latency the bench reports, and each part says what a change would have to shorten.
#include <algorithm>
#include <array>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

namespace aero::loop {

struct HopTimes {  // monotonic clock [ns]; 0: not carried (an older writer)
  std::int64_t sensors_written = 0, sensors_taken = 0, state_written = 0, state_taken = 0,
               command_written = 0, command_taken = 0;
};

class HopBudget {
 public:
  static constexpr std::array<const char*, 5> kHops = {
      "sensors_transit", "estimator", "state_transit", "controller", "command_transit"};

  void reserve(std::size_t periods) {
    for (auto& h : hops_ns_) h.reserve(periods);
  }
  // A period whose times are not all there, or run backwards, is left out.
  void add(const HopTimes& t) {
    const std::array<std::int64_t, 6> at = {t.sensors_written, t.sensors_taken,   t.state_written,
                                            t.state_taken,     t.command_written, t.command_taken};
    for (std::size_t i = 0; i < at.size(); ++i) {
      if (at[i] <= 0 || (i > 0 && at[i] < at[i - 1])) return;
    }
    for (std::size_t i = 0; i < kHops.size(); ++i) hops_ns_[i].push_back(at[i + 1] - at[i]);
  }
  std::size_t periods() const { return hops_ns_[0].size(); }

  // "sensors_transit 40 / 75 us, estimator ..." (p50 / p99).
  std::string line() const {
    std::ostringstream o;
    for (std::size_t i = 0; i < kHops.size(); ++i) {
      o << (i ? ", " : "") << kHops[i] << " " << percentile_us(i, 0.5) << " / "
        << percentile_us(i, 0.99) << " us";
    }
    return o.str();
  }

  double percentile_us(std::size_t hop, double p) const {
    std::vector<std::int64_t> v = hops_ns_[hop];
    if (v.empty()) return 0.0;
    const auto n = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n), v.end());
    return static_cast<double>(v[n] / 100) / 10.0;  // 0.1 µs
  }

 private:
  std::array<std::vector<std::int64_t>, kHops.size()> hops_ns_;
};

}  // namespace aero::loop
