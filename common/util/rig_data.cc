#include "aero/util/rig_data.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "aero/model/rig.h"

namespace aero {
namespace {

struct Range {
  const char* column;
  double limit;      // |value| <= limit
  const char* unit;  // for the message
  const char* what;  // what bounds it
};

// Rotor speeds of the AERO's 24 V motors stay well below this (the real rig: 187 rad/s at 10 V).
constexpr double kMaxRotorSpeed_rad_s = 1000.0;
// Sample rates a rig is run at: 10 Hz to 5 kHz.
constexpr double kMinPeriod_s = 2e-4, kMaxPeriod_s = 0.1;

[[noreturn]] void fail(const CsvTable& t, std::size_t row, const std::string& what) {
  throw CsvError(t.path + ":" + std::to_string(CsvTable::file_row(row)) + ": " + what);
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

void check_ranges(const CsvTable& t) {
  const Range ranges[] = {
      {"v0", rig::kMotorVoltageLimit_v, "V", "the amplifier's range"},
      {"v1", rig::kMotorVoltageLimit_v, "V", "the amplifier's range"},
      {"pitch", rig::kPitchReadable_rad, "rad", "the pitch stops"},
      {"pitch_rate", rig::kMaxRate_rad_s, "rad/s", "any rate the rig reaches"},
      {"yaw_rate", rig::kMaxRate_rad_s, "rad/s", "any rate the rig reaches"},
      {"gyro_x", rig::kMaxRate_rad_s, "rad/s", "any rate the rig reaches"},
      {"gyro_y", rig::kMaxRate_rad_s, "rad/s", "any rate the rig reaches"},
      {"gyro_z", rig::kMaxRate_rad_s, "rad/s", "any rate the rig reaches"},
      {"rotor0_speed", kMaxRotorSpeed_rad_s, "rad/s", "any speed its rotors reach"},
      {"rotor1_speed", kMaxRotorSpeed_rad_s, "rad/s", "any speed its rotors reach"},
  };
  for (const Range& r : ranges) {
    if (!t.has_column(r.column)) continue;
    const int c = t.column(r.column);
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
      const double v = t.rows[i][c];
      if (std::abs(v) > r.limit) {
        fail(t, i,
             std::string("column '") + r.column + "' is " + num(v) + " " + r.unit +
                 ": past what an AERO produces (±" + num(r.limit) + " " + r.unit + ", " + r.what +
                 "); wrong unit (degrees? ms?) or another rig?");
      }
    }
  }
}

void check_time(const CsvTable& t, const RigDataRules& rules) {
  if (!t.has_column("t") || t.rows.size() < 2) return;
  const int c = t.column("t");
  std::vector<double> dt;
  for (std::size_t i = 1; i < t.rows.size(); ++i) {
    const double d = t.rows[i][c] - t.rows[i - 1][c];
    if (rules.time_increasing && !(d > 0.0)) {
      fail(t, i,
           "time does not increase (t = " + num(t.rows[i][c]) + " s after " +
               num(t.rows[i - 1][c]) + " s)");
    }
    if (d > 0.0) dt.push_back(d);
  }
  if (dt.empty()) return;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  const double period_s = dt[dt.size() / 2];
  if (period_s > kMaxPeriod_s || period_s < kMinPeriod_s) {
    fail(t, 1,
         "the time step is " + num(period_s) + " (median): a rig samples at 10 Hz to 5 kHz, so " +
             "t must be in seconds" +
             (period_s > kMaxPeriod_s ? " (is it in milliseconds?)" : " (is it in microseconds?)"));
  }
}

}  // namespace

void check_rig_data(const CsvTable& table, const RigDataRules& rules) {
  check_time(table, rules);
  check_ranges(table);
}

}  // namespace aero
