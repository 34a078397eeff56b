#pragma once
// The plant's hardware interface (ros2_control's split): the plant node owns timing, the
// actuation gate and failover; a backend only reads the sensors and writes the motors.
//
// Lifecycle, with what each state means physically:
//   configured  the backend exists; motors unpowered, nothing read
//   armed       start() done: sensors zeroed and readable, motors enabled at 0 V
//   running     read()/write() each period
//   safe        safe() done: 0 V and motors disabled; safe() is idempotent and is called on
//               every exit path (normal end, signal, exception)
#include <optional>
#include <string>

#include "aero/estimation/sensor_reading.h"
#include "aero/loop/auto_return.h"

namespace aero::plant {

class PlantBackend {
 public:
  virtual ~PlantBackend() = default;
  virtual void start() = 0;
  // The sensors at the start of period k (t_ns = plant time); `applied` are the voltages of
  // the previous period.
  virtual SensorReading read(std::uint64_t k, std::int64_t t_ns) = 0;
  // Voltages for period k (already gated: finite, within the limit). A simulated backend
  // advances its model over the period here.
  virtual void write(const InputVector& u_v) = 0;
  // Real time: no fresh command came for period k, and the plant holds the last applied one
  // (loop/arbiter.h; never longer than the hold limit). A real rig counts held periods
  // against its own copy of the limit, so that a hold cannot outlast it whatever the plant
  // node does; a simulation applies it as any command.
  virtual void hold(const InputVector& u_v) { write(u_v); }
  // Real time: the hold limit the plant runs with [s], before start().
  virtual void set_hold_limit(double hold_limit_s) { (void)hold_limit_s; }
  // Whether, and where, the safe output may hand the motors back without a person
  // (loop/auto_return.h). Off unless the backend says otherwise.
  virtual loop::AutoReturn auto_return() const { return {}; }
  virtual void safe() = 0;
  // The true state at the last read; only a simulator knows it.
  virtual std::optional<StateVector> truth() const { return std::nullopt; }
  virtual std::string name() const = 0;
  // A simulation can wait between periods (for the recorder, in lockstep); a real rig moves on
  // its own clock and cannot.
  virtual bool can_pause() const { return false; }
};

}  // namespace aero::plant
