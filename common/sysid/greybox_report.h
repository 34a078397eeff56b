#pragma once
// Output of a grey-box identification (design time): DIR/report.json, DIR/report.md and
// DIR/model.pbtxt (a PlantConfig: nonlinear block + effects; `tools/aero predict` and
// sysid::load_greybox read it). A number that cannot be computed is null / "n/a".
#include <string>

#include "aero/sysid/greybox_identify.h"

namespace aero::sysid {

std::string greybox_json(const GreyResult& r, const std::string& command_line);
std::string greybox_markdown(const GreyResult& r, const std::string& command_line);
// Writes the three files into dir (created if needed); refuses to write over an input.
// Throws std::runtime_error on I/O failure.
void write_greybox_report(const GreyResult& r, const std::vector<Record>& records,
                          const std::string& dir, const std::string& command_line);

}  // namespace aero::sysid
