#pragma once
// Continuous-time linear models  ẋ = A x + B u,  x = (θp, θy, θ̇p, θ̇y), u = (V0, V1).
// The three models of the thesis are data (deploy/config/plant/*.pbtxt):
//   linearized  Eq. 145-153 (from the nonlinear model by linear regression)
//   quanser     Eq. 156-157 (Quanser's identification procedure)
//   linear      Eq. 158     (the hand-tuned design model used by every controller)
#include <Eigen/Core>

#include "aero/model/plant_model.h"

namespace aero {

using SystemMatrix = Eigen::Matrix4d;
using InputMatrix = Eigen::Matrix<double, 4, 2>;

class LinearModel final : public PlantModel {
 public:
  LinearModel(const SystemMatrix& a, const InputMatrix& b, std::string name = "linear")
      : a_(a), b_(b), name_(std::move(name)) {}

  StateVector derivative(const StateVector& x, const InputVector& u) const override {
    return a_ * x + b_ * u;
  }
  std::string name() const override { return name_; }

  const SystemMatrix& a() const { return a_; }
  const InputMatrix& b() const { return b_; }

 private:
  SystemMatrix a_;
  InputMatrix b_;
  std::string name_;
};

}  // namespace aero
