#include "aero/sysid/simulate.h"

#include <algorithm>
#include <cmath>

#include "aero/sysid/statistics.h"

namespace aero::sysid {

double delayed_input(const Record& r, int motor, std::size_t i, int delay) {
  if (i < static_cast<std::size_t>(delay)) return 0.0;
  return (motor == 0 ? r.v0_v : r.v1_v)[i - static_cast<std::size_t>(delay)];
}

InputVector delayed_inputs(const Record& r, const PlantModel& model, std::size_t i) {
  return InputVector(delayed_input(r, 0, i, model.delay_periods(0, r.period_s)),
                     delayed_input(r, 1, i, model.delay_periods(1, r.period_s)));
}

int substeps_for(double period_s) {
  return std::max(1, static_cast<int>(std::ceil(period_s / 0.002 - 1e-9)));
}

PlantModel record_model(const PlantParams& p, const Record& r) {
  return PlantModel(p, r.name, r.held);
}

bool logged(const Record& r, int a) {
  return r.has_angle(a) && !(a == 0 ? r.held.pitch : r.held.yaw);
}

ModelState rest_state(const Record& r) {
  ModelState x = ModelState::Zero();
  if (logged(r, 0)) x[kPitch] = r.pitch_rad[0];
  if (logged(r, 1)) x[kYaw] = r.yaw_rad[0];
  return x;
}

std::vector<ModelState> own_states(const PlantModel& model, const Record& r, std::size_t end) {
  std::vector<ModelState> out;
  out.reserve(end);
  const int sub = substeps_for(r.period_s);
  ModelState x = rest_state(r);
  for (std::size_t i = 0; i < end; ++i) {
    out.push_back(x);
    model.integrate(x, delayed_inputs(r, model, i), r.period_s, sub);
  }
  return out;
}

Trajectory simulate(const PlantModel& model, const Record& r, std::size_t start, std::size_t end,
                    const ModelState& x0) {
  Trajectory t;
  const std::size_t n = end > start ? end - start : 0;
  t.pitch.reserve(n), t.yaw.reserve(n), t.rotor[0].reserve(n), t.rotor[1].reserve(n);
  const int sub = substeps_for(r.period_s);
  ModelState x = x0;
  for (std::size_t i = start; i < end; ++i) {
    const InputVector v = delayed_inputs(r, model, i);
    t.pitch.push_back(x[kPitch]);
    t.yaw.push_back(x[kYaw]);
    t.rotor[0].push_back(model.rotor_speed_rad_s(x, 0, v[0]));
    t.rotor[1].push_back(model.rotor_speed_rad_s(x, 1, v[1]));
    model.integrate(x, v, r.period_s, sub);
  }
  return t;
}

Trajectory simulate_sampled(const PlantModel& model, const Record& r, std::size_t start,
                            std::size_t end, const ModelState& x0, std::size_t stride,
                            double max_step_s, ModelState* x_end) {
  Trajectory t;
  stride = std::max<std::size_t>(1, stride);
  const std::size_t n = end > start ? (end - start + stride - 1) / stride : 0;
  t.pitch.reserve(n), t.yaw.reserve(n), t.rotor[0].reserve(n), t.rotor[1].reserve(n);
  const int d0 = model.delay_periods(0, r.period_s), d1 = model.delay_periods(1, r.period_s);
  // Periods per step where the input is constant, and RK4 steps per such block.
  const std::size_t max_block =
      static_cast<std::size_t>(std::max(1.0, std::floor(max_step_s / r.period_s + 1e-9)));
  const double step_s = std::max(max_step_s, 0.002);
  ModelState x = x0;
  std::size_t next_out = start;
  for (std::size_t i = start; i < end;) {
    const double v0 = delayed_input(r, 0, i, d0), v1 = delayed_input(r, 1, i, d1);
    if (i == next_out) {
      t.pitch.push_back(x[kPitch]);
      t.yaw.push_back(x[kYaw]);
      t.rotor[0].push_back(model.rotor_speed_rad_s(x, 0, v0));
      t.rotor[1].push_back(model.rotor_speed_rad_s(x, 1, v1));
      next_out += stride;
    }
    std::size_t len = 1;
    const std::size_t limit = std::min({max_block, end - i, next_out - i});
    while (len < limit && delayed_input(r, 0, i + len, d0) == v0 &&
           delayed_input(r, 1, i + len, d1) == v1)
      ++len;
    const double dt = static_cast<double>(len) * r.period_s;
    const int sub = std::max(1, static_cast<int>(std::ceil(dt / step_s - 1e-9)));
    model.integrate(x, InputVector(v0, v1), dt, sub);
    i += len;
  }
  if (x_end) *x_end = x;
  return t;
}

ModelState measured_state(const Record& r, std::size_t i, const ModelState& own) {
  ModelState x = own;
  const int m = std::max(3, static_cast<int>(std::lround(0.1 / r.period_s)));
  const std::size_t n = r.size();
  for (int a = 0; a < 2; ++a) {
    if (!logged(r, a)) continue;
    const std::size_t c = std::clamp<std::size_t>(i, static_cast<std::size_t>(m),
                                                  n - 1 - static_cast<std::size_t>(m));
    const SgResult sg = savitzky_golay(r.angle(a), m, r.period_s, {c});
    // Centre moved off i near the ends: extrapolate the cubic's value with its slope.
    const double dt = (static_cast<double>(i) - static_cast<double>(c)) * r.period_s;
    x[a == 0 ? kPitch : kYaw] = sg.value[0] + sg.d1[0] * dt;
    x[a == 0 ? kPitchRate : kYawRate] = sg.d1[0];
  }
  for (int k = 0; k < 2; ++k) {
    if (r.has_rotor(k)) x[kRotor0 + k] = r.rotor_rad_s[k][i];
  }
  return x;
}

}  // namespace aero::sysid
