#pragma once
// Every JSON the programs print or write, by name, and the message that is its schema: the one
// list of published outputs (docs/DESIGN.md, "One output kit"). The .proto of each message is
// its schema; aero_json_check reads a file against it.
#include <google/protobuf/message.h>

#include <string>
#include <vector>

namespace aero::report {

struct OutputSchema {
  std::string name;  // "summary"
  std::string what;  // "DIR/summary.json of a run (aero_recorder)"
  const google::protobuf::Message* prototype;
};

const std::vector<OutputSchema>& output_schemas();

// The schema called name (or by its message's full name, "aero.report.Summary"); nullptr when
// there is none.
const OutputSchema* find_output_schema(const std::string& name);

}  // namespace aero::report
