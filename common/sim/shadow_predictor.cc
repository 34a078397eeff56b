#include "aero/sim/shadow_predictor.h"

#include <cmath>
#include <stdexcept>

#include "aero/loop/actuation_gate.h"
#include "aero/sim/closed_loop.h"

namespace aero {
namespace {

const ShadowPredictorConfig& checked(const ShadowPredictorConfig& c) {
  if (!(c.period_s > 0.0) || !std::isfinite(c.period_s)) {
    throw std::invalid_argument("shadow_predictor: period_s must be > 0");
  }
  if (!(c.voltage_limit_v > 0.0)) {
    throw std::invalid_argument("shadow_predictor: voltage_limit_v must be > 0");
  }
  if (c.substeps < 0) throw std::invalid_argument("shadow_predictor: substeps must be >= 0");
  return c;
}

std::shared_ptr<const PlantModel> checked_model(std::shared_ptr<const PlantModel> model) {
  if (!model) throw std::invalid_argument("shadow_predictor: model is missing");
  return model;
}

}  // namespace

ShadowPredictor::ShadowPredictor(std::unique_ptr<Controller> prototype,
                                 std::shared_ptr<const PlantModel> model, SetpointSchedule schedule,
                                 ShadowPredictorConfig config)
    : tracker_(std::move(prototype)),
      sim_(checked_model(std::move(model)), checked(config).period_s, config.substeps),
      schedule_(std::move(schedule)),
      config_(std::move(config)),
      period_ns_(static_cast<std::int64_t>(std::llround(config_.period_s * 1e9))) {
  if (!tracker_) throw std::invalid_argument("shadow_predictor: prototype is missing");
  if (!tracker_->clone()) {
    throw std::invalid_argument("shadow_predictor: controller '" + tracker_->algorithm() +
                                "' cannot clone() itself");
  }
}

void ShadowPredictor::start_fork(std::uint64_t k, std::int64_t t_ns, const StateVector& x_sync,
                                 const InputVector& applied_prev) {
  fork_.controller = tracker_->clone();
  fork_.estimator =
      config_.make_estimator ? config_.make_estimator() : std::make_unique<PassthroughEstimator>();
  fork_.sensors = IdealSensors();
  fork_.k = k;
  fork_.t_ns = t_ns;
  fork_.plant = motors_;  // the motors as the applied commands left them
  fork_.plant.set_body(x_sync);
  fork_.applied = applied_prev;
  fork_.pi = PerformanceIndex();
  fork_.segment = ShadowSegment{k, 0, 0.0};
  forked_ = true;
}

// The loop of run_closed_loop (sim/closed_loop.cc), with the clone in charge.
void ShadowPredictor::advance_fork_to(std::uint64_t k_end) {
  Fork& f = fork_;
  while (f.k < k_end) {
    const StateVector x = f.plant.body();
    const SensorReading reading = f.sensors.measure(f.k, f.t_ns, x, f.applied);
    const Estimate estimate = f.estimator->update(reading);
    const Reference ref = schedule_.at(f.t_ns);
    ControlInput in;
    in.k = f.k;
    in.period_s = config_.period_s;
    in.x = estimate.x;
    in.reference = ref;
    in.applied = f.applied;
    const InputVector command =
        estimate.valid ? f.controller->step(in).u : InputVector(InputVector::Zero());
    const GatedInput gated = gate_command(command, config_.voltage_limit_v);
    f.pi.add(ref, x[kPitch], x[kYaw], config_.period_s);
    sim_.advance(f.plant, gated.u);
    f.applied = gated.u;
    ++f.k;
    f.t_ns += period_ns_;
    ++f.segment.periods;
  }
  f.segment.performance_index = f.pi.value();
}

void ShadowPredictor::finish_fork() {
  if (!forked_) return;
  finished_.push_back(fork_.segment);
  finished_pi_ += fork_.segment.performance_index;
  forked_ = false;
}

InputVector ShadowPredictor::observe(std::uint64_t k, std::int64_t t_ns,
                                     const StateVector& x_estimate, const StateVector& x_sync,
                                     const InputVector& applied_prev) {
  if (started_ && k <= last_k_) return InputVector::Zero();  // duplicate or out of order
  // The motors' own state (a lag, a delay) follows what was applied; through a gap in k the
  // last known input stands for the periods not seen.
  if (sim_.has_motor_state() && started_) {
    for (std::uint64_t j = last_k_; j < k; ++j) sim_.advance_motors(motors_, applied_prev);
  }
  const Reference ref = schedule_.at(t_ns);
  const bool changed = !started_ || ref.pitch_rad != last_reference_.pitch_rad ||
                       ref.yaw_rad != last_reference_.yaw_rad;
  if (changed) {
    if (forked_) advance_fork_to(k);  // through any gap before the change
    finish_fork();
    start_fork(k, t_ns, x_sync, applied_prev);
  }
  advance_fork_to(k + 1);

  ControlInput in;
  in.k = k;
  in.period_s = config_.period_s;
  in.x = x_estimate;
  in.reference = ref;
  in.applied = applied_prev;
  const InputVector u = tracker_->step(in).u;

  started_ = true;
  last_k_ = k;
  last_reference_ = ref;
  ++observed_;
  return u;
}

double ShadowPredictor::predicted_pi() const {
  return finished_pi_ + (forked_ ? fork_.segment.performance_index : 0.0);
}

std::vector<ShadowSegment> ShadowPredictor::segments() const {
  std::vector<ShadowSegment> all = finished_;
  if (forked_) all.push_back(fork_.segment);
  return all;
}

}  // namespace aero
