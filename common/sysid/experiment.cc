#include "aero/sysid/experiment.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "aero/model/plant_simulator.h"
#include "aero/sysid/simulate.h"

namespace aero::sysid {
namespace {

double quantise(double angle, int counts) {
  if (counts <= 0) return angle;
  const double q = 2.0 * kPi / counts;
  return q * std::floor(angle / q + 0.5);
}

}  // namespace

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

Record closed_loop_record(const PlantParams& truth, Controller& controller,
                          const ExperimentConfig& c) {
  if (!(c.duration_s > 0.0 && c.period_s > 0.0)) {
    throw std::invalid_argument("experiment: duration_s and period_s must be > 0");
  }
  const PlantSimulator sim(std::make_shared<PlantModel>(truth, "truth"), c.period_s);
  std::mt19937_64 rng(c.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const std::size_t steps = static_cast<std::size_t>(std::lround(c.duration_s / c.period_s));
  const int hold_disturbance = std::max(1, static_cast<int>(std::lround(0.01 / c.period_s)));
  Record d;
  d.name = d.path = "synthetic closed loop";
  d.period_s = c.period_s;
  for (auto* v : {&d.t_s, &d.v0_v, &d.v1_v, &d.pitch_rad, &d.yaw_rad, &d.pitch_rate_rad_s,
                  &d.yaw_rate_rad_s})
    v->reserve(steps);
  PlantState x = sim.at_rest();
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
    const StateVector body = x.body();
    ControlInput in;
    in.k = k;
    in.period_s = c.period_s;
    in.x << quantise(body[kPitch] + c.pitch_offset_rad, c.pitch_counts_per_rev),
        quantise(body[kYaw], c.yaw_counts_per_rev),
        body[kPitchRate] + c.gyro_noise_rad_s * normal(rng),
        body[kYawRate] + c.gyro_noise_rad_s * normal(rng);
    in.reference = ref;
    in.applied = applied;
    InputVector u = controller.step(in).u + dither;
    u = u.cwiseMax(-c.voltage_limit_v).cwiseMin(c.voltage_limit_v);
    d.t_s.push_back(t);
    d.v0_v.push_back(u[kV0]);
    d.v1_v.push_back(u[kV1]);
    d.pitch_rad.push_back(in.x[kPitch]);
    d.yaw_rad.push_back(in.x[kYaw]);
    d.pitch_rate_rad_s.push_back(in.x[kPitchRate]);
    d.yaw_rate_rad_s.push_back(in.x[kYawRate]);
    sim.advance(x, u);
    Eigen::Vector2d acc = disturbance;
    if (c.extra_acceleration) acc += c.extra_acceleration(t, x.body());
    x.s[kPitchRate] += acc[0] * c.period_s;
    x.s[kYawRate] += acc[1] * c.period_s;
    applied = u;
  }
  return d;
}

Record open_loop_record(const PlantParams& truth, const OpenLoopConfig& c) {
  Record r;
  r.name = r.path = "synthetic";
  r.period_s = c.period_s;
  const std::size_t n = static_cast<std::size_t>(std::lround(c.duration_s / c.period_s)) + 1;
  std::mt19937_64 rng(c.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  r.v0_v.resize(n), r.v1_v.resize(n);
  double v0 = 0.0, v1 = 0.0, next = 2.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * c.period_s;
    if (t >= next) {
      if (u01(rng) < c.rest_share) {
        v0 = v1 = 0.0;
      } else {
        v0 = std::round(c.v0_min_v + (c.v0_max_v - c.v0_min_v) * u01(rng));
        v1 = std::round((2.0 * u01(rng) - 1.0) * c.v1_max_abs_v);
      }
      next = t + c.hold_min_s + (c.hold_max_s - c.hold_min_s) * u01(rng);
    }
    // The first and last 2 s at rest: the record starts and ends still.
    const bool rest = t < 2.0 || t > c.duration_s - 2.0;
    r.v0_v[i] = rest ? 0.0 : v0;
    r.v1_v[i] = rest ? 0.0 : v1;
  }
  const PlantModel model(truth, "truth");
  std::unique_ptr<PlantModel> changed;
  if (c.change_t_s >= 0.0) changed = std::make_unique<PlantModel>(c.changed, "changed");
  const int sub = substeps_for(c.period_s);
  ModelState x = ModelState::Zero();
  r.pitch_rad.resize(n), r.yaw_rad.resize(n);
  if (c.rotor_speeds) r.rotor_rad_s[0].resize(n), r.rotor_rad_s[1].resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * c.period_s;
    r.t_s.push_back(t);
    const PlantModel& m = changed && t >= c.change_t_s ? *changed : model;
    const InputVector v = delayed_inputs(r, m, i);
    r.pitch_rad[i] = quantise(x[kPitch], c.pitch_counts_per_rev);
    r.yaw_rad[i] = quantise(x[kYaw], c.yaw_counts_per_rev);
    if (c.rotor_speeds) {
      r.rotor_rad_s[0][i] = m.rotor_speed_rad_s(x, 0, v[0]);
      r.rotor_rad_s[1][i] = m.rotor_speed_rad_s(x, 1, v[1]);
    }
    m.integrate(x, v, c.period_s, sub);
    if (c.extra_moment_n_m) {
      const Eigen::Vector2d mo = c.extra_moment_n_m(t, x.head<4>());
      const RigidBodyParams& b = m.params().rigid;
      const double acc_p = mo[0] / b.j_p_kg_m2;
      const double acc_y = mo[1] / (b.j_y0_kg_m2 * std::cos(x[kPitch]));
      x[kPitch] += 0.5 * acc_p * c.period_s * c.period_s;
      x[kPitchRate] += acc_p * c.period_s;
      x[kYaw] += 0.5 * acc_y * c.period_s * c.period_s;
      x[kYawRate] += acc_y * c.period_s;
    }
  }
  return r;
}

}  // namespace aero::sysid
