#include "aero/studies/evaluation.h"

#include <algorithm>
#include <cmath>

namespace aero {
namespace {

// Passes the readings through and keeps them with the true state and bias.
class RecordingSensors final : public SensorModel {
 public:
  RecordingSensors(AeroSensors& inner, RecordedRun& out) : inner_(inner), out_(out) {}
  SensorReading measure(std::uint64_t k, std::int64_t t_ns, const StateVector& x,
                        const InputVector& applied) override {
    const SensorReading r = inner_.measure(k, t_ns, x, applied);
    out_.readings.push_back(r);
    out_.truth.push_back(x);
    out_.gyro_bias_rad_s.push_back(inner_.gyro_bias_rad_s());
    return r;
  }
  void reset() override { inner_.reset(); }

 private:
  AeroSensors& inner_;
  RecordedRun& out_;
};

StateErrors summarise(std::size_t n, std::size_t from, const std::vector<StateVector>& truth,
                      const std::vector<StateVector>& estimate, const std::vector<bool>& valid) {
  StateErrors s;
  std::array<double, 4> sum_sq{};
  for (std::size_t i = from; i < n; ++i) {
    if (!valid[i]) continue;
    ++s.samples;
    for (int j = 0; j < 4; ++j) {
      const double e = estimate[i][j] - truth[i][j];
      sum_sq[j] += e * e;
      s.component[j].max_abs = std::max(s.component[j].max_abs, std::abs(e));
    }
  }
  for (int j = 0; j < 4; ++j) {
    s.component[j].rms = s.samples ? std::sqrt(sum_sq[j] / static_cast<double>(s.samples)) : 0.0;
  }
  return s;
}

}  // namespace

StateErrors state_errors(const std::vector<StateVector>& truth,
                         const std::vector<Estimate>& estimates, std::size_t from) {
  const std::size_t n = std::min(truth.size(), estimates.size());
  std::vector<StateVector> x(n);
  std::vector<bool> valid(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = estimates[i].x;
    valid[i] = estimates[i].valid;
  }
  return summarise(n, from, truth, x, valid);
}

StateErrors state_errors(const std::vector<TraceSample>& trace, std::size_t from) {
  const std::size_t n = trace.size();
  std::vector<StateVector> truth(n), x(n);
  for (std::size_t i = 0; i < n; ++i) {
    truth[i] = trace[i].x_true;
    x[i] = trace[i].x_estimate;
  }
  return summarise(n, from, truth, x, std::vector<bool>(n, true));
}

RecordedRun run_recorded(const Scenario& scenario, const PlantSimulator& plant,
                         AeroSensors& sensors, StateEstimator& estimator, Controller& controller,
                         const ClosedLoopOptions& options) {
  RecordedRun out;
  out.readings.reserve(scenario.steps());
  out.truth.reserve(scenario.steps());
  out.gyro_bias_rad_s.reserve(scenario.steps());
  RecordingSensors recording(sensors, out);
  ClosedLoopOptions o = options;
  o.keep_trace = true;
  out.result = run_closed_loop(scenario, plant, recording, estimator, controller, o);
  return out;
}

std::vector<Estimate> replay(StateEstimator& estimator,
                             const std::vector<SensorReading>& readings) {
  estimator.reset();
  std::vector<Estimate> out;
  out.reserve(readings.size());
  for (const SensorReading& r : readings) out.push_back(estimator.update(r));
  return out;
}

std::vector<SensorReading> bench_readings(std::size_t samples, const AeroSensorConfig& sensors,
                                          double period_s) {
  AeroSensors model(sensors);
  std::vector<SensorReading> out;
  out.reserve(samples);
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s * 1e9));
  for (std::size_t k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * period_s;
    // Pitch ±20° at 0.3 Hz, yaw ±60° at 0.1 Hz: the amplitudes of Test 1.
    const double wp = 2.0 * kPi * 0.3, wy = 2.0 * kPi * 0.1;
    StateVector x;
    x << deg_to_rad(20.0) * std::sin(wp * t), deg_to_rad(60.0) * std::sin(wy * t),
        deg_to_rad(20.0) * wp * std::cos(wp * t), deg_to_rad(60.0) * wy * std::cos(wy * t);
    const InputVector u(8.0 + 4.0 * std::sin(wp * t), 8.0 - 4.0 * std::sin(wp * t));
    out.push_back(model.measure(k, static_cast<std::int64_t>(k) * period_ns, x, u));
  }
  return out;
}

}  // namespace aero
