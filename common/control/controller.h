#pragma once
// The one interface of every controller (cascade, LQR, MPC, MRAC, and a lab's own):
//   (state estimate, command signal, input really applied last period) → motor voltages.
// A controller computes every period, in charge or not (shadow mode): `applied` is what the
// plant really sent to the motors, so each controller keeps its internal state (integrators,
// u(k-1), adaptive parameters) consistent with it, and taking charge causes no bump.
#include <cstdint>
#include <memory>
#include <string>

#include "aero/model/types.h"

namespace aero {

struct ControlInput {
  std::uint64_t k = 0;                        // period index
  double period_s = 0.002;                    // control period
  StateVector x = StateVector::Zero();        // estimated state
  Reference reference;                        // command signal in force at t_k
  InputVector applied = InputVector::Zero();  // voltages applied during period k-1
};

enum class ControlStatus : std::uint8_t {
  kOk = 0,
  kSaturated = 1,     // the output was clamped to the voltage limit
  kInvalidInput = 2,  // a non-finite input: the output is the safe 0 V
};

struct ControlOutput {
  InputVector u = InputVector::Zero();  // [V], within ±voltage limit and finite
  ControlStatus status = ControlStatus::kOk;
};

class Controller {
 public:
  virtual ~Controller() = default;
  // One control period. Real-time safe: no I/O, no allocation, no locks.
  virtual ControlOutput step(const ControlInput& in) = 0;
  // Back to the state right after construction.
  virtual void reset() = 0;
  virtual std::string algorithm() const = 0;
  // A copy with the same configuration and internal state, for shadow prediction (run a
  // copy forward against the plant model from the measured state). nullptr: not supported.
  virtual std::unique_ptr<Controller> clone() const { return nullptr; }
};

// Clamps to ±limit and turns any non-finite input into the safe output; shared by every
// controller so the rule is in one place.
ControlOutput finish_output(const InputVector& raw_u, double limit_v);

// True when every element of the controller's inputs is finite.
bool is_finite(const ControlInput& in);

}  // namespace aero
