#pragma once
// The model's optional parts, as a config names them (an `effects` entry of PlantConfig:
// name, axis, params) and identification searches them: one table for the loader, the writer,
// the search and the reports. Each part is a set of PlantParams values that are off (neutral)
// at their default.
#include <map>
#include <string>
#include <vector>

#include "aero/model/plant_params.h"

namespace aero {

struct PartParam {
  std::string key;   // as in the config, the unit in the name (delay_s, breakaway_n_m)
  std::string unit;  // for reports
  double lo = 0.0, hi = 0.0;  // what the model accepts (a config outside is refused)
  double neutral = 0.0;       // the value at which the part does nothing
};

struct PartSpec {
  std::string name;               // motor_lag, stribeck_friction, ...
  std::vector<std::string> axes;  // v0, v1 (a motor) or pitch, yaw (a joint)
  bool rigid = true, linear = true;  // the bodies it is a part of
  std::string physics;               // what it is
  std::string on_aero;               // what it is on this rig
  // Its parameters on each body (the units of moments differ: N m or rad/s²).
  std::vector<PartParam> rigid_params, linear_params;
  const std::vector<PartParam>& params(BodyKind body) const {
    return body == BodyKind::kRigid ? rigid_params : linear_params;
  }
  bool applies_to(BodyKind body) const { return body == BodyKind::kRigid ? rigid : linear; }
};

// Every part, in a fixed order.
const std::vector<PartSpec>& part_catalogue();
// Throws std::invalid_argument for an unknown name, listing the known ones.
const PartSpec& part_spec(const std::string& name);
// 0 or 1: the index of `axis` among the part's axes ("v0"/"pitch" 0, "v1"/"yaw" 1); throws
// std::invalid_argument naming the part's axes when it does not apply there.
int part_axis(const PartSpec& spec, const std::string& axis);

// Whether a part is on in p (its values are not all neutral, or its switch is set).
bool has_part(const PlantParams& p, const std::string& name, int axis);
// The part's values in p, key → value, on p's body.
std::map<std::string, double> part_values(const PlantParams& p, const std::string& name, int axis);
// Turns a part on with the given values (missing keys: kept). Throws std::invalid_argument when
// the part does not apply to p's body, a key is unknown or a value is outside its range.
void set_part(PlantParams& p, const std::string& name, int axis,
              const std::map<std::string, double>& values);
// Turns a part off (its values back to neutral).
void clear_part(PlantParams& p, const std::string& name, int axis);

// The parts that are on in p, as (name, axis) pairs in catalogue order.
struct PartRef {
  std::string name;
  int axis = 0;
};
std::vector<PartRef> parts_on(const PlantParams& p);
std::string part_label(const PartRef& part);  // "motor_lag v1"

}  // namespace aero
