#include "aero/sysid/greybox_experiment.h"

#include <cmath>
#include <random>

#include "aero/sysid/greybox_fit.h"

namespace aero::sysid {

Record generate_open_loop(const GreyBoxParams& truth, const OpenLoopConfig& c) {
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
  const GreyBoxModel model(truth);
  std::unique_ptr<GreyBoxModel> changed;
  if (c.change_t_s >= 0.0) changed = std::make_unique<GreyBoxModel>(c.changed);
  const int sub = substeps_for(c.period_s);
  GreyState x = GreyState::Zero();
  const auto quantise = [](double v, int counts) {
    if (counts <= 0) return v;
    const double q = 2.0 * kPi / counts;
    return q * std::floor(v / q + 0.5);
  };
  r.pitch_rad.resize(n), r.yaw_rad.resize(n);
  if (c.rotor_speeds) r.rotor_rad_s[0].resize(n), r.rotor_rad_s[1].resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * c.period_s;
    r.t_s.push_back(t);
    const GreyBoxModel& m = changed && t >= c.change_t_s ? *changed : model;
    const auto& p = m.params();
    const double a0 = delayed_input(r, 0, i, p.rotor[0].delay_periods);
    const double a1 = delayed_input(r, 1, i, p.rotor[1].delay_periods);
    r.pitch_rad[i] = quantise(x[kGPitch], c.pitch_counts_per_rev);
    r.yaw_rad[i] = quantise(x[kGYaw], c.yaw_counts_per_rev);
    if (c.rotor_speeds) {
      r.rotor_rad_s[0][i] = m.rotor_speed(x, 0, a0);
      r.rotor_rad_s[1][i] = m.rotor_speed(x, 1, a1);
    }
    x = m.advance(x, a0, a1, c.period_s, sub);
    if (c.extra_moment_n_m) {
      const Eigen::Vector2d mo = c.extra_moment_n_m(t, x);
      const double acc_p = mo[0] / p.body.j_p_kg_m2;
      const double acc_y = mo[1] / (p.body.j_y0_kg_m2 * std::cos(x[kGPitch]));
      x[kGPitch] += 0.5 * acc_p * c.period_s * c.period_s;
      x[kGPitchRate] += acc_p * c.period_s;
      x[kGYaw] += 0.5 * acc_y * c.period_s * c.period_s;
      x[kGYawRate] += acc_y * c.period_s;
    }
  }
  return r;
}

}  // namespace aero::sysid
