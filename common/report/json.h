#pragma once
// One way to write and read JSON: every JSON a program prints or writes is a protobuf message,
// and its .proto is the published schema of that output (docs/DESIGN.md, "One output kit").
//
// to_json writes any message by reflection, in protobuf's own JSON mapping (field names as in
// the .proto, maps as objects, enums by name, strings escaped by json_util) with three
// differences that a script reading the file needs:
//   - every integer is a JSON number, 64-bit ones too (json_util quotes them: "steps": "40000");
//   - a double or float that is NaN or infinite is null (json_util: "NaN"): a number that could
//     not be computed is null, never a string;
//   - a field with presence (proto3 `optional`, a message) that is not set is null, so every
//     field of the schema is in the output and a reader tells "not computed" from "absent".
// Fields come in the order of the .proto, map entries by key: the same message gives the same
// bytes. Pretty output has json_util's layout (one space per level, "key": value).
//
// parse_strict reads a JSON text into its message and refuses what the schema does not allow:
// an unknown field, a value of the wrong JSON type (a number written as a string, "nan"), a
// malformed text. It is how a test checks a real output against its schema.
#include <google/protobuf/message.h>

#include <stdexcept>
#include <string>

namespace aero::report {

enum class JsonLayout { kPretty, kCompact };

std::string to_json(const google::protobuf::Message& message,
                    JsonLayout layout = JsonLayout::kPretty);

// to_json and a newline, into path (created or replaced). Throws std::runtime_error when it
// cannot be written.
void write_json(const std::string& path, const google::protobuf::Message& message);

struct JsonSchemaError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Fills message from text; throws JsonSchemaError naming the first field that breaks the schema
// ("controllers.cascade.pi: a number, got a string").
void parse_strict(const std::string& text, google::protobuf::Message* message);

// parse_strict of a file; the error names the file.
void parse_strict_file(const std::string& path, google::protobuf::Message* message);

}  // namespace aero::report
