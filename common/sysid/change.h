#pragma once
// What changed on the rig since a model was identified (docs/SYSID.md, "What changed"): the
// baseline's structure refitted on new records, each value compared with the baseline's
// within both uncertainties, and the library searched for a part the baseline lacks. The lab's
// question on the day the rig behaves differently: a mass added, a brake rubbing, a worn rotor.
//
//   moved  when |θ_new − θ_base| > k √(σ_new² + σ_base²)
//
// σ_new: the refit's posterior σ (Laplace); σ_base: the baseline's own, from its model file
// (`uncertainty`, written by tools/aero sysid), 0 when the file has none.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "aero/sysid/identify.h"

namespace aero::sysid {

struct ChangeOptions {
  double k_sigma = 4.0;  // how many combined σ a value must move (a family of ~15 values)
  int max_new_parts = 2;
  double horizon_s = 5.0;  // the new records are fitted in runs of this length
  // A change must also matter: the refit must predict the new records better than the
  // baseline as it is by this share of the baseline's cost (free-run NRMSE², both axes).
  double min_gain = 0.05;
  std::function<void(const std::string&)> progress;
};

struct ValueChange {
  std::string name, unit, part;
  double baseline = 0.0, now = 0.0, sd_baseline = 0.0, sd_now = 0.0;
  double sigmas = 0.0;  // |Δ| in combined σ
  bool moved = false;
};

struct ChangeResult {
  std::vector<ValueChange> values;      // every value of the baseline's structure
  std::vector<std::string> new_parts;   // parts the new records ask for
  double cost_baseline = 0.0, cost_refit = 0.0;  // free-run NRMSE² over the new records
  bool changed = false;                 // something moved and the refit predicts better
  PlantParams refit;
  std::string summary;
};

ChangeResult what_changed(std::vector<Record>& records, const PlantParams& baseline,
                          const std::map<std::string, double>& baseline_sd,
                          const ChangeOptions& options);

// The plain answer (what moved and by how much, or that nothing did).
std::string change_text(const ChangeResult& c, const std::string& baseline_path);
// change.md and change.json, and the refitted model (now.pbtxt) into dir.
void write_change_report(const ChangeResult& c, const std::string& baseline_path,
                         const std::string& dir, const std::string& command_line);

}  // namespace aero::sysid
