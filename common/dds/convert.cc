#include "aero/dds/convert.h"

namespace aero::dds {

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

msg::State to_msg(const Estimate& e) {
  msg::State m;
  m.k(e.k);
  m.t_ns(e.t_ns);
  m.pitch_rad(e.x[kPitch]);
  m.yaw_rad(e.x[kYaw]);
  m.pitch_rate_rad_s(e.x[kPitchRate]);
  m.yaw_rate_rad_s(e.x[kYawRate]);
  m.quality(e.quality);
  m.estimator_mode(static_cast<std::uint8_t>(e.mode));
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

InputVector voltages(const msg::Command& m) { return {m.v0_v(), m.v1_v()}; }
InputVector voltages(const msg::Applied& m) { return {m.v0_v(), m.v1_v()}; }

}  // namespace aero::dds
