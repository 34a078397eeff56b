#include "aero/studies/offline.h"

#include <cmath>

namespace aero {

std::vector<SensorReading> readings_from_csv(const CsvTable& table, bool* has_gyro) {
  const int ct = table.column("t"), cv0 = table.column("v0"), cv1 = table.column("v1");
  const int cp = table.column("pitch"), cy = table.column("yaw");
  const bool body =
      table.has_column("gyro_x") && table.has_column("gyro_y") && table.has_column("gyro_z");
  const bool rates = !body && table.has_column("pitch_rate") && table.has_column("yaw_rate");
  int g[3] = {-1, -1, -1};
  if (body) {
    g[0] = table.column("gyro_x");
    g[1] = table.column("gyro_y");
    g[2] = table.column("gyro_z");
  } else if (rates) {
    g[0] = table.column("pitch_rate");
    g[1] = table.column("yaw_rate");
  }
  if (has_gyro) *has_gyro = body || rates;
  std::vector<SensorReading> out;
  out.reserve(table.rows.size());
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const std::vector<double>& row = table.rows[i];
    SensorReading r;
    r.k = i;
    r.t_ns = std::llround(row[ct] * 1e9);
    r.pitch_rad = row[cp];
    r.yaw_rad = row[cy];
    if (i > 0) r.applied = InputVector(table.rows[i - 1][cv0], table.rows[i - 1][cv1]);
    r.has_gyro = body || rates;
    if (body) {
      r.gyro_rad_s = Eigen::Vector3d(row[g[0]], row[g[1]], row[g[2]]);
    } else if (rates) {
      StateVector x(r.pitch_rad, r.yaw_rad, row[g[0]], row[g[1]]);
      r.gyro_rad_s = body_rates_rad_s(x);
    }
    out.push_back(r);
  }
  return out;
}

OfflineResult run_offline(const CsvTable& table, StateEstimator& estimator) {
  OfflineResult out;
  const std::vector<SensorReading> readings = readings_from_csv(table, &out.has_gyro);
  out.rows = readings.size();
  estimator.reset();
  out.estimates.reserve(readings.size());
  for (const SensorReading& r : readings) {
    const Estimate e = estimator.update(r);
    if (e.valid) out.estimates.push_back(e);
  }
  out.counters = estimator.counters();
  return out;
}

void write_estimates_csv(const std::string& path, const std::vector<Estimate>& estimates) {
  std::vector<std::vector<double>> rows;
  rows.reserve(estimates.size());
  for (const Estimate& e : estimates) {
    rows.push_back({static_cast<double>(e.t_ns) * 1e-9, e.x[kPitch], e.x[kYaw], e.x[kPitchRate],
                    e.x[kYawRate], e.quality});
  }
  write_csv(path, {"t", "pitch", "yaw", "pitch_rate", "yaw_rate", "quality"}, rows);
}

}  // namespace aero
