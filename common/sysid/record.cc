#include "aero/sysid/record.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "aero/util/csv.h"
#include "aero/util/rig_data.h"

namespace aero::sysid {
namespace {

std::string base_name(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

[[noreturn]] void fail(const std::string& path, int row, const std::string& what) {
  throw std::runtime_error(path + ":" + std::to_string(row) + ": " + what);
}

}  // namespace

Record load_record(const std::string& path) {
  const CsvTable table = read_csv(path);  // names row and column of a malformed cell
  check_rig_data(table);                  // and of a value no rig produces
  static const std::vector<std::string> known = {
      "t", "v0", "v1", "pitch", "yaw", "pitch_rate", "yaw_rate", "rotor0_speed", "rotor1_speed"};
  for (const auto& c : table.columns) {
    if (std::find(known.begin(), known.end(), c) == known.end()) {
      fail(path, 1,
           "unknown column '" + c +
               "' (known: t, v0, v1, pitch, yaw, pitch_rate, yaw_rate, rotor0_speed, "
               "rotor1_speed)");
    }
  }
  if (!table.has_column("t")) fail(path, 1, "no 't' column");
  if (table.has_column("v0") != table.has_column("v1")) {
    fail(path, 1, "v0 and v1 come together (a missing motor voltage cannot be assumed 0)");
  }
  if (table.rows.size() < 10) fail(path, 2, "fewer than 10 rows");
  Record r;
  r.path = path;
  r.name = base_name(path);
  r.t_s = table.values("t");
  const auto col = [&](const char* name, std::vector<double>* out) {
    if (table.has_column(name)) *out = table.values(name);
  };
  col("v0", &r.v0_v);
  col("v1", &r.v1_v);
  col("pitch", &r.pitch_rad);
  col("yaw", &r.yaw_rad);
  col("pitch_rate", &r.pitch_rate_rad_s);
  col("yaw_rate", &r.yaw_rate_rad_s);
  col("rotor0_speed", &r.rotor_rad_s[0]);
  col("rotor1_speed", &r.rotor_rad_s[1]);
  if (!r.has_inputs() && !r.has_rotor(0) && !r.has_rotor(1)) {
    fail(path, 1, "neither inputs (v0, v1) nor rotor speeds: nothing to identify from");
  }
  if (r.has_inputs() && !r.has_angle(0) && !r.has_angle(1)) {
    fail(path, 1, "no angle column (pitch or yaw): nothing to compare a model with");
  }
  std::vector<double> dt(r.size() - 1);
  for (std::size_t i = 1; i < r.size(); ++i) {
    dt[i - 1] = r.t_s[i] - r.t_s[i - 1];
    if (!(dt[i - 1] > 0.0)) fail(path, CsvTable::file_row(i), "time does not increase");
  }
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  r.period_s = sorted[sorted.size() / 2];
  for (std::size_t i = 0; i < dt.size(); ++i) {
    if (std::abs(dt[i] - r.period_s) > 0.05 * r.period_s) {
      fail(path, CsvTable::file_row(i + 1),
           "time step " + std::to_string(dt[i]) + " s is not the record's period " +
               std::to_string(r.period_s) + " s (a gap or another rate; resample first)");
    }
  }
  for (int a = 0; a < 2; ++a) {
    if (!r.has_angle(a)) {
      r.notes.push_back(std::string(a == 0 ? "pitch" : "yaw") + " not logged: the model's own " +
                        (a == 0 ? "pitch" : "yaw") +
                        " is used where the other axis needs it, never zeros");
    }
  }
  if (r.has_inputs() && (!r.pitch_rate_rad_s.empty() || !r.yaw_rate_rad_s.empty())) {
    r.notes.push_back(
        "rate columns are not used in the fit (on the AERO records they were "
        "derived from the encoders by the logger's filter)");
  }
  return r;
}

std::vector<Record> load_records(const std::vector<std::string>& paths) {
  std::vector<Record> main, companions;
  for (const auto& p : paths) {
    Record r = load_record(p);
    (r.has_inputs() ? main : companions).push_back(std::move(r));
  }
  for (const Record& c : companions) {
    Record* match = nullptr;
    for (Record& m : main) {
      if (m.size() != c.size()) continue;
      bool same = true;
      for (std::size_t i = 0; i < m.size() && same; ++i) {
        same = std::abs(m.t_s[i] - c.t_s[i]) <= 1e-6 + 1e-3 * m.period_s;
      }
      if (!same) continue;
      if (match) {
        throw std::runtime_error(c.path + ": its time base matches both " + match->name + " and " +
                                 m.name + ": give one of them only");
      }
      match = &m;
    }
    if (!match) {
      throw std::runtime_error(c.path +
                               ": has no inputs and its time base matches no record "
                               "given (same length and times needed to merge it)");
    }
    for (int k = 0; k < 2; ++k) {
      if (!c.has_rotor(k)) continue;
      if (match->has_rotor(k)) {
        throw std::runtime_error(c.path + ": rotor" + std::to_string(k) + "_speed is already in " +
                                 match->name);
      }
      match->rotor_rad_s[k] = c.rotor_rad_s[k];
    }
    match->notes.push_back("rotor speeds merged from " + c.name + " (same time base)");
  }
  if (main.empty()) throw std::runtime_error("no record with inputs (v0, v1) given");
  return main;
}

CountGrid count_grid(const std::vector<double>& angle) {
  CountGrid out;
  if (angle.empty()) return out;
  for (int n = 512; n <= 16384; n *= 2) {
    const double q = 2.0 * kPi / n;
    std::size_t off = 0;
    for (double v : angle) {
      if (std::abs(v - q * std::round(v / q)) > 2e-6) ++off;
    }
    out.off_grid_share = static_cast<double>(off) / static_cast<double>(angle.size());
    if (off == 0) {
      out.on_grid = true;
      out.counts_per_rev = n;
      return out;
    }
  }
  return out;
}

}  // namespace aero::sysid
