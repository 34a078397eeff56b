#pragma once
// Scores a run from its samples, whatever order they arrived in: what every stream lost over
// the whole run (periods 0..steps-1, first and last included), the performance index of the
// run (Eq. 159, from the true angles of a simulated plant), and per controller how long it
// was in charge and how far its commands were from what was applied (shadow scoring).
// Everything is computed in period order at the end, so the numbers are those of the
// in-process loop to the last bit.
//
// Each add_* returns false for a sample that is not new (a resend, or a history replayed to a
// reader that matched again) or whose period is outside the run: the caller logs only the new.
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "aero/scenario/setpoint_schedule.h"

namespace aero {

struct ControllerScore {
  std::uint64_t commands = 0;
  std::uint64_t periods_in_charge = 0;
  std::uint64_t compared = 0;            // periods with both its command and the applied input
  std::optional<double> cmd_rms_diff_v;  // over periods it was not in charge; none compared: none
  double cmd_max_diff_v = 0.0;
};

// What one stream (a topic from one writer) lost. A period can be missing because the writer
// never wrote it (a controller that did not answer it) or because its sample was lost on the
// way; the writer's sequence numbers tell the two apart.
struct StreamLoss {
  std::string topic, writer;
  std::uint64_t expected = 0, received = 0;
  std::uint64_t lost_in_transit = 0;  // samples written and never received (sequence gaps)
  std::vector<std::pair<std::uint64_t, std::uint64_t>> gaps;  // [first, last], the first few
  std::uint64_t missing() const { return expected - received; }
  // Periods the writer never wrote: at least this many (exactly, when nothing was lost).
  std::uint64_t not_sent() const {
    return missing() > lost_in_transit ? missing() - lost_in_transit : 0;
  }
};

struct RunScore {
  std::optional<double> performance_index;  // absent without the truth of every period
  std::uint64_t steps_expected = 0;
  std::vector<StreamLoss> streams;  // every expected stream, in a fixed order
  std::uint64_t safe_periods = 0;   // periods where no controller was in charge
  std::uint64_t outside_run = 0;    // samples for a period past the run (dropped)
  std::uint64_t repeats = 0;        // samples seen again (not counted twice)
  std::map<std::string, std::uint64_t> unknown_writers;  // commands from ids not in the run
  std::optional<double> max_abs_pitch_rad;
  std::map<std::string, ControllerScore> controllers;
  std::uint64_t lost() const;
};

class RunScorer {
 public:
  static constexpr std::size_t kGapsReported = 8;

  RunScorer(std::uint64_t steps, std::vector<std::string> controllers);

  bool add_sensors(std::uint64_t k);
  void add_truth(std::uint64_t k, std::int64_t t_ns, double pitch_rad, double yaw_rad);
  bool add_state(std::uint64_t k);
  bool add_applied(std::uint64_t k, const std::string& from, const InputVector& u_v);
  // `writer_guid`: the DDS writer it came from, as sent() names it, for retract_commands.
  bool add_command(const std::string& id, std::uint64_t k, const InputVector& u_v,
                   const std::string& writer_guid = {});
  // The commands of `id` taken from `writer_guid` were not the id's: the plant ignores that
  // writer as the id's second, and the recorder had heard it first (loop/command_writers.h).
  // They are forgotten, as if never received, with that writer's sequence numbers; the id's
  // own writer's, held meanwhile, come after. Returns how many were forgotten.
  std::uint64_t retract_commands(const std::string& id, const std::string& writer_guid);
  // Every sample taken, repeats included: the writer (by its DDS GUID) numbers its samples
  // 1, 2, ...; a number never seen was written and lost. `topic` and `writer` name the stream
  // as the add_* calls do ("aero/command", controller id); unknown streams are ignored.
  void sent(const std::string& topic, const std::string& writer, const std::string& writer_guid,
            std::uint64_t sequence);
  // The plant stopped waiting for controller `id` at period k (it went silent): its commands
  // no longer hold back recorded_through() until it answers a later period.
  void mark_silent(const std::string& id, std::uint64_t k);

  // Every stream has every period, but those of controllers that went silent (and are not
  // back): with `including_silent`, those too.
  bool complete(bool including_silent) const;

  // The newest period through which every stream still expected has arrived (reliable
  // streams arrive in order per writer): the recorder's progress for the plant's window.
  std::optional<std::uint64_t> recorded_through() const;

  RunScore score(const SetpointSchedule& schedule, double period_s) const;
  // One past the newest period whose applied input came: how far the plant got.
  std::uint64_t periods_applied() const {
    return applied_stream_.newest ? *applied_stream_.newest + 1 : 0;
  }

 private:
  struct Sequence {
    std::vector<bool> seen;
    std::uint64_t newest = 0, distinct = 0;
  };
  struct Stream {
    std::vector<bool> seen;
    std::uint64_t received = 0;
    std::optional<std::uint64_t> newest;
    std::map<std::string, Sequence> writers;  // by DDS GUID: a restarted writer numbers anew
    // A command stream's periods taken from each writer, by DDS GUID (retract_commands).
    std::map<std::string, std::vector<std::uint64_t>> taken_from;
  };
  struct Truth {
    std::int64_t t_ns;
    double pitch_rad, yaw_rad;
  };
  struct Applied {
    std::string from;
    InputVector u_v;
  };
  bool add(Stream& s, std::uint64_t k);
  Stream* stream(const std::string& topic, const std::string& writer);
  bool silent(const std::string& id) const;
  StreamLoss loss(const std::string& topic, const std::string& writer, const Stream& s) const;

  std::uint64_t steps_;
  std::vector<std::string> controllers_;
  Stream sensors_, state_, applied_stream_;
  std::map<std::string, Stream> command_streams_;
  std::map<std::string, std::uint64_t> silent_since_;
  std::map<std::uint64_t, Truth> truth_;
  std::map<std::uint64_t, Applied> applied_;
  std::map<std::string, std::map<std::uint64_t, InputVector>> commands_;
  std::map<std::string, std::uint64_t> unknown_writers_;
  std::uint64_t outside_run_ = 0, repeats_ = 0;
};

}  // namespace aero
