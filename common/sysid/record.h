#pragma once
// Measured records of one rig, each with the columns that were logged and nothing else: t,
// v0, v1 and any of pitch, yaw, pitch_rate, yaw_rate, rotor0_speed, rotor1_speed (s, V,
// rad, rad/s). A column that was not logged is empty, never zeros. A
// file with t and rotor speeds only (a companion log) is merged into the record with the
// same time base.
#include <optional>
#include <string>
#include <vector>

#include "aero/model/plant_model.h"

namespace aero::sysid {

struct Record {
  std::string name, path;  // name: the file's base name
  double period_s = 0.0;
  std::vector<double> t_s, v0_v, v1_v;
  std::vector<double> pitch_rad, yaw_rad;                // empty: not logged
  std::vector<double> pitch_rate_rad_s, yaw_rate_rad_s;  // empty: not logged
  std::vector<double> rotor_rad_s[2];                    // empty: not logged
  HeldAxes held;  // a joint locked in the test (set by the caller: not in a CSV)
  std::vector<std::string> notes;
  std::size_t size() const { return t_s.size(); }
  bool has_angle(int axis) const { return !(axis == 0 ? pitch_rad : yaw_rad).empty(); }
  const std::vector<double>& angle(int axis) const { return axis == 0 ? pitch_rad : yaw_rad; }
  bool has_rotor(int m) const { return !rotor_rad_s[m].empty(); }
  bool has_inputs() const { return !v0_v.empty(); }
};

// Throws std::runtime_error "file:row: problem" (row 1 is the header): a malformed cell,
// time not increasing, a rate off the median by more than 5%, no t column, v0 without v1,
// an unknown column, or no usable column at all.
Record load_record(const std::string& path);

// Loads all files and merges each companion (no inputs) into the record with the same time
// base; throws when a companion matches none or two records.
std::vector<Record> load_records(const std::vector<std::string>& paths);

// Whether the angles are raw encoder readings: every value a multiple of 2π/N for an N in
// 512..16384 (within 2e-6 rad, the CSV's six decimals).
struct CountGrid {
  bool on_grid = false;
  int counts_per_rev = 0;       // the smallest N that fits (0: none)
  double off_grid_share = 1.0;  // share of samples off the finest grid tried
};
CountGrid count_grid(const std::vector<double>& angle_rad);

}  // namespace aero::sysid
