#pragma once
// Lockstep flow control toward the recorder. The plant waits for the controllers every
// period, but not for the recorder, which could fall behind until the writers' history (keep
// last 256) drops a sample it has not got: lost for good. So the plant does not begin period
// k until the recorder has every stream it expects up to k - window: what a writer holds for
// the recorder is then at most window + the recorder's report interval periods, below the
// history depth by construction (dds/topics.h checks it at compile time).
#include <cstdint>

namespace aero::loop {

class RecorderWindow {
 public:
  // window_periods 0: off (a rig that cannot pause, or no recorder).
  explicit RecorderWindow(std::uint64_t window_periods) : window_(window_periods) {}

  // The recorder has every expected stream from 0 through recorded_k.
  void report(std::uint64_t recorded_k) {
    if (!have_ || recorded_k > recorded_k_) recorded_k_ = recorded_k;
    have_ = true;
  }
  bool may_begin(std::uint64_t k) const {
    if (window_ == 0 || k < window_) return true;
    return have_ && k <= recorded_k_ + window_;
  }
  bool enabled() const { return window_ > 0; }
  std::uint64_t window() const { return window_; }

 private:
  std::uint64_t window_;
  std::uint64_t recorded_k_ = 0;
  bool have_ = false;
};

}  // namespace aero::loop
