#pragma once
// Synthetic identification experiments: the project's simulator (IdentifiedModel + actuator
// stage, RK4) in closed loop with a project controller, with what makes data realistic:
// random setpoint steps, PRBS dither on both motors, encoder quantisation, gyro noise and a
// random disturbance moment. The data look like a recorded run (encoders only), so the
// tests and `tools/aero bench` feed them to identification exactly as measured data.
#include <cstdint>
#include <functional>

#include "aero/control/controller.h"
#include "aero/sysid/dataset.h"
#include "aero/sysid/identified_model.h"

namespace aero::sysid {

struct ExperimentConfig {
  double duration_s = 90.0;
  double period_s = 0.002;
  int pitch_counts_per_rev = 2048;  // the AERO's encoders
  int yaw_counts_per_rev = 4096;
  double dither_v = 2.0;            // PRBS amplitude on each motor [V]
  double dither_min_hold_s = 0.05;  // PRBS bits last 1..4 times this
  double setpoint_hold_s = 5.0;     // a new random setpoint every hold (±30% jitter)
  double pitch_range_rad = 0.6;     // setpoints uniform in ±range
  double yaw_range_rad = 1.5;
  double disturbance_rad_s2 = 0.05;  // std of a random acceleration, held 10 ms, both axes
  double gyro_noise_rad_s = 0.01;    // on the rates the controller sees
  double pitch_offset_rad = 0.0;     // the encoder reads this when the body is level
  double voltage_limit_v = 24.0;
  // An extra acceleration (pitch, yaw) outside the model, as a function of t and the state.
  std::function<Eigen::Vector2d(double, const StateVector&)> extra_acceleration;
  std::uint64_t seed = 1;
};

// Open-loop pitch excitation with a stabilising yaw loop: the common voltage of both motors
// steps between random levels (pitch is a stable pendulum and needs no feedback), the
// difference is a PD loop holding the yaw at the reference. Gives pitch excitation that is
// not a function of the pitch, which gravity-type effects need.
class ExcitationController final : public Controller {
 public:
  struct Config {
    double level_min_v = -6.0, level_max_v = 12.0;  // common voltage levels
    double max_level_step_v = 6.0;                  // a new level differs by at most this
    double hold_min_s = 1.5, hold_max_s = 4.0;
    double yaw_kp_v_rad = 20.0, yaw_kd_v_s_rad = 8.0;
    double voltage_limit_v = 24.0;
    std::uint64_t seed = 3;
  };
  explicit ExcitationController(Config config);
  ControlOutput step(const ControlInput& in) override;
  void reset() override;
  std::string algorithm() const override { return "excitation"; }

 private:
  Config c_;
  std::uint64_t rng_state_;
  double level_v_ = 0.0, next_change_s_ = 0.0;
  double uniform();  // in [0, 1)
};

// Runs the experiment; the controller sees quantised angles and noisy rates.
IdData generate_experiment(const IdentifiedParams& truth, Controller& controller,
                           const ExperimentConfig& config);
// The same with any plant model (e.g. the nonlinear model of Eq. 18-19, or its Test 2
// damaged version), without an actuator stage.
IdData generate_experiment(std::shared_ptr<const PlantModel> plant, Controller& controller,
                           const ExperimentConfig& config);

}  // namespace aero::sysid
