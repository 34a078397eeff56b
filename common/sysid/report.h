#pragma once
// Output of an identification (design time): in DIR
//   report.json, report.md   what was found, why, and how well each model predicts each record
//   identified.pbtxt         the identified model (a PlantConfig: body and parts)
//   model.pbtxt              the final one: the identified model, or the model as given when the
//                            identified one predicts the held-out parts worse (report.md says)
//   design_model.pbtxt       the final model's linear design model (for LQR and MPC)
//   fit.png                  measured angles against the final model's free runs
// A number that cannot be computed is null / "n/a".
#include <string>
#include <vector>

#include "aero/config/sysid_report.pb.h"
#include "aero/sysid/identify.h"

namespace aero::sysid {

// report.json's message; its schema is common/config/sysid_report.proto.
report::SysidReport report_message(const SysidResult& r, const std::string& command_line);
std::string report_json(const SysidResult& r, const std::string& command_line);
std::string report_markdown(const SysidResult& r, const std::string& command_line);

struct ReportOptions {
  bool plots = true;
};

// Writes every file into dir (created if needed); refuses to write over an input (before any
// is written). Throws std::runtime_error on I/O failure.
void write_report(const SysidResult& r, const std::vector<Record>& records, const std::string& dir,
                  const std::string& command_line, const ReportOptions& options = {});

}  // namespace aero::sysid
