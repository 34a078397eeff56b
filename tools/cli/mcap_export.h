#pragma once
// A run log as an MCAP file (common/log/mcap_writer.h), for Foxglove and the field's tools.
//
// Its channels, schemas and times are the loop's, as the live Foxglove server has them
// (common/log/loop_channels.h): one channel per topic and per controller for aero/command,
// the CDR bytes of each sample with idl/aero.idl as the omgidl schema, plant time as log time.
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
