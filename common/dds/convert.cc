#include "aero/dds/convert.h"

#include <stdexcept>

namespace aero::dds {
namespace {

// The core's kinds and the wire's are the same list: a kind added to one and not the other,
// or out of order, is a compile error here.
template <class Core, class Wire>
constexpr bool same_value(Core core, Wire wire) {
  return static_cast<int>(core) == static_cast<int>(wire);
}
static_assert(same_value(loop::EventKind::kHeartbeat, msg::EVENT_HEARTBEAT));
static_assert(same_value(loop::EventKind::kStarted, msg::EVENT_STARTED));
static_assert(same_value(loop::EventKind::kFinished, msg::EVENT_FINISHED));
static_assert(same_value(loop::EventKind::kStopped, msg::EVENT_STOPPED));
static_assert(same_value(loop::EventKind::kFailover, msg::EVENT_FAILOVER));
static_assert(same_value(loop::EventKind::kStoppedAnswering, msg::EVENT_STOPPED_ANSWERING));
static_assert(same_value(loop::EventKind::kSelectApplied, msg::EVENT_SELECT_APPLIED));
static_assert(same_value(loop::EventKind::kSelectDeferred, msg::EVENT_SELECT_DEFERRED));
static_assert(same_value(loop::EventKind::kSelectRefused, msg::EVENT_SELECT_REFUSED));
static_assert(same_value(loop::EventKind::kCommandRejected, msg::EVENT_COMMAND_REJECTED));
static_assert(same_value(loop::EventKind::kHold, msg::EVENT_HOLD));
static_assert(same_value(loop::EventKind::kAutoReturn, msg::EVENT_AUTO_RETURN));
static_assert(same_value(loop::EventKind::kSecondWriter, msg::EVENT_SECOND_WRITER));
static_assert(same_value(loop::EventReason::kNone, msg::REASON_NONE));
static_assert(same_value(loop::EventReason::kMissedPeriod, msg::REASON_MISSED_PERIOD));
static_assert(same_value(loop::EventReason::kMissedDeadline, msg::REASON_MISSED_DEADLINE));
static_assert(same_value(loop::EventReason::kNonFinite, msg::REASON_NON_FINITE));
static_assert(same_value(loop::EventReason::kOutOfRange, msg::REASON_OUT_OF_RANGE));
static_assert(same_value(loop::EventReason::kNotInStep, msg::REASON_NOT_IN_STEP));
static_assert(same_value(loop::EventReason::kUnknownController, msg::REASON_UNKNOWN_CONTROLLER));
static_assert(same_value(loop::EventReason::kEmptyOrder, msg::REASON_EMPTY_ORDER));
static_assert(same_value(loop::EventReason::kDuplicate, msg::REASON_DUPLICATE));
static_assert(same_value(loop::EventReason::kFuturePeriod, msg::REASON_FUTURE_PERIOD));
static_assert(same_value(loop::EventReason::kSignal, msg::REASON_SIGNAL));
static_assert(same_value(loop::EventReason::kPeersMissing, msg::REASON_PEERS_MISSING));
static_assert(same_value(loop::EventReason::kRecorderSilent, msg::REASON_RECORDER_SILENT));
static_assert(same_value(loop::EventReason::kNotItsId, msg::REASON_NOT_ITS_ID));
static_assert(same_value(loop::EventReason::kHandOver, msg::REASON_HAND_OVER));
static_assert(same_value(loop::EventReason::kPlantLate, msg::REASON_PLANT_LATE));
static_assert(same_value(loop::EventReason::kSensorsLate, msg::REASON_SENSORS_LATE));
static_assert(same_value(loop::EventReason::kEstimatorStalled, msg::REASON_ESTIMATOR_STALLED));
static_assert(same_value(loop::EventReason::kStateLate, msg::REASON_STATE_LATE));
static_assert(same_value(loop::EventReason::kControllersLate, msg::REASON_CONTROLLERS_LATE));
static_assert(same_value(loop::EventReason::kHoldLimit, msg::REASON_HOLD_LIMIT));
static_assert(same_value(ControlStatus::kOk, msg::CONTROL_OK));
static_assert(same_value(ControlStatus::kSaturated, msg::CONTROL_SATURATED));
static_assert(same_value(ControlStatus::kInvalidInput, msg::CONTROL_INVALID_INPUT));

msg::EstimatorMode to_wire(EstimatorMode mode) {
  switch (mode) {
    case EstimatorMode::kPassthrough:
      return msg::ESTIMATOR_PASSTHROUGH;
    case EstimatorMode::kKalman:
      return msg::ESTIMATOR_KALMAN;
    case EstimatorMode::kEncoderOnly:
      return msg::ESTIMATOR_ENCODER_ONLY;
    case EstimatorMode::kFiniteDifference:
      return msg::ESTIMATOR_FINITE_DIFFERENCE;
    case EstimatorMode::kInvalid:
      break;
  }
  throw std::invalid_argument("an invalid estimate is never published");
}

}  // namespace

msg::Sensors to_msg(const SensorReading& r, const std::optional<StateVector>& truth) {
  msg::Sensors m;
  m.k(r.k);
  m.t_ns(r.t_ns);
  m.pitch_rad(r.pitch_rad);
  m.yaw_rad(r.yaw_rad);
  m.has_gyro(r.has_gyro);
  m.gyro_x_rad_s(r.gyro_rad_s.x());
  m.gyro_y_rad_s(r.gyro_rad_s.y());
  m.gyro_z_rad_s(r.gyro_rad_s.z());
  m.applied_v0_v(r.applied[kV0]);
  m.applied_v1_v(r.applied[kV1]);
  m.has_truth(truth.has_value());
  if (truth) {
    m.true_pitch_rad((*truth)[kPitch]);
    m.true_yaw_rad((*truth)[kYaw]);
    m.true_pitch_rate_rad_s((*truth)[kPitchRate]);
    m.true_yaw_rate_rad_s((*truth)[kYawRate]);
  }
  return m;
}

SensorReading from_msg(const msg::Sensors& m) {
  SensorReading r;
  r.k = m.k();
  r.t_ns = m.t_ns();
  r.pitch_rad = m.pitch_rad();
  r.yaw_rad = m.yaw_rad();
  r.has_gyro = m.has_gyro();
  r.gyro_rad_s = {m.gyro_x_rad_s(), m.gyro_y_rad_s(), m.gyro_z_rad_s()};
  r.applied = {m.applied_v0_v(), m.applied_v1_v()};
  return r;
}

std::optional<StateVector> truth_of(const msg::Sensors& m) {
  if (!m.has_truth()) return std::nullopt;
  return StateVector(m.true_pitch_rad(), m.true_yaw_rad(), m.true_pitch_rate_rad_s(),
                     m.true_yaw_rate_rad_s());
}

msg::State to_msg(const Estimate& e, const InputVector& applied_v) {
  msg::State m;
  m.k(e.k);
  m.t_ns(e.t_ns);
  m.pitch_rad(e.x[kPitch]);
  m.yaw_rad(e.x[kYaw]);
  m.pitch_rate_rad_s(e.x[kPitchRate]);
  m.yaw_rate_rad_s(e.x[kYawRate]);
  m.quality(e.quality);
  m.estimator_mode(to_wire(e.mode));
  m.applied_v0_v(applied_v[kV0]);
  m.applied_v1_v(applied_v[kV1]);
  return m;
}

StateVector state_vector(const msg::State& m) {
  return StateVector(m.pitch_rad(), m.yaw_rad(), m.pitch_rate_rad_s(), m.yaw_rate_rad_s());
}

msg::Setpoint to_msg(const SetpointStep& step, std::uint32_t index, std::uint32_t count) {
  msg::Setpoint m;
  m.index(index);
  m.count(count);
  m.t_from_ns(step.t_from_ns);
  m.pitch_ref_rad(step.reference.pitch_rad);
  m.yaw_ref_rad(step.reference.yaw_rad);
  return m;
}

SetpointStep from_msg(const msg::Setpoint& m) {
  return {m.t_from_ns(), {m.pitch_ref_rad(), m.yaw_ref_rad()}};
}

loop::StepInput step_input(const msg::State& m) {
  return {{m.k(), m.t_ns(), state_vector(m)}, InputVector(m.applied_v0_v(), m.applied_v1_v())};
}

msg::ControlStatus to_wire(ControlStatus status) {
  return static_cast<msg::ControlStatus>(static_cast<int>(status));
}

msg::LoopEvent to_msg(const loop::LoopEvent& e) {
  msg::LoopEvent m;
  m.kind(static_cast<msg::EventKind>(static_cast<int>(e.kind)));
  m.reason(static_cast<msg::EventReason>(static_cast<int>(e.reason)));
  m.k(e.k);
  m.controller(e.controller.substr(0, 32));
  m.next(e.next.substr(0, 32));
  m.request_id(e.request_id);
  m.newest_k(e.newest_k);
  return m;
}

loop::LoopEvent from_msg(const msg::LoopEvent& m) {
  loop::LoopEvent e;
  // A kind or reason past the known ones (a newer or hostile writer) reads as a heartbeat.
  const auto kind = static_cast<int>(m.kind());
  const auto reason = static_cast<int>(m.reason());
  if (kind <= static_cast<int>(loop::EventKind::kSecondWriter)) {
    e.kind = static_cast<loop::EventKind>(kind);
  }
  if (reason <= static_cast<int>(loop::EventReason::kHoldLimit)) {
    e.reason = static_cast<loop::EventReason>(reason);
  }
  e.k = m.k();
  e.controller = m.controller().to_string();
  e.next = m.next().to_string();
  e.request_id = m.request_id();
  e.newest_k = m.newest_k();
  return e;
}

const char* to_string(msg::PlantMode mode) {
  switch (mode) {
    case msg::PLANT_STARTING:
      return "starting";
    case msg::PLANT_RUNNING:
      return "running";
    case msg::PLANT_SAFE:
      return "safe output";
    case msg::PLANT_FINISHED:
      return "finished";
    case msg::PLANT_FAILED:
      return "failed";
  }
  return "?";
}

InputVector voltages(const msg::Command& m) { return {m.v0_v(), m.v1_v()}; }

msg::Sensors for_digest(msg::Sensors m) {
  m.written_ns(0);
  return m;
}
msg::State for_digest(msg::State m) {
  m.sensors_taken_ns(0);
  m.written_ns(0);
  return m;
}
msg::Command for_digest(msg::Command m) {
  m.compute_ns(0);
  m.sensors_taken_ns(0);
  m.state_written_ns(0);
  m.state_taken_ns(0);
  m.written_ns(0);
  return m;
}
InputVector voltages(const msg::Applied& m) { return {m.v0_v(), m.v1_v()}; }

}  // namespace aero::dds
