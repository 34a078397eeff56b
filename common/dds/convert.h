#pragma once
// Between the wire types (idl/aero.idl) and the core's types. The only place that knows both.
#include <optional>

#include "aero/control/controller.h"
#include "aero/estimation/estimator.h"
#include "aero/loop/loop_event.h"
#include "aero/loop/step_pairing.h"
#include "aero/msg/aero.h"
#include "aero/scenario/setpoint_schedule.h"

namespace aero::dds {

msg::Sensors to_msg(const SensorReading& r, const std::optional<StateVector>& truth);
SensorReading from_msg(const msg::Sensors& m);
std::optional<StateVector> truth_of(const msg::Sensors& m);

// The estimate of period k with the input applied during period k-1 (from its sensors).
// Throws std::invalid_argument for an estimate that is not valid (never published).
msg::State to_msg(const Estimate& e, const InputVector& applied_v);
StateVector state_vector(const msg::State& m);
loop::StepInput step_input(const msg::State& m);

msg::ControlStatus to_wire(ControlStatus status);

msg::LoopEvent to_msg(const loop::LoopEvent& e);
loop::LoopEvent from_msg(const msg::LoopEvent& m);
const char* to_string(msg::PlantMode mode);

msg::Setpoint to_msg(const SetpointStep& step, std::uint32_t index, std::uint32_t count);
SetpointStep from_msg(const msg::Setpoint& m);

InputVector voltages(const msg::Command& m);
// The sample as the run's digest sees it: the wall-clock diagnostics (compute_ns, the hop
// times *_ns of the latency budget) zeroed. They are logged, never part of what a run computed.
msg::Sensors for_digest(msg::Sensors m);
msg::State for_digest(msg::State m);
msg::Command for_digest(msg::Command m);
InputVector voltages(const msg::Applied& m);

}  // namespace aero::dds
