#pragma once
// The scoreboard of a running loop, as the samples come (tools/aero watch): the run's
// performance index so far, and per controller its periods in charge, how far its commands
// were from the applied input, and the index it would have reached (shadow prediction).
// The same pieces as the recorder's end-of-run summary, fed live:
//
//   PI so far   PerformanceIndex (Eq. 159) over the true angles of the periods seen
//   rms diff    CommandDifference over the periods the controller was not in charge
//   predicted   ShadowPredictor per controller, fed (k, x̂_k, x_sync, u_applied(k−1))
//
// Samples of one period come on several topics in any order. A period is taken, in period
// order, once samples of kSettlePeriods later periods have come (by then every stream has
// said what it will say of it); a sample for a period already taken is dropped. Samples lost
// on the way (real time, best effort) leave a period without that part: it is simply not
// counted there. Pure: no I/O, no clock; the shell feeds it.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aero/scenario/setpoint_schedule.h"
#include "aero/scoring/command_difference.h"
#include "aero/scoring/performance_index.h"
#include "aero/sim/shadow_predictor.h"

namespace aero {

// Everything seen of one period, once taken.
struct LivePeriod {
  std::uint64_t k = 0;
  std::int64_t t_ns = 0;
  Reference reference;                  // the command signal in force (zero without a schedule)
  std::optional<StateVector> truth;     // simulation only
  std::optional<StateVector> estimate;  // what the controllers were given
  std::optional<InputVector> applied_v;
  std::string applied_from;  // "" for the safe output
  std::map<std::string, InputVector> commands_v;
};

struct LiveControllerScore {
  std::uint64_t commands = 0;
  std::uint64_t periods_in_charge = 0;
  CommandDifference difference;
  std::optional<double> predicted_pi;  // none without a predictor
};

class LiveScores {
 public:
  static constexpr std::uint64_t kSettlePeriods = 16;

  LiveScores(std::vector<std::string> controllers, double period_s);

  // The command signal; periods taken before it was known have no reference and no index.
  void set_schedule(SetpointSchedule schedule) { schedule_ = std::move(schedule); }
  bool has_schedule() const { return !schedule_.empty(); }
  // A shadow predictor for `id` (built on the same schedule); fed every period taken from
  // now on. Its index is the controller's predicted_pi.
  void set_predictor(const std::string& id, std::unique_ptr<ShadowPredictor> predictor);

  void add_sensors(std::uint64_t k, std::int64_t t_ns, const std::optional<StateVector>& truth);
  // x_estimate of period k, with the input the plant applied in period k−1.
  void add_state(std::uint64_t k, const StateVector& x_estimate, const InputVector& applied_prev_v);
  void add_command(const std::string& id, std::uint64_t k, const InputVector& u_v);
  void add_applied(std::uint64_t k, const std::string& from, const InputVector& u_v);

  // Takes every period settled by now, in order, and calls on_period for each.
  void take_settled(const std::function<void(const LivePeriod&)>& on_period);

  // The run's index over the periods taken with the truth (none before the first).
  std::optional<double> performance_index() const;
  std::uint64_t first_k() const { return first_k_.value_or(0); }
  std::uint64_t periods_taken() const { return taken_; }
  const std::vector<std::string>& controllers() const { return controllers_; }
  const LiveControllerScore& controller(const std::string& id) const { return scores_.at(id); }

 private:
  struct Pending {
    LivePeriod period;
    std::optional<InputVector> applied_prev_v;  // from the state sample
    bool has_sensors = false;
  };
  Pending* pending(std::uint64_t k);  // null for a period already taken
  void take(Pending& p);

  std::vector<std::string> controllers_;
  double period_s_;
  SetpointSchedule schedule_;
  std::map<std::uint64_t, Pending> pending_;
  std::uint64_t next_k_ = 0;  // periods below it are taken
  std::optional<std::uint64_t> newest_k_, first_k_;
  std::uint64_t taken_ = 0;
  PerformanceIndex pi_;
  std::map<std::string, LiveControllerScore> scores_;
  std::map<std::string, std::unique_ptr<ShadowPredictor>> predictors_;
};

}  // namespace aero
