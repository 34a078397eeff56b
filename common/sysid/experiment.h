#pragma once
// Synthetic records from the one model, with what makes data realistic, for the tests and
// `tools/aero bench` (they are fed to identification exactly as measured records):
//   closed loop  a project controller with random set-point steps, PRBS dither on both motors,
//                encoder quantisation, gyro noise on the rates it sees and logs, a random
//                disturbance moment (the effect search's data);
//   open loop    voltage steps on both motors (random levels and holds, rests at 0 V), encoder
//                quantisation, the rotor speeds when asked (the AERO's own test records).
#include <cstdint>
#include <functional>

#include "aero/control/controller.h"
#include "aero/model/plant_params.h"
#include "aero/sysid/record.h"

namespace aero::sysid {

struct ExperimentConfig {
  double duration_s = 90.0;
  double period_s = 0.002;
  int pitch_counts_per_rev = 2048;  // the AERO's encoders
  int yaw_counts_per_rev = 4096;
  double dither_v = 2.0;            // PRBS amplitude on each motor [V]
  double dither_min_hold_s = 0.05;  // PRBS bits last 1..4 times this
  double setpoint_hold_s = 5.0;     // a new random set-point every hold (±30% jitter)
  double pitch_range_rad = 0.6;     // set-points uniform in ±range
  double yaw_range_rad = 1.5;
  double disturbance_rad_s2 = 0.05;  // std of a random acceleration, held 10 ms, both axes
  double gyro_noise_rad_s = 0.01;    // on the rates the controller sees (and the record logs)
  double pitch_offset_rad = 0.0;     // the encoder reads this when the body is level
  double voltage_limit_v = 24.0;
  // An extra acceleration (pitch, yaw) outside the model, as a function of t and the state.
  std::function<Eigen::Vector2d(double, const StateVector&)> extra_acceleration;
  std::uint64_t seed = 1;
};

// Open-loop pitch excitation with a stabilising yaw loop: the common voltage of both motors
// steps between random levels (pitch is a stable pendulum and needs no feedback), the
// difference is a PD loop holding the yaw at the reference. Gives pitch excitation that is
// not a function of the pitch, which gravity-type parts need.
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

// The closed-loop experiment on `truth`; the controller sees quantised angles and noisy rates.
Record closed_loop_record(const PlantParams& truth, Controller& controller,
                          const ExperimentConfig& config);

struct OpenLoopConfig {
  double duration_s = 120.0;
  double period_s = 0.002;
  int pitch_counts_per_rev = 2048, yaw_counts_per_rev = 4096;  // 0: not quantised
  double v0_min_v = -6.0, v0_max_v = 16.0, v1_max_abs_v = 16.0;
  double hold_min_s = 1.5, hold_max_s = 5.0;
  double rest_share = 0.25;  // share of holds at 0 V on both motors
  bool rotor_speeds = false;
  // Extra moment outside the model [N m] (pitch, yaw) as a function of t and the body state.
  std::function<Eigen::Vector2d(double, const StateVector&)> extra_moment_n_m;
  // A change of the plant at change_t_s (a mass added, a brake rubbing): `changed` from then on.
  double change_t_s = -1.0;
  PlantParams changed;
  std::uint64_t seed = 7;
};

// The open-loop experiment on a rigid-body `truth`.
Record open_loop_record(const PlantParams& truth, const OpenLoopConfig& config);

}  // namespace aero::sysid
