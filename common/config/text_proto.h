#pragma once
// Loading of Protobuf text-format configuration with errors that name file, line and field.
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace aero::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A parsed file with the locations of its fields, for validation messages.
class TextProtoFile {
 public:
  // Parses `path` into `message`. Throws ConfigError "path:line:column: what" on a missing
  // file, a syntax error or an unknown field.
  TextProtoFile(const std::string& path, google::protobuf::Message* message);
  // The same for text that is not (yet) a file; `path` names it in messages.
  TextProtoFile(const std::string& path, const std::string& text,
                google::protobuf::Message* message);

  const std::string& path() const { return path_; }

  // "path:line" of a dotted field path such as "nonlinear.j_p_kg_m2.value" (or of the
  // closest enclosing field that is present), for messages about values.
  std::string where(const std::string& field_path) const;

  // Throws ConfigError "path:line: field 'field_path' <what>".
  [[noreturn]] void fail(const std::string& field_path, const std::string& what) const;

 private:
  std::string path_;
  const google::protobuf::Message* message_;
  std::unique_ptr<google::protobuf::TextFormat::ParseInfoTree> tree_;
};

// Reads a whole file; throws ConfigError naming it when it cannot be read.
std::string read_file(const std::string& path);

}  // namespace aero::config
