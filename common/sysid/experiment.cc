#include "aero/sysid/experiment.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "aero/model/integrator.h"
#include "aero/sim/closed_loop.h"

namespace aero::sysid {

ExcitationController::ExcitationController(Config config) : c_(config) {
  if (!(c_.level_max_v > c_.level_min_v) || !(c_.hold_max_s >= c_.hold_min_s) ||
      !(c_.hold_min_s > 0.0)) {
    throw std::invalid_argument("excitation controller: levels and holds must be ordered, > 0");
  }
  reset();
}

void ExcitationController::reset() {
  rng_state_ = c_.seed * 0x9E3779B97F4A7C15ull + 1;
  level_v_ = 0.0;
  next_change_s_ = 1.0;
}

double ExcitationController::uniform() {
  // splitmix64: small, allocation-free and reproducible across platforms.
  std::uint64_t z = (rng_state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
}

ControlOutput ExcitationController::step(const ControlInput& in) {
  const double t = static_cast<double>(in.k) * in.period_s;
  if (t >= next_change_s_) {
    const double lo = std::max(c_.level_min_v, level_v_ - c_.max_level_step_v);
    const double hi = std::min(c_.level_max_v, level_v_ + c_.max_level_step_v);
    level_v_ = lo + (hi - lo) * uniform();
    next_change_s_ = t + c_.hold_min_s + (c_.hold_max_s - c_.hold_min_s) * uniform();
  }
  const double yaw =
      c_.yaw_kp_v_rad * (in.reference.yaw_rad - in.x[kYaw]) - c_.yaw_kd_v_s_rad * in.x[kYawRate];
  return finish_output(InputVector(level_v_ - yaw, level_v_ + yaw), c_.voltage_limit_v);
}

namespace {

IdData run_experiment(std::shared_ptr<const PlantModel> model, ActuatorStage& actuator,
                      Controller& controller, const ExperimentConfig& c) {
  if (!(c.duration_s > 0.0 && c.period_s > 0.0)) {
    throw std::invalid_argument("experiment: duration_s and period_s must be > 0");
  }
  PlantSimulator sim(std::move(model), integration_substeps(c.period_s));
  std::mt19937_64 rng(c.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const auto quantise = [](double angle, int counts) {
    if (counts <= 0) return angle;
    const double q = 2.0 * kPi / counts;
    return q * std::round(angle / q);
  };
  const std::size_t steps = static_cast<std::size_t>(std::lround(c.duration_s / c.period_s));
  const int hold_disturbance = std::max(1, static_cast<int>(std::lround(0.01 / c.period_s)));
  IdData d;
  d.source = "synthetic experiment";
  d.period_s = c.period_s;
  for (auto* v : {&d.t_s, &d.v0_v, &d.v1_v, &d.pitch_rad, &d.yaw_rad}) v->reserve(steps);
  StateVector x = StateVector::Zero();
  InputVector applied = InputVector::Zero(), dither = InputVector::Zero();
  Eigen::Vector2d disturbance = Eigen::Vector2d::Zero();
  Reference ref;
  double next_setpoint_s = 1.0, next_bit_s[2] = {0.0, 0.0};
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * c.period_s;
    if (t >= next_setpoint_s) {
      ref.pitch_rad = c.pitch_range_rad * uniform(rng);
      ref.yaw_rad = c.yaw_range_rad * uniform(rng);
      next_setpoint_s = t + c.setpoint_hold_s * (1.0 + 0.3 * uniform(rng));
    }
    for (int m = 0; m < 2; ++m) {
      if (t >= next_bit_s[m]) {
        dither[m] = uniform(rng) > 0.0 ? c.dither_v : -c.dither_v;
        next_bit_s[m] =
            t + c.dither_min_hold_s * (1 + static_cast<int>(4.0 * (0.5 + 0.5 * uniform(rng))));
      }
    }
    if (k % hold_disturbance == 0) {
      disturbance << c.disturbance_rad_s2 * normal(rng), c.disturbance_rad_s2 * normal(rng);
    }
    ControlInput in;
    in.k = k;
    in.period_s = c.period_s;
    in.x << quantise(x[kPitch] + c.pitch_offset_rad, c.pitch_counts_per_rev),
        quantise(x[kYaw], c.yaw_counts_per_rev), x[kPitchRate] + c.gyro_noise_rad_s * normal(rng),
        x[kYawRate] + c.gyro_noise_rad_s * normal(rng);
    in.reference = ref;
    in.applied = applied;
    InputVector u = controller.step(in).u + dither;
    u = u.cwiseMax(-c.voltage_limit_v).cwiseMin(c.voltage_limit_v);
    d.t_s.push_back(t);
    d.v0_v.push_back(u[kV0]);
    d.v1_v.push_back(u[kV1]);
    d.pitch_rad.push_back(in.x[kPitch]);
    d.yaw_rad.push_back(in.x[kYaw]);
    x = sim.advance(x, actuator.step(u), c.period_s);
    Eigen::Vector2d acc = disturbance;
    if (c.extra_acceleration) acc += c.extra_acceleration(t, x);
    x[kPitchRate] += acc[0] * c.period_s;
    x[kYawRate] += acc[1] * c.period_s;
    applied = u;
  }
  return d;
}

}  // namespace

IdData generate_experiment(const IdentifiedParams& truth, Controller& controller,
                           const ExperimentConfig& c) {
  ActuatorStage actuator(truth.effects, c.period_s);
  return run_experiment(std::make_shared<IdentifiedModel>(truth, "truth"), actuator, controller, c);
}

IdData generate_experiment(std::shared_ptr<const PlantModel> plant, Controller& controller,
                           const ExperimentConfig& c) {
  ActuatorStage none({}, c.period_s);
  return run_experiment(std::move(plant), none, controller, c);
}

}  // namespace aero::sysid
