#pragma once
// Fixed-step integrators behind one small interface. Fixed steps keep lockstep runs
// deterministic and equal to the in-process simulation.
#include "aero/model/plant_model.h"

namespace aero {

class Integrator {
 public:
  virtual ~Integrator() = default;
  // One step of dt_s with u held constant (zero-order hold).
  virtual StateVector step(const PlantModel& model, const StateVector& x, const InputVector& u,
                           double dt_s) const = 0;
};

// Classical fourth-order Runge-Kutta.
class Rk4Integrator final : public Integrator {
 public:
  StateVector step(const PlantModel& model, const StateVector& x, const InputVector& u,
                   double dt_s) const override {
    const StateVector k1 = model.derivative(x, u);
    const StateVector k2 = model.derivative(x + 0.5 * dt_s * k1, u);
    const StateVector k3 = model.derivative(x + 0.5 * dt_s * k2, u);
    const StateVector k4 = model.derivative(x + dt_s * k3, u);
    return x + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
};

// Advances a model over one control period in `substeps` integrator steps, applying the
// model's constraints after each.
class PlantSimulator {
 public:
  PlantSimulator(std::shared_ptr<const PlantModel> model, int substeps)
      : model_(std::move(model)), substeps_(substeps) {}

  StateVector advance(const StateVector& x0, const InputVector& u, double period_s) const {
    StateVector x = x0;
    const double dt_s = period_s / substeps_;
    for (int i = 0; i < substeps_; ++i) {
      x = rk4_.step(*model_, x, u, dt_s);
      model_->constrain(x, u);
    }
    return x;
  }

  const PlantModel& model() const { return *model_; }

 private:
  std::shared_ptr<const PlantModel> model_;
  int substeps_;
  Rk4Integrator rk4_;
};

}  // namespace aero
