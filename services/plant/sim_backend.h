#pragma once
// The simulated AERO: the plant model over each period (RK4 at 1 kHz or finer, with its
// motors' delay and lag) and a sensor model.
#include <memory>

#include "aero/estimation/sensor_model.h"
#include "aero/model/plant_simulator.h"
#include "backend.h"

namespace aero::plant {

class SimBackend final : public PlantBackend {
 public:
  SimBackend(std::shared_ptr<const PlantModel> model, std::unique_ptr<SensorModel> sensors,
             double period_s, StateVector x0 = StateVector::Zero())
      : sim_(std::move(model), period_s), sensors_(std::move(sensors)), x_(sim_.at_rest(x0)) {}

  void start() override {}
  SensorReading read(std::uint64_t k, std::int64_t t_ns) override {
    return sensors_->measure(k, t_ns, x_.body(), applied_);
  }
  void write(const InputVector& u_v) override {
    sim_.advance(x_, u_v);
    applied_ = u_v;
  }
  void safe() override { applied_.setZero(); }
  std::optional<StateVector> truth() const override { return x_.body(); }
  std::string name() const override { return "sim:" + sim_.model().name(); }
  bool can_pause() const override { return true; }
  loop::AutoReturn auto_return() const override { return loop::AutoReturn::anywhere(); }

 private:
  PlantSimulator sim_;
  std::unique_ptr<SensorModel> sensors_;
  PlantState x_;  // the body, the rotor speeds and the commands on their way
  InputVector applied_ = InputVector::Zero();
};

}  // namespace aero::plant
