// aero_json_check: reads JSON files against their published schema (the output kit's strict
// reader): an unknown field, a number written as a string, a malformed text is refused.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "aero/cli/args.h"
#include "aero/report/json.h"
#include "aero/report/schemas.h"

int main(int argc, char** argv) {
  std::string names;
  for (const auto& s : aero::report::output_schemas()) {
    names += "\n  " + s.name + " (" + s.prototype->GetDescriptor()->full_name() + "): " + s.what;
  }
  const aero::cli::Args args(
      argc, argv, "aero_json_check",
      "Reads each FILE against SCHEMA, the message that is its published schema "
      "(common/config/*.proto), and says for each whether it holds. Schemas:" +
          names,
      {},
      {{"SCHEMA", "a schema's name, or its message's full name"},
       {"FILE", "a JSON file (more may follow)", true, true}},
      "Exit status: 0 every file holds, 1 one does not (the first field that breaks the schema "
      "is named), 2 a bad command line.");
  const aero::report::OutputSchema* schema =
      aero::report::find_output_schema(args.positional("SCHEMA"));
  if (!schema) args.fail("no schema '" + args.positional("SCHEMA") + "'");
  std::vector<std::string> files = {args.positional("FILE")};
  for (const std::string& f : args.rest()) files.push_back(f);
  int rc = 0;
  for (const std::string& file : files) {
    std::unique_ptr<google::protobuf::Message> message(schema->prototype->New());
    try {
      aero::report::parse_strict_file(file, message.get());
      std::cout << file << ": holds to " << schema->name << "\n";
    } catch (const aero::report::JsonSchemaError& e) {
      std::cerr << "aero_json_check: " << e.what() << "\n";
      rc = 1;
    }
  }
  return rc;
}
