#pragma once
// A controller that re-tunes itself: it identifies the plant's input matrix B
// online (input_matrix_identifier.h), re-designs its LQR or MPC on the identified model in
// the background, runs the new design as a shadow, and hands it the motors only when its
// predicted performance index beats the design in charge.
//
// Two slots, each a complete controller of the chosen algorithm; one is in charge, the other
// its shadow. Both compute every period with the input really applied, so either can take
// over without a bump (each tracks the applied input, controller.h). One re-tuning:
//
//   watching    B̂ has converged (every element's σ ≤ converged_relative_std × max|B̂|) and
//               differs from the in-charge design's B by more than redesign_change (relative,
//               Frobenius): a design of the idle slot's algorithm on (A, B̂) starts in the
//               background
//   designing   the design arrives at k + design_latency_periods; it goes into the idle slot
//               (a design that throws is never installed: an event, then watching again)
//   warming     it runs as the shadow for warm_periods (its observer and integrators settle)
//   evaluating  both slots are copied, and each copy is run in closed loop on the identified
//               model (A, B̂) from the measured state through the probe: from the command in
//               force, a pitch step of probe_pitch, then a yaw step of probe_yaw, then back,
//               each held probe_hold_s; the result arrives design_latency_periods later
//   validate    from the period the design started, the closed loop is recorded (the state
//               the slots saw, the command signal) and a copy of the design in charge is
//               kept; at evaluation that copy is run from the recorded start on the
//               identified model and on its own design model, through the recorded command
//               signal, against what the rig really did. The identified model must predict
//               the recorded closed loop with NRMSE ≤ max_closed_loop_nrmse, and better than
//               the design's own model: the probe's prediction rests on it. (On the nonlinear
//               model the thrust is quadratic in V: no one B describes it, and a design on
//               the B of the moment did worse, up to ×2.4 for the MPC.)
//   promote     when the model is valid and the candidate's predicted PI ≤
//               (1 − promotion_margin) × the in-charge design's, and its run stayed bounded:
//               the slots swap roles from the next period. Otherwise the candidate stays the
//               shadow and the next try waits retry_periods.
//
// Why a probe, not the command signal: the signal still to come would be preview, and the one
// just past may not have moved every axis (Test 2's first 30 s move only the pitch, and the
// damage is in the yaw); the probe states what the rig is to be good at, on both axes.
// Determinism: in lockstep every background result is used at its due period, waited for if
// late (wait_for_background), so a run is the same at any speed. In real time a result is
// used at the first period it is ready.
// Never on the control path: designs and evaluations run on their own thread; the step
// itself does not allocate, except at the few periods where a copy is taken or a design is
// installed.
#include <array>
#include <cmath>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aero/control/controller.h"
#include "aero/tuning/input_matrix_identifier.h"

namespace aero {

// A design of the controller's algorithm on the model (A of the config, this B). Runs on the
// background thread; throws std::invalid_argument when the design is impossible.
using Designer = std::function<std::unique_ptr<Controller>(const InputMatrix& b)>;

struct SelfTuningConfig {
  std::string variant = "lqr";  // the algorithm of both slots: lqr or mpc
  InputMatrixIdentifierConfig identifier;
  double redesign_change = 0.10;         // relative change of B̂ that asks for a design
  double converged_relative_std = 0.05;  // σ of every element ≤ this × max|B̂_v|
  long min_updates = 20;                 // identification blocks before the first design
  std::uint64_t design_latency_periods = 50;
  std::uint64_t warm_periods = 500;
  double probe_pitch_rad = 0.349066;  // 20°
  double probe_yaw_rad = 0.785398;    // 45°
  double probe_hold_s = 5.0;
  double promotion_margin = 0.01;
  std::uint64_t retry_periods = 1000;
  std::uint64_t pause_periods = 2500;  // without an update: said to be paused
  double max_closed_loop_nrmse = 0.2;  // the identified model's, over the recorded loop
  bool wait_for_background = true;     // lockstep: yes; real time: no
  double voltage_limit_v = 24.0;
};

struct TunerEvent {
  enum class Kind {
    kDesignStarted,  // B̂ converged and changed: a design on it started
    kDesignFailed,   // the design threw: never installed
    kInstalled,      // the candidate runs as the shadow
    kPromoted,       // the candidate takes charge from the next period
    kRejected,       // its predicted PI did not beat the one in charge (or it diverged)
    kFrozen,         // the identification stopped: diverged or non-finite data
    kPaused,         // no excitation for pause_periods: B̂ holds, nothing is learnt
    kResumed,        // excitation is back: the identification learns again
  };
  std::uint64_t k = 0;
  Kind kind = Kind::kDesignStarted;
  std::string text;
  double pi_candidate = 0.0, pi_in_charge = 0.0;  // kPromoted, kRejected
};
const char* to_string(TunerEvent::Kind kind);

class SelfTuningController final : public Controller {
 public:
  // `b_design`: the B the first design was made on (the config's design model). Throws
  // std::invalid_argument when the config or the first design is bad.
  SelfTuningController(SelfTuningConfig config, Designer designer, const InputMatrix& b_design);
  ~SelfTuningController() override;

  ControlOutput step(const ControlInput& in) override;
  void reset() override;
  std::string algorithm() const override { return "self_tuning_" + config_.variant; }

  // For a host that publishes both slots (the DDS controller process): what each slot
  // computed in the last step, which one the plant has in charge, and whether the slot in
  // charge asked, in that step, to hand the motors to the other from the next period.
  static constexpr int kSlots = 2;
  const ControlOutput& slot_output(int slot) const { return outputs_[slot]; }
  int in_charge() const { return in_charge_; }
  // The hand-over asked in the last step is the swap the next step makes: one state, not two.
  std::optional<int> hand_over() const { return swap_next_; }
  // The slots swap roles at the step after a promotion, as the plant does when it applies
  // the hand-over. A host that hears the plant's own word (its status) says it here when it
  // changes: a hand-over refused, an operator's select. -1: neither slot is in charge (then
  // designs still run as the shadow, and none is promoted).
  void plant_has_in_charge(int slot) { in_charge_ = slot; }
  void set_wait_for_background(bool wait) { config_.wait_for_background = wait; }

  std::vector<TunerEvent> take_events();
  const std::vector<TunerEvent>& events() const { return events_; }
  const InputMatrixIdentifier& identifier() const { return identifier_; }
  InputMatrix b_in_charge() const { return in_charge_ < 0 ? b_[0] : b_[in_charge_]; }

 private:
  enum class Phase { kWatching, kDesigning, kWarming, kEvaluating };
  struct Evaluation {
    double pi_in_charge = 0.0, pi_candidate = 0.0;
    bool candidate_bounded = false;
    double nrmse_identified = INFINITY, nrmse_design = INFINITY;  // of the recorded loop
  };
  // The closed loop since a design started: what validates the identified model.
  static constexpr std::size_t kRecordPeriods = 4096;
  struct Recording {
    std::shared_ptr<Controller> in_charge;  // a copy taken at k0, before it computed k0
    std::uint64_t k0 = 0;
    StateVector x0 = StateVector::Zero();
    InputVector applied0 = InputVector::Zero();
    std::array<Eigen::Vector2d, kRecordPeriods> angles_rad{};  // (θp, θy) seen at k0 + i
    std::array<Reference, kRecordPeriods> reference{};
    std::size_t periods = 0;
    bool active = false, due = false;
  };

  int idle() const { return in_charge_ == 1 ? 0 : 1; }
  template <class T>
  bool due(std::future<T>& f, std::uint64_t k) const;
  void watch(std::uint64_t k);
  void watch_identification(std::uint64_t k);
  void record(const ControlInput& in);
  void start_evaluation(const ControlInput& in);
  void finish_design(std::uint64_t k);
  void finish_evaluation(std::uint64_t k);
  void say(std::uint64_t k, TunerEvent::Kind kind, std::string text, double pi_c = 0,
           double pi_i = 0);

  SelfTuningConfig config_;
  Designer designer_;
  InputMatrix b_initial_;
  InputMatrixIdentifier identifier_;
  std::array<std::unique_ptr<Controller>, kSlots> slots_;
  std::array<InputMatrix, kSlots> b_;  // the B each slot was designed on
  std::array<ControlOutput, kSlots> outputs_{};
  int in_charge_ = 0;
  std::optional<int> swap_next_;  // the slot taking charge at the next step

  Phase phase_ = Phase::kWatching;
  std::uint64_t due_k_ = 0, retry_after_k_ = 0;
  InputMatrix b_candidate_ = InputMatrix::Zero();
  std::future<std::unique_ptr<Controller>> design_;
  std::future<Evaluation> evaluation_;
  bool frozen_said_ = false, paused_ = false;
  std::unique_ptr<Recording> recording_ = std::make_unique<Recording>();
  long updates_seen_ = 0;
  std::uint64_t last_update_k_ = 0;
  std::vector<TunerEvent> events_;
};

}  // namespace aero
