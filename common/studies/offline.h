#pragma once
// The estimator over a recorded CSV (tools/aero estimate): columns t, v0, v1, pitch, yaw
// [s, V, rad] and optionally gyro rates, either pitch_rate, yaw_rate [rad/s] (turned back
// into body rates through the pitch angle, sec. 6.1) or gyro_x, gyro_y, gyro_z (body frame).
// Without gyro columns the readings have no gyro: a Kalman filter runs encoder-only.
// Row i's voltages are applied from t_i on, so reading i carries row i−1's as `applied`.
#include <string>
#include <vector>

#include "aero/estimation/estimator.h"
#include "aero/util/csv.h"

namespace aero {

// Throws CsvError naming the file and the missing column.
std::vector<SensorReading> readings_from_csv(const CsvTable& table, bool* has_gyro = nullptr);

struct OfflineResult {
  std::vector<Estimate> estimates;  // valid ones only, in input order
  EstimatorCounters counters;
  std::size_t rows = 0;
  bool has_gyro = false;
};

OfflineResult run_offline(const CsvTable& table, StateEstimator& estimator);

// Columns t, pitch, yaw, pitch_rate, yaw_rate, quality [s, rad, rad/s, rad², (rad/s)²].
void write_estimates_csv(const std::string& path, const std::vector<Estimate>& estimates);

}  // namespace aero
