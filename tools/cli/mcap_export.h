#pragma once
// A run log as an MCAP file (common/log/mcap_writer.h), for Foxglove and the field's tools.
//
// One channel per topic, and per controller for aero/command ("aero/command/lqr"): each
// sample's CDR bytes as they were on the wire (message encoding "cdr"), with the schema of its
// type from idl/aero.idl (schema encoding "omgidl", name "aero::msg::Sensors", ...). Log and
// publish time: the plant time of the sample (t_ns; k × period for commands and status, which
// carry none; the step's start for a setpoint), so the timeline is the run's, from 0.
#include <cstdint>
#include <string>

namespace aero {

struct McapExport {
  std::uint64_t messages = 0;
  std::uint64_t channels = 0;
  bool truncated = false;  // the run log ended inside a record
};

// Throws std::runtime_error naming the file when the log cannot be read or the MCAP written.
McapExport export_mcap(const std::string& log_path, const std::string& mcap_path);

}  // namespace aero
