#pragma once
// Shadow scoring: the performance index (Eq. 159) a controller that is NOT
// in charge would have reached, predicted by running it in closed loop against the plant
// model from the measured state, re-synchronised at every setpoint change:
//
//   tracker   a copy of the shadow controller fed, period by period in order, exactly what
//             the real shadow sees: (k, x̂_k, r_k, u_applied(k−1)). Its internal state
//             (integrators, observer, u(k−1), adaptive parameters) is then the shadow's own.
//   fork      at the first period and at every period where r changes, before the tracker
//             steps that period: clone the tracker, start a simulation at the measured state
//             x_sync (the true state in simulation, the estimate on a rig) with the measured
//             u_applied(k−1) as the last input, and run the clone in charge of the model
//             (ideal sensors → estimator → clone → ±limit gate → RK4), period by period, until
//             the next change of r:
//               PI_seg = Σ_{k in segment} ((r_p − θp,sim)² + (r_y − θy,sim)²) T
//   prediction  PI_pred = Σ_seg PI_seg
//
// Why re-synchronise: a free run of the whole scenario drifts away from what was measured
// (model error on a rig, different states at the next step); each segment starts where the
// rig really was, so a segment's error is only the model error over one hold.
// The fork advances one period per observed period (its cost is spread over the run, one
// extra controller step and one plant step per period); gaps in k are simulated through.
// Allocation: at each fork (a clone), never in between except through the estimator.
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "aero/control/controller.h"
#include "aero/estimation/estimator.h"
#include "aero/estimation/sensor_model.h"
#include "aero/model/plant_simulator.h"
#include "aero/scenario/setpoint_schedule.h"
#include "aero/scoring/performance_index.h"

namespace aero {

struct ShadowPredictorConfig {
  double period_s = 0.002;
  double voltage_limit_v = 24.0;  // the plant's gate (plant/actuation_gate.h)
  int substeps = 0;               // integrator steps per period; 0: integration_substeps()
  // The estimator of the fork (fed ideal sensors); empty: PassthroughEstimator.
  std::function<std::unique_ptr<StateEstimator>()> make_estimator;
};

struct ShadowSegment {
  std::uint64_t k_from = 0;  // the period the fork started at
  std::uint64_t periods = 0;
  double performance_index = 0.0;  // PI_seg [rad² s]
};

class ShadowPredictor {
 public:
  // Throws std::invalid_argument when the prototype or model is missing, the prototype
  // cannot clone(), or period_s / voltage_limit_v / substeps is not positive.
  ShadowPredictor(std::unique_ptr<Controller> prototype, std::shared_ptr<const PlantModel> model,
                  SetpointSchedule schedule, ShadowPredictorConfig config);

  // One measured period, k increasing. x_estimate: the state the shadow was given; x_sync:
  // where a fork starts (truth in simulation, the estimate on a rig); applied_prev: the input
  // the plant really applied during period k−1 (zero at k = 0). Returns the tracker's
  // command for period k (what the real shadow computed, if the copy is faithful).
  InputVector observe(std::uint64_t k, std::int64_t t_ns, const StateVector& x_estimate,
                      const StateVector& x_sync, const InputVector& applied_prev);

  // Σ of the finished segments and the running one so far.
  double predicted_pi() const;
  // The finished segments, then the running one.
  std::vector<ShadowSegment> segments() const;
  std::uint64_t observed() const { return observed_; }

 private:
  struct Fork {
    std::unique_ptr<Controller> controller;
    std::unique_ptr<StateEstimator> estimator;
    IdealSensors sensors;
    std::uint64_t k = 0;  // next period to simulate
    std::int64_t t_ns = 0;
    PlantState plant;
    InputVector applied = InputVector::Zero();
    PerformanceIndex pi;
    ShadowSegment segment;
  };
  void start_fork(std::uint64_t k, std::int64_t t_ns, const StateVector& x_sync,
                  const InputVector& applied_prev);
  void advance_fork_to(std::uint64_t k_end);  // simulate periods [fork.k, k_end)
  void finish_fork();

  std::unique_ptr<Controller> tracker_;
  PlantSimulator sim_;
  PlantState motors_;  // the model's motors (delay line, rotor speeds) under the applied inputs
  SetpointSchedule schedule_;
  ShadowPredictorConfig config_;
  std::int64_t period_ns_;
  Fork fork_;
  bool forked_ = false;
  bool started_ = false;
  std::uint64_t last_k_ = 0;
  Reference last_reference_;
  std::uint64_t observed_ = 0;
  double finished_pi_ = 0.0;
  std::vector<ShadowSegment> finished_;
};

}  // namespace aero
