#include "aero/sysid/dataset.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "aero/util/csv.h"
#include "aero/util/rig_data.h"

namespace aero::sysid {
namespace {

std::string at_row(const std::string& src, int row) {
  return src + ":" + std::to_string(row) + ": ";
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// Linear interpolation of the angles, zero-order hold of the voltages (they are held by the
// amplifier between commands).
std::vector<double> resample(const std::vector<double>& t, const std::vector<double>& y,
                             const std::vector<double>& grid, bool hold) {
  std::vector<double> out(grid.size());
  std::size_t j = 0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    while (j + 2 < t.size() && t[j + 1] <= grid[i]) ++j;
    const double t0 = t[j], t1 = t[j + 1];
    const double w = std::clamp((grid[i] - t0) / (t1 - t0), 0.0, 1.0);
    out[i] = hold ? (w >= 1.0 ? y[j + 1] : y[j]) : y[j] + w * (y[j + 1] - y[j]);
  }
  return out;
}

}  // namespace

IdData prepare_id_data(IdData d, const LoadOptions& options, const std::vector<int>& rows) {
  const std::size_t n = d.size();
  const auto row = [&](std::size_t i) { return rows.empty() ? static_cast<int>(i) + 2 : rows[i]; };
  if (n < 200) {
    throw std::runtime_error(d.source + ": " + std::to_string(n) +
                             " samples; identification needs at least 200");
  }
  for (auto* col : {&d.v0_v, &d.v1_v, &d.pitch_rad, &d.yaw_rad}) {
    if (col->size() != n) throw std::runtime_error(d.source + ": columns of unequal length");
  }
  const std::vector<std::pair<const char*, const std::vector<double>*>> cols = {
      {"t", &d.t_s},
      {"v0", &d.v0_v},
      {"v1", &d.v1_v},
      {"pitch", &d.pitch_rad},
      {"yaw", &d.yaw_rad},
      {"pitch_rate", &d.pitch_rate_rad_s},
      {"yaw_rate", &d.yaw_rate_rad_s}};
  for (const auto& [name, col] : cols) {
    for (std::size_t i = 0; i < col->size(); ++i) {
      if (!std::isfinite((*col)[i])) {
        throw std::runtime_error(at_row(d.source, row(i)) + "column '" + name +
                                 "' is not finite (NaN or inf)");
      }
    }
  }
  std::vector<double> dt(n - 1);
  for (std::size_t i = 1; i < n; ++i) {
    dt[i - 1] = d.t_s[i] - d.t_s[i - 1];
    if (!(dt[i - 1] > 0.0)) {
      throw std::runtime_error(at_row(d.source, row(i)) + "time is not increasing (t = " +
                               num(d.t_s[i]) + " s after " + num(d.t_s[i - 1]) + " s)");
    }
  }
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  if (options.resample_hz <= 0.0) {
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double ratio = dt[i] / median;
      if (ratio > options.max_gap_periods) {
        throw std::runtime_error(at_row(d.source, row(i + 1)) + "gap of " + num(dt[i]) +
                                 " s after t = " + num(d.t_s[i]) + " s (median period " +
                                 num(median) + " s); use --resample HZ to interpolate");
      }
      if (std::abs(ratio - 1.0) > options.rate_tolerance) {
        throw std::runtime_error(at_row(d.source, row(i + 1)) + "period " + num(dt[i]) +
                                 " s differs from the median " + num(median) +
                                 " s (another rate); use --resample HZ");
      }
    }
    d.period_s = (d.t_s.back() - d.t_s.front()) / static_cast<double>(n - 1);
    return d;
  }
  const double period = 1.0 / options.resample_hz;
  std::vector<double> grid;
  for (double t = d.t_s.front(); t <= d.t_s.back() + 1e-12; t += period) grid.push_back(t);
  std::size_t gaps = 0;
  for (double v : dt) gaps += v / median > options.max_gap_periods ? 1 : 0;
  IdData out;
  out.source = d.source;
  out.period_s = period;
  out.t_s = grid;
  out.v0_v = resample(d.t_s, d.v0_v, grid, true);
  out.v1_v = resample(d.t_s, d.v1_v, grid, true);
  out.pitch_rad = resample(d.t_s, d.pitch_rad, grid, false);
  out.yaw_rad = resample(d.t_s, d.yaw_rad, grid, false);
  if (d.has_rates()) {
    out.pitch_rate_rad_s = resample(d.t_s, d.pitch_rate_rad_s, grid, false);
    out.yaw_rate_rad_s = resample(d.t_s, d.yaw_rate_rad_s, grid, false);
  }
  out.notes = d.notes;
  out.notes.push_back("resampled from a median period of " + num(median) + " s to " +
                      num(options.resample_hz) + " Hz (" + std::to_string(gaps) +
                      " gaps interpolated)");
  if (out.size() < 200) throw std::runtime_error(d.source + ": too few samples after resampling");
  return out;
}

IdData load_id_csv(const std::string& path, const LoadOptions& options) {
  const CsvTable table = read_csv(path);
  check_rig_data(table, {/*time_increasing=*/false});  // gaps and repeats are resampled below
  IdData d;
  d.source = path;
  d.t_s = table.values("t");
  d.v0_v = table.values("v0");
  d.v1_v = table.values("v1");
  d.pitch_rad = table.values("pitch");
  d.yaw_rad = table.values("yaw");
  const bool pr = table.has_column("pitch_rate"), yr = table.has_column("yaw_rate");
  if (pr != yr) {
    throw std::runtime_error(path + ":1: give both pitch_rate and yaw_rate, or neither");
  }
  if (pr) {
    d.pitch_rate_rad_s = table.values("pitch_rate");
    d.yaw_rate_rad_s = table.values("yaw_rate");
  }
  return prepare_id_data(std::move(d), options);
}

}  // namespace aero::sysid
