#pragma once
// The simulated AERO: a plant model integrated with RK4 at 1 kHz or finer, and a sensor model.
#include <memory>

#include "aero/estimation/sensor_model.h"
#include "aero/model/integrator.h"
#include "aero/sim/closed_loop.h"
#include "backend.h"

namespace aero::plant {

class SimBackend final : public PlantBackend {
 public:
  SimBackend(std::shared_ptr<const PlantModel> model, std::unique_ptr<SensorModel> sensors,
             double period_s, StateVector x0 = StateVector::Zero())
      : sim_(std::move(model), integration_substeps(period_s)),
        sensors_(std::move(sensors)),
        period_s_(period_s),
        x_(x0) {}

  void start() override {}
  SensorReading read(std::uint64_t k, std::int64_t t_ns) override {
    return sensors_->measure(k, t_ns, x_, applied_);
  }
  void write(const InputVector& u_v) override {
    x_ = sim_.advance(x_, u_v, period_s_);
    applied_ = u_v;
  }
  void safe() override { applied_.setZero(); }
  std::optional<StateVector> truth() const override { return x_; }
  std::string name() const override { return "sim:" + sim_.model().name(); }
  bool can_pause() const override { return true; }
  loop::AutoReturn auto_return() const override { return loop::AutoReturn::anywhere(); }

 private:
  PlantSimulator sim_;
  std::unique_ptr<SensorModel> sensors_;
  double period_s_;
  StateVector x_;
  InputVector applied_ = InputVector::Zero();
};

}  // namespace aero::plant
