#pragma once
// Output of an identification run (design time, not in any loop): DIR/report.json (the
// issue's contract), DIR/report.md, DIR/*.png, DIR/corrected_model.pbtxt (PlantConfig with
// `effects`, loadable by load_identified_plant) and DIR/design_model.pbtxt (the Eq. 156
// structure refitted without effects: a plain linear PlantConfig that config::load_plant and
// a controller's design_model field can read).
#include <string>

#include "aero/sysid/identify.h"

namespace aero::sysid {

struct ReportOptions {
  bool plots = true;
};

std::string report_json(const SysidResult& r);
std::string report_markdown(const SysidResult& r);
// A PlantConfig text proto: A, B and the effects.
std::string plant_pbtxt(const IdentifiedParams& p, const std::string& name,
                        const std::string& description, bool with_effects);

// Writes everything into dir (created if needed). Throws std::runtime_error on I/O failure.
void write_report(const SysidResult& r, const std::string& dir, const ReportOptions& o = {});

}  // namespace aero::sysid
