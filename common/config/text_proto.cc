#include "aero/config/text_proto.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace aero::config {
namespace {

class Collector final : public google::protobuf::io::ErrorCollector {
 public:
  explicit Collector(std::string path) : path_(std::move(path)) {}
  void AddError(int line, google::protobuf::io::ColumnNumber column,
                const std::string& message) override {
    if (first_.empty()) {
      first_ = path_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " +
               message;
    }
  }
  void AddWarning(int, google::protobuf::io::ColumnNumber, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string path_;
  std::string first_;
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream ss(s);
  std::string part;
  while (std::getline(ss, part, sep)) parts.push_back(part);
  return parts;
}

}  // namespace

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TextProtoFile::TextProtoFile(const std::string& path, google::protobuf::Message* message)
    : TextProtoFile(path, read_file(path), message) {}

TextProtoFile::TextProtoFile(const std::string& path, const std::string& text,
                             google::protobuf::Message* message)
    : path_(path),
      message_(message),
      tree_(std::make_unique<google::protobuf::TextFormat::ParseInfoTree>()) {
  Collector collector(path);
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&collector);
  parser.WriteLocationsTo(tree_.get());
  if (!parser.ParseFromString(text, message)) {
    throw ConfigError(collector.first().empty() ? path + ": cannot parse" : collector.first());
  }
}

std::string TextProtoFile::where(const std::string& field_path) const {
  const google::protobuf::Message* msg = message_;
  const google::protobuf::TextFormat::ParseInfoTree* tree = tree_.get();
  int line = -1;
  for (std::string name : split(field_path, '.')) {
    if (msg == nullptr || tree == nullptr) break;
    // "effects[3]": the fourth entry of a repeated field (without an index: the first).
    int index = 0;
    if (const auto open = name.find('['); open != std::string::npos) {
      index = std::atoi(name.c_str() + open + 1);
      name = name.substr(0, open);
    }
    const auto* field = msg->GetDescriptor()->FindFieldByName(name);
    if (field == nullptr) break;
    const auto* reflection = msg->GetReflection();
    if (field->is_repeated() && index >= reflection->FieldSize(*msg, field)) break;
    if (!field->is_repeated()) index = -1;
    auto loc = tree->GetLocation(field, index);
    // "[a, b, c]" is one location for all its values: the closest one before the index.
    for (int j = index - 1; loc.line < 0 && j >= 0; --j) loc = tree->GetLocation(field, j);
    if (loc.line < 0) break;
    line = loc.line;
    if (field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE) break;
    if (field->is_map()) break;  // a map entry's line is the closest we keep
    tree = tree->GetTreeForNested(field, index);
    msg = field->is_repeated() ? &reflection->GetRepeatedMessage(*msg, field, index)
                               : &reflection->GetMessage(*msg, field);
  }
  return line >= 0 ? path_ + ":" + std::to_string(line + 1) : path_;
}

void TextProtoFile::fail(const std::string& field_path, const std::string& what) const {
  throw ConfigError(where(field_path) + ": field '" + field_path + "' " + what);
}

}  // namespace aero::config
