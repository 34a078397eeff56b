#include "aero/tuning/self_tuning_controller.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "aero/model/plant_simulator.h"

namespace aero {
namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("self_tuning: " + field + " " + what);
}

struct ReplayStep {
  std::int64_t offset_ns;  // from the start of the probe
  Reference reference;
};

struct Run {
  double pi = 0.0;
  bool bounded = true;
};

// A copy of a slot in charge of a simulated plant, period by period: the ideal state in, the
// plant's ±limit gate on the way out. What the probe and the replay of the recorded loop run.
class ModelLoop {
 public:
  ModelLoop(Controller& c, const PlantSimulator& sim, const StateVector& x,
            const InputVector& applied, std::uint64_t k0, double period_s, double limit_v)
      : c_(c),
        sim_(sim),
        x_(sim.at_rest(x)),
        applied_(applied),
        k_(k0),
        period_s_(period_s),
        limit_v_(limit_v) {}

  StateVector x() const { return x_.body(); }
  // One period under the command signal r.
  void step(const Reference& r) {
    ControlInput in;
    in.k = k_++;
    in.period_s = period_s_;
    in.x = x_.body();
    in.reference = r;
    in.applied = applied_;
    applied_ = c_.step(in).u.cwiseMax(-limit_v_).cwiseMin(limit_v_);
    sim_.advance(x_, applied_);
  }

 private:
  Controller& c_;
  const PlantSimulator& sim_;
  PlantState x_;
  InputVector applied_;
  std::uint64_t k_;
  double period_s_, limit_v_;
};

// One copy in charge of the identified model through the probe: its performance index
// (Eq. 159), infinite when it runs away.
Run run_on_model(Controller& c, const PlantSimulator& sim, const std::vector<ReplayStep>& probe,
                 const StateVector& x0, const InputVector& applied, std::uint64_t k0,
                 double period_s, std::uint64_t periods, double limit_v) {
  constexpr double kPitchBound_rad = 1.2;  // past the AERO's travel: the loop ran away
  ModelLoop loop(c, sim, x0, applied, k0, period_s, limit_v);
  Run run;
  std::size_t next = 0;
  Reference r = probe.empty() ? Reference{} : probe.front().reference;
  for (std::uint64_t j = 0; j < periods; ++j) {
    const auto t_ns = static_cast<std::int64_t>(std::llround(j * period_s * 1e9));
    while (next < probe.size() && probe[next].offset_ns <= t_ns) r = probe[next++].reference;
    loop.step(r);
    const StateVector x = loop.x();
    const double ep = r.pitch_rad - x[kPitch], ey = r.yaw_rad - x[kYaw];
    run.pi += (ep * ep + ey * ey) * period_s;
    if (!x.allFinite() || std::abs(x[kPitch]) > kPitchBound_rad) return {INFINITY, false};
  }
  return run;
}

// The recorded closed loop again, from its start, with a copy of the design that was in charge
// on `sim`: NRMSE of the angles against the recorded ones, ‖y − ŷ‖ / ‖y − ȳ‖ over both axes.
double replay_nrmse(const Controller& in_charge, const PlantSimulator& sim, const StateVector& x0,
                    const InputVector& applied, std::uint64_t k0, double period_s,
                    const std::vector<Eigen::Vector2d>& angles,
                    const std::vector<Reference>& reference, double limit_v) {
  if (angles.size() < 2) return INFINITY;
  const std::unique_ptr<Controller> c = in_charge.clone();
  ModelLoop loop(*c, sim, x0, applied, k0, period_s, limit_v);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& y : angles) mean += y / static_cast<double>(angles.size());
  double error = 0.0, spread = 0.0;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    error += (angles[i] - Eigen::Vector2d(loop.x()[kPitch], loop.x()[kYaw])).squaredNorm();
    spread += (angles[i] - mean).squaredNorm();
    loop.step(reference[i]);
    if (!loop.x().allFinite()) return INFINITY;
  }
  return spread > 0.0 ? std::sqrt(error / spread) : INFINITY;
}

double relative_change(const InputMatrix& b, const InputMatrix& from) {
  return (b - from).norm() / from.norm();
}

}  // namespace

const char* to_string(TunerEvent::Kind kind) {
  switch (kind) {
    case TunerEvent::Kind::kDesignStarted:
      return "design_started";
    case TunerEvent::Kind::kDesignFailed:
      return "design_failed";
    case TunerEvent::Kind::kInstalled:
      return "installed";
    case TunerEvent::Kind::kPromoted:
      return "promoted";
    case TunerEvent::Kind::kRejected:
      return "rejected";
    case TunerEvent::Kind::kFrozen:
      return "frozen";
    case TunerEvent::Kind::kPaused:
      return "paused";
    case TunerEvent::Kind::kResumed:
      return "resumed";
  }
  return "?";
}

SelfTuningController::SelfTuningController(SelfTuningConfig config, Designer designer,
                                           const InputMatrix& b_design)
    : config_(std::move(config)),
      designer_(std::move(designer)),
      b_initial_(b_design),
      identifier_(config_.identifier) {
  require(static_cast<bool>(designer_), "designer", "is missing");
  require(config_.redesign_change > 0.0, "redesign_change", "must be > 0");
  require(config_.converged_relative_std > 0.0, "converged_relative_std", "must be > 0");
  require(config_.min_updates >= 1, "min_updates", "must be >= 1");
  require(config_.design_latency_periods >= 1, "design_latency_periods", "must be >= 1");
  require(config_.probe_hold_s > 0.0, "probe_hold_s", "must be > 0");
  require(config_.max_closed_loop_nrmse > 0.0, "max_closed_loop_nrmse", "must be > 0");
  require(std::isfinite(config_.probe_pitch_rad) && std::isfinite(config_.probe_yaw_rad) &&
              (config_.probe_pitch_rad != 0.0 || config_.probe_yaw_rad != 0.0),
          "probe_pitch_deg", "and probe_yaw_deg must be finite, not both 0");
  require(config_.promotion_margin >= 0.0 && config_.promotion_margin < 1.0, "promotion_margin",
          "must be in [0, 1)");
  require(config_.voltage_limit_v > 0.0, "voltage_limit_v", "must be > 0");
  reset();
}

SelfTuningController::~SelfTuningController() = default;

void SelfTuningController::reset() {
  for (int s = 0; s < kSlots; ++s) {
    slots_[s] = designer_(b_initial_);
    require(slots_[s] && slots_[s]->clone() != nullptr, "variant",
            "must be an algorithm that can be copied (lqr, mpc)");
    b_[s] = b_initial_;
  }
  identifier_ = InputMatrixIdentifier(config_.identifier);
  in_charge_ = 0;
  swap_next_.reset();
  *recording_ = Recording{};  // a recording of the run before the reset is of no use
  phase_ = Phase::kWatching;
  due_k_ = retry_after_k_ = 0;
  if (design_.valid()) design_.wait();
  if (evaluation_.valid()) evaluation_.wait();
  design_ = {};
  evaluation_ = {};
  frozen_said_ = paused_ = false;
  updates_seen_ = 0;
  last_update_k_ = 0;
  events_.clear();
}

void SelfTuningController::say(std::uint64_t k, TunerEvent::Kind kind, std::string text,
                               double pi_c, double pi_i) {
  events_.push_back({k, kind, std::move(text), pi_c, pi_i});
}

std::vector<TunerEvent> SelfTuningController::take_events() {
  std::vector<TunerEvent> out;
  out.swap(events_);
  return out;
}

template <class T>
bool SelfTuningController::due(std::future<T>& f, std::uint64_t k) const {
  if (k < due_k_) return false;
  if (config_.wait_for_background) {
    f.wait();
    return true;
  }
  return f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

ControlOutput SelfTuningController::step(const ControlInput& in) {
  if (in.period_s > 0.0 && in.period_s != config_.identifier.period_s) {
    // The loop's period, not the design's, is what the regression needs (once, at the start).
    config_.identifier.period_s = in.period_s;
    identifier_ = InputMatrixIdentifier(config_.identifier);
  }
  if (swap_next_) {
    in_charge_ = *swap_next_;
    swap_next_.reset();
  }
  // The copies for an evaluation are taken before this period is computed: each then starts
  // from the state x(k) the slots are about to act on.
  record(in);
  if (phase_ == Phase::kWarming && in.k >= due_k_) start_evaluation(in);
  for (int s = 0; s < kSlots; ++s) outputs_[s] = slots_[s]->step(in);

  identifier_.observe(in.k, in.x, in.applied);
  watch_identification(in.k);
  switch (phase_) {
    case Phase::kWatching:
      watch(in.k);
      break;
    case Phase::kDesigning:
      if (due(design_, in.k)) finish_design(in.k);
      break;
    case Phase::kEvaluating:
      if (due(evaluation_, in.k)) finish_evaluation(in.k);
      break;
    case Phase::kWarming:
      break;
  }
  return outputs_[in_charge_ < 0 ? 0 : in_charge_];
}

void SelfTuningController::watch_identification(std::uint64_t k) {
  const InputMatrixIdentifier::Rls& rls = identifier_.rls();
  if (rls.frozen()) {
    if (!frozen_said_) {
      say(k, TunerEvent::Kind::kFrozen,
          rls.why() == InputMatrixIdentifier::Rls::Why::kDiverged
              ? "identification diverged (B held at its bound): frozen, no more designs"
              : "identification met a non-finite value: frozen, no more designs");
      frozen_said_ = true;
    }
    return;
  }
  if (rls.updates() != updates_seen_) {
    updates_seen_ = rls.updates();
    last_update_k_ = k;
    if (paused_) say(k, TunerEvent::Kind::kResumed, "excited again: identification resumed");
    paused_ = false;
  } else if (!paused_ && k >= last_update_k_ + config_.pause_periods) {
    char text[160];
    std::snprintf(text, sizeof text,
                  "no excitation for %llu periods (mean |u| below the threshold): B holds, "
                  "identification paused",
                  static_cast<unsigned long long>(config_.pause_periods));
    say(k, TunerEvent::Kind::kPaused, text);
    paused_ = true;
  }
}

// From the period a design starts to its evaluation: the loop as the slots saw it. A gap in
// the periods (real time) ends the recording: a replay needs every period.
void SelfTuningController::record(const ControlInput& in) {
  Recording& r = *recording_;
  if (r.due) {
    r.in_charge = slots_[in_charge_ < 0 ? 0 : in_charge_]->clone();
    r.k0 = in.k;
    r.x0 = in.x;
    r.applied0 = in.applied;
    r.periods = 0;
    r.active = true;
    r.due = false;
  }
  if (!r.active) return;
  if (in.k != r.k0 + r.periods || r.periods == kRecordPeriods) {
    r.active = false;
    return;
  }
  r.angles_rad[r.periods] = Eigen::Vector2d(in.x[kPitch], in.x[kYaw]);
  r.reference[r.periods] = in.reference;
  ++r.periods;
}

void SelfTuningController::watch(std::uint64_t k) {
  if (identifier_.rls().frozen()) return;
  if (k < retry_after_k_ || identifier_.rls().updates() < config_.min_updates) return;
  const InputMatrix b = identifier_.b();
  const double scale = b.bottomRows<2>().cwiseAbs().maxCoeff();
  if (identifier_.b_std().maxCoeff() > config_.converged_relative_std * scale) return;
  const double change = relative_change(b, b_in_charge());
  if (change <= config_.redesign_change) return;
  b_candidate_ = b;
  char text[200];
  std::snprintf(text, sizeof text,
                "B identified (pitch row %.4f %.4f, yaw row %.4f %.4f rad/s² per V; the model "
                "explains %.1f %% of the rates' change), %.0f %% from the design in charge: "
                "designing on it",
                b(kPitchRate, kV0), b(kPitchRate, kV1), b(kYawRate, kV0), b(kYawRate, kV1),
                100.0 * identifier_.explained(), 100.0 * change);
  say(k, TunerEvent::Kind::kDesignStarted, text);
  design_ = std::async(std::launch::async, [designer = designer_, b] { return designer(b); });
  recording_->due = true;
  phase_ = Phase::kDesigning;
  due_k_ = k + config_.design_latency_periods;
}

void SelfTuningController::finish_design(std::uint64_t k) {
  std::unique_ptr<Controller> candidate;
  try {
    candidate = design_.get();
  } catch (const std::exception& e) {
    say(k, TunerEvent::Kind::kDesignFailed, std::string("the design failed: ") + e.what());
  }
  if (!candidate || !candidate->clone()) {
    if (candidate) say(k, TunerEvent::Kind::kDesignFailed, "the design cannot be copied");
    phase_ = Phase::kWatching;
    retry_after_k_ = k + config_.retry_periods;
    return;
  }
  const int s = idle();
  slots_[s] = std::move(candidate);
  b_[s] = b_candidate_;
  say(k, TunerEvent::Kind::kInstalled,
      "the new design runs as the shadow in slot " + std::to_string(s));
  phase_ = Phase::kWarming;
  due_k_ = k + config_.warm_periods;
}

void SelfTuningController::start_evaluation(const ControlInput& in) {
  const int incumbent = in_charge_ < 0 ? 0 : in_charge_;
  std::shared_ptr<Controller> a = slots_[incumbent]->clone(), c = slots_[idle()]->clone();
  const double period_s = in.period_s;
  // The probe, from the command in force: a pitch step, then a yaw step, then back.
  const auto hold_ns = static_cast<std::int64_t>(std::llround(config_.probe_hold_s * 1e9));
  const Reference r = in.reference;
  const std::vector<ReplayStep> replay{{0, {r.pitch_rad + config_.probe_pitch_rad, r.yaw_rad}},
                                       {hold_ns, {r.pitch_rad, r.yaw_rad + config_.probe_yaw_rad}},
                                       {2 * hold_ns, r}};
  const auto model = PlantModel::linear(config_.identifier.a, identifier_.b());
  const auto periods =
      static_cast<std::uint64_t>(std::llround(3.0 * config_.probe_hold_s / period_s));
  const double limit = config_.voltage_limit_v;
  Recording& rec = *recording_;
  rec.active = false;
  const std::shared_ptr<const Controller> recorded = rec.in_charge;
  const std::vector<Eigen::Vector2d> angles(rec.angles_rad.begin(),
                                            rec.angles_rad.begin() + rec.periods);
  const std::vector<Reference> reference(rec.reference.begin(),
                                         rec.reference.begin() + rec.periods);
  const auto design_model = PlantModel::linear(config_.identifier.a, b_in_charge());
  evaluation_ = std::async(std::launch::async, [=, x0 = rec.x0, applied0 = rec.applied0,
                                                k0 = rec.k0] {
    const PlantSimulator sim(model, period_s, 2);
    Evaluation e;
    if (recorded) {
      e.nrmse_identified =
          replay_nrmse(*recorded, sim, x0, applied0, k0, period_s, angles, reference, limit);
      e.nrmse_design = replay_nrmse(*recorded, PlantSimulator(design_model, period_s, 2), x0, applied0, k0,
                                    period_s, angles, reference, limit);
    }
    const Run ra = run_on_model(*a, sim, replay, in.x, in.applied, in.k, period_s, periods, limit);
    const Run rc = run_on_model(*c, sim, replay, in.x, in.applied, in.k, period_s, periods, limit);
    e.pi_in_charge = ra.pi;
    e.pi_candidate = rc.pi;
    e.candidate_bounded = rc.bounded;
    return e;
  });
  phase_ = Phase::kEvaluating;
  due_k_ = in.k + config_.design_latency_periods;
}

void SelfTuningController::finish_evaluation(std::uint64_t k) {
  const Evaluation e = evaluation_.get();
  phase_ = Phase::kWatching;
  retry_after_k_ = k + config_.retry_periods;
  char text[320];
  const bool better = e.pi_candidate <= (1.0 - config_.promotion_margin) * e.pi_in_charge;
  if (!(e.nrmse_identified <= config_.max_closed_loop_nrmse)) {
    std::snprintf(text, sizeof text,
                  "not promoted: the identified model predicts the closed loop since the design "
                  "with NRMSE %.3f (must be <= %.2f): it does not describe the rig well enough "
                  "to trust its probe",
                  e.nrmse_identified, config_.max_closed_loop_nrmse);
  } else if (e.nrmse_identified >= e.nrmse_design) {
    std::snprintf(text, sizeof text,
                  "not promoted: the identified model predicts the closed loop since the design "
                  "no better than the design's own (NRMSE %.3f against %.3f)",
                  e.nrmse_identified, e.nrmse_design);
  } else if (!e.candidate_bounded) {
    std::snprintf(text, sizeof text,
                  "not promoted: on the identified model the new design ran away in the probe");
  } else if (in_charge_ < 0) {
    std::snprintf(text, sizeof text,
                  "not promoted: predicted PI %.4f against %.4f, but neither slot is in charge",
                  e.pi_candidate, e.pi_in_charge);
  } else if (!better) {
    std::snprintf(text, sizeof text,
                  "not promoted: predicted PI %.4f against %.4f of the design in charge (must "
                  "be %.0f %% lower) in the probe",
                  e.pi_candidate, e.pi_in_charge, 100.0 * config_.promotion_margin);
  } else {
    std::snprintf(text, sizeof text,
                  "promoted: predicted PI %.4f against %.4f of the design in charge in the "
                  "probe; the identified model predicts the loop since the design with NRMSE "
                  "%.3f (the design's own %.3f); slot %d takes charge from the next period",
                  e.pi_candidate, e.pi_in_charge, e.nrmse_identified, e.nrmse_design, idle());
    swap_next_ = idle();
    say(k, TunerEvent::Kind::kPromoted, text, e.pi_candidate, e.pi_in_charge);
    return;
  }
  say(k, TunerEvent::Kind::kRejected, text, e.pi_candidate, e.pi_in_charge);
}

}  // namespace aero
