#pragma once
// When the setpoint process says its whole schedule again. Fast DDS 2.9 does not always hand
// the transient-local history to a reader that matches late (eProsima/Fast-DDS#3822), so each
// new reader (the run's at the start, a restarted controller, a viewer) is given the schedule
// again every kEvery for kFor after it matched. Not for the whole run: in real time every
// resend (each step to every reader, at the loop's priority) stalled the loop by 2-4 ms, and
// a 500 Hz run with four controllers held the last command 10-30 times in 80 s, against 0-2
// without (docs/DESIGN.md, "Real time: a common cause is not a controller's failure").
//
// Pure: the time and the writer's count of readers matched so far come from the caller.
#include <chrono>
#include <cstdint>
#include <optional>

namespace aero::service {

class ScheduleResend {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::milliseconds kEvery{500};
  static constexpr std::chrono::milliseconds kFor{5000};

  // matches_ever: readers the writer has matched so far (a new one makes it grow). True when
  // the schedule is to be said again now.
  bool due(Clock::time_point now, std::uint32_t matches_ever) {
    if (matches_ever > matches_) {
      matches_ = matches_ever;
      last_match_ = now;
      next_ = now + kEvery;
    }
    if (!last_match_ || now - *last_match_ > kFor || now < next_) return false;
    next_ = now + kEvery;
    return true;
  }

 private:
  std::uint32_t matches_ = 0;
  std::optional<Clock::time_point> last_match_;
  Clock::time_point next_{};
};

}  // namespace aero::service
