#pragma once
// The interface every plant model implements: a continuous-time vector field plus the
// discontinuities (mechanical stops, stiction) that a fixed-step integrator cannot see.
#include <memory>
#include <string>

#include "aero/model/types.h"

namespace aero {

class PlantModel {
 public:
  virtual ~PlantModel() = default;

  // ẋ = f(x, u). Pure: no state is kept between calls.
  virtual StateVector derivative(const StateVector& x, const InputVector& u) const = 0;

  // Applied after every integration substep: puts x back on the admissible set (pitch
  // stop) and sticks a joint whose velocity crossed zero while friction can hold it.
  virtual void constrain(StateVector& x, const InputVector& u) const { (void)x, (void)u; }

  virtual std::string name() const = 0;
};

}  // namespace aero
