#include "aero/loop/common_cause.h"

#include <algorithm>
#include <stdexcept>

namespace aero::loop {
namespace {

// Every time of an answer there, in order: a hop that runs backwards says nothing.
bool complete(const HopTimes& t) {
  const std::int64_t at[] = {t.sensors_written, t.sensors_taken,   t.state_written,
                             t.state_taken,     t.command_written, t.command_taken};
  for (std::size_t i = 0; i < std::size(at); ++i) {
    if (at[i] <= 0 || (i > 0 && at[i] < at[i - 1])) return false;
  }
  return true;
}

}  // namespace

CommonCause::CommonCause(std::int64_t period_ns) : period_ns_(period_ns) {
  if (period_ns <= 0) throw std::invalid_argument("common cause: the period must be positive");
}

CommonCause::Record& CommonCause::slot(std::uint64_t k) {
  Record& r = records_[k % kPeriodsKept];
  if (r.k != k) {
    r = Record();
    r.k = k;
  }
  return r;
}

const CommonCause::Record* CommonCause::find(std::uint64_t k) const {
  const Record& r = records_[k % kPeriodsKept];
  return r.k == k ? &r : nullptr;
}

void CommonCause::opened(std::uint64_t k, std::int64_t due_ns, std::int64_t sensors_written_ns) {
  Record& r = slot(k);
  r.due_ns = due_ns;
  r.sensors_written_ns = sensors_written_ns;
}

void CommonCause::checked(std::uint64_t k, std::int64_t due_ns, std::int64_t checked_ns) {
  Record& r = slot(k);
  r.check_due_ns = due_ns;
  r.checked_ns = checked_ns;
}

void CommonCause::answered(std::uint64_t k, const HopTimes& t) {
  Record& r = slot(k);
  if (t.state_taken > 0 && (r.state_taken_ns == 0 || t.state_taken < r.state_taken_ns)) {
    r.state_taken_ns = t.state_taken;
  }
  if (r.answered) return;
  r.answered = true;
  r.first = t;
  r.first.sensors_written = r.sensors_written_ns;
}

std::int64_t CommonCause::plant_lateness_ns(const Record& r) const {
  std::int64_t late = 0;
  if (r.due_ns > 0 && r.sensors_written_ns > 0) late = r.sensors_written_ns - r.due_ns;
  if (r.check_due_ns > 0 && r.checked_ns > 0) late = std::max(late, r.checked_ns - r.check_due_ns);
  return late;
}

bool CommonCause::plant_late(std::uint64_t k) const {
  const Record* r = find(k);
  return r && r->check_due_ns > 0 && r->checked_ns - r->check_due_ns > period_ns_ / 2;
}

std::optional<CommonCause::StateSeen> CommonCause::first_state_seen(std::uint64_t from,
                                                                    std::uint64_t k) const {
  from = std::max(from, k >= kPeriodsKept ? k - kPeriodsKept + 1 : 0);
  for (std::uint64_t j = from; j <= k; ++j) {
    const Record* r = find(j);
    if (r && r->state_taken_ns > 0) return StateSeen{j, r->state_taken_ns};
  }
  return std::nullopt;
}

StallCause CommonCause::cause(std::uint64_t stalled, std::uint64_t through) const {
  const std::uint64_t from =
      std::max(stalled, through >= kPeriodsKept ? through - kPeriodsKept + 1 : 0);
  StallCause worst;
  const auto consider = [&](EventReason why, std::int64_t took_ns, std::uint64_t k,
                            const char* part) {
    if (took_ns > worst.late_ns) worst = {why, took_ns, k, part};
  };
  // The plant's own lateness up to the first answered period: after it the loop ran again, and
  // a later wake-up of the plant's explains nothing of the stall.
  const Record* first = nullptr;
  for (std::uint64_t j = from; j <= through && !first; ++j) {
    const Record* r = find(j);
    if (!r) continue;
    consider(EventReason::kPlantLate, plant_lateness_ns(*r), j, "the plant's own wake-up");
    if (r->answered && complete(r->first)) first = r;
  }
  if (first) {
    const HopTimes& t = first->first;
    // Sensors that waited a period or more, or behind periods nobody answered, waited behind
    // others: the estimator was not running, and when it ran the controllers took only the
    // newest of its backlog.
    const std::int64_t sensors_wait = t.sensors_taken - t.sensors_written;
    const bool behind = sensors_wait >= period_ns_ || first->k > stalled;
    consider(behind ? EventReason::kEstimatorStalled : EventReason::kSensorsLate, sensors_wait,
             first->k, "the sensors' wait for the estimator");
    consider(EventReason::kEstimatorStalled, t.state_written - t.sensors_taken, first->k,
             "the estimator's update");
    consider(EventReason::kStateLate, t.state_taken - t.state_written, first->k,
             "the state's wait for the controllers");
    consider(EventReason::kControllersLate, t.command_written - t.state_taken, first->k,
             "the first controller's turn");
    consider(EventReason::kPlantLate, t.command_taken - t.command_written, first->k,
             "the commands' wait for the plant");
  }
  if (worst.late_ns <= period_ns_ / 2) return StallCause{EventReason::kNone, 0, stalled, ""};
  return worst;
}

}  // namespace aero::loop
