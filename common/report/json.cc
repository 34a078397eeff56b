#include "aero/report/json.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/stubs/strutil.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/wrappers.pb.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

namespace aero::report {
namespace {

namespace pb = google::protobuf;
using FD = pb::FieldDescriptor;

// json_util's own escaping (quotes, backslash, control characters, '<' '>' and U+2028 as \u):
// a string is printed as the JSON of a google.protobuf.StringValue, which is the bare string.
std::string json_string(const std::string& s) {
  pb::StringValue v;
  v.set_value(s);
  std::string out;
  if (!pb::util::MessageToJsonString(v, &out).ok()) {
    throw std::runtime_error("to_json: a string that is not UTF-8");
  }
  return out;
}

template <class T>
std::string real(T v) {
  if (!std::isfinite(v)) return "null";
  return sizeof(T) == sizeof(float) ? pb::SimpleFtoa(static_cast<float>(v))
                                    : pb::SimpleDtoa(static_cast<double>(v));
}

class Writer {
 public:
  explicit Writer(JsonLayout layout) : pretty_(layout == JsonLayout::kPretty) {}

  void message(const pb::Message& m) {
    const pb::Descriptor* d = m.GetDescriptor();
    const pb::Reflection* r = m.GetReflection();
    open('{');
    bool any = false;
    for (int i = 0; i < d->field_count(); ++i) {
      const FD* f = d->field(i);
      // A member of a real oneof that is not the one set is left out; everything else is
      // written, unset fields with presence as null.
      const pb::OneofDescriptor* o = f->real_containing_oneof();
      if (o && r->GetOneofFieldDescriptor(m, o) != f) continue;
      item(any);
      out_ += json_string(f->name());
      out_ += pretty_ ? ": " : ":";
      field(m, r, f);
    }
    close('}', any);
  }

  std::string take() { return std::move(out_); }

 private:
  void open(char c) {
    out_ += c;
    ++depth_;
  }
  void close(char c, bool any) {
    --depth_;
    if (any) newline();
    out_ += c;
  }
  void item(bool& any) {
    if (any) out_ += ',';
    any = true;
    newline();
  }
  void newline() {
    if (!pretty_) return;
    out_ += '\n';
    out_.append(static_cast<std::size_t>(depth_), ' ');
  }

  void field(const pb::Message& m, const pb::Reflection* r, const FD* f) {
    if (f->is_map()) return map(m, r, f);
    if (f->is_repeated()) {
      const int n = r->FieldSize(m, f);
      open('[');
      bool any = false;
      for (int k = 0; k < n; ++k) {
        item(any);
        value(m, r, f, k);
      }
      return close(']', any);
    }
    if (f->has_presence() && !r->HasField(m, f)) {
      out_ += "null";
      return;
    }
    value(m, r, f, -1);
  }

  // A map as an object, its entries by key (a map's own order is its hash table's).
  void map(const pb::Message& m, const pb::Reflection* r, const FD* f) {
    const FD* key = f->message_type()->map_key();
    const FD* val = f->message_type()->map_value();
    std::vector<std::pair<std::string, const pb::Message*>> entries;
    for (int k = 0; k < r->FieldSize(m, f); ++k) {
      const pb::Message& e = r->GetRepeatedMessage(m, f, k);
      const pb::Reflection* er = e.GetReflection();
      std::string name;
      if (key->cpp_type() == FD::CPPTYPE_STRING) {
        name = er->GetString(e, key);
      } else {
        Writer w(JsonLayout::kCompact);
        w.value(e, er, key, -1);
        name = w.take();
        if (key->cpp_type() == FD::CPPTYPE_BOOL) name = name == "true" ? "true" : "false";
      }
      entries.emplace_back(name, &e);
    }
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    open('{');
    bool any = false;
    for (const auto& [name, e] : entries) {
      item(any);
      out_ += json_string(name);
      out_ += pretty_ ? ": " : ":";
      value(*e, e->GetReflection(), val, -1);
    }
    close('}', any);
  }

  // One value of f: the singular one (k < 0) or the k-th of a repeated field.
  void value(const pb::Message& m, const pb::Reflection* r, const FD* f, int k) {
    const bool rep = k >= 0;
    switch (f->cpp_type()) {
      case FD::CPPTYPE_INT32:
        out_ += std::to_string(rep ? r->GetRepeatedInt32(m, f, k) : r->GetInt32(m, f));
        break;
      case FD::CPPTYPE_INT64:
        out_ += std::to_string(rep ? r->GetRepeatedInt64(m, f, k) : r->GetInt64(m, f));
        break;
      case FD::CPPTYPE_UINT32:
        out_ += std::to_string(rep ? r->GetRepeatedUInt32(m, f, k) : r->GetUInt32(m, f));
        break;
      case FD::CPPTYPE_UINT64:
        out_ += std::to_string(rep ? r->GetRepeatedUInt64(m, f, k) : r->GetUInt64(m, f));
        break;
      case FD::CPPTYPE_DOUBLE:
        out_ += real(rep ? r->GetRepeatedDouble(m, f, k) : r->GetDouble(m, f));
        break;
      case FD::CPPTYPE_FLOAT:
        out_ += real(rep ? r->GetRepeatedFloat(m, f, k) : r->GetFloat(m, f));
        break;
      case FD::CPPTYPE_BOOL:
        out_ += (rep ? r->GetRepeatedBool(m, f, k) : r->GetBool(m, f)) ? "true" : "false";
        break;
      case FD::CPPTYPE_ENUM: {
        const pb::EnumValueDescriptor* e = rep ? r->GetRepeatedEnum(m, f, k) : r->GetEnum(m, f);
        out_ += json_string(e->name());
        break;
      }
      case FD::CPPTYPE_STRING: {
        const std::string s = rep ? r->GetRepeatedString(m, f, k) : r->GetString(m, f);
        if (f->type() == FD::TYPE_BYTES) {
          std::string b64;
          pb::Base64Escape(s, &b64);
          out_ += json_string(b64);
        } else {
          out_ += json_string(s);
        }
        break;
      }
      case FD::CPPTYPE_MESSAGE:
        message(rep ? r->GetRepeatedMessage(m, f, k) : r->GetMessage(m, f));
        break;
    }
  }

  bool pretty_;
  int depth_ = 0;
  std::string out_;
};

// The schema check of parse_strict, on the parsed tree. It also turns a null where the writer
// put a non-finite number without presence into "NaN", json_util's spelling, so that the
// message read back holds NaN rather than 0.
class Checker {
 public:
  void message(nlohmann::json& j, const pb::Descriptor* d, const std::string& at) {
    if (!j.is_object()) fail(at, "an object", j);
    for (auto& [key, v] : j.items()) {
      const FD* f = d->FindFieldByName(key);
      if (!f) throw JsonSchemaError(join(at, key) + ": no such field in " + d->full_name());
      field(v, f, join(at, key));
    }
  }

 private:
  static std::string join(const std::string& at, const std::string& key) {
    return at.empty() ? key : at + "." + key;
  }
  [[noreturn]] static void fail(const std::string& at, const char* want, const nlohmann::json& j) {
    throw JsonSchemaError((at.empty() ? std::string("the top") : at) + ": " + want + ", got " +
                          j.type_name() + " " + j.dump().substr(0, 40));
  }
  static bool real(const FD* f) {
    return f->cpp_type() == FD::CPPTYPE_DOUBLE || f->cpp_type() == FD::CPPTYPE_FLOAT;
  }

  void field(nlohmann::json& v, const FD* f, const std::string& at) {
    if (f->is_map()) {
      if (!v.is_object()) fail(at, "an object (a map)", v);
      const FD* val = f->message_type()->map_value();
      for (auto& [key, e] : v.items()) one(e, val, at + "." + key);
      return;
    }
    if (f->is_repeated()) {
      if (!v.is_array()) fail(at, "an array", v);
      for (std::size_t k = 0; k < v.size(); ++k) one(v[k], f, at + "[" + std::to_string(k) + "]");
      return;
    }
    if (v.is_null() && f->has_presence()) return;  // not set
    one(v, f, at);
  }

  void one(nlohmann::json& v, const FD* f, const std::string& at) {
    if (v.is_null() && real(f)) {
      v = "NaN";
      return;
    }
    switch (f->cpp_type()) {
      case FD::CPPTYPE_INT32:
      case FD::CPPTYPE_INT64:
        if (!v.is_number_integer()) fail(at, "an integer", v);
        break;
      case FD::CPPTYPE_UINT32:
      case FD::CPPTYPE_UINT64:
        if (!v.is_number_unsigned()) fail(at, "a non-negative integer", v);
        break;
      case FD::CPPTYPE_DOUBLE:
      case FD::CPPTYPE_FLOAT:
        if (!v.is_number()) fail(at, "a number or null", v);
        break;
      case FD::CPPTYPE_BOOL:
        if (!v.is_boolean()) fail(at, "true or false", v);
        break;
      case FD::CPPTYPE_ENUM:
        if (!v.is_string() || !f->enum_type()->FindValueByName(v.get<std::string>())) {
          fail(at, ("one of the names of " + f->enum_type()->full_name()).c_str(), v);
        }
        break;
      case FD::CPPTYPE_STRING:
        if (!v.is_string()) fail(at, "a string", v);
        break;
      case FD::CPPTYPE_MESSAGE:
        message(v, f->message_type(), at);
        break;
    }
  }
};

}  // namespace

std::string to_json(const google::protobuf::Message& message, JsonLayout layout) {
  Writer w(layout);
  w.message(message);
  return w.take();
}

void write_json(const std::string& path, const google::protobuf::Message& message) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << to_json(message) << '\n';
  f.close();
  if (!f) throw std::runtime_error("cannot write " + path);
}

void parse_strict(const std::string& text, google::protobuf::Message* message) {
  nlohmann::json tree = nlohmann::json::parse(text, nullptr, false);
  if (tree.is_discarded()) throw JsonSchemaError("not JSON");
  Checker().message(tree, message->GetDescriptor(), "");
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  message->Clear();
  const auto status = google::protobuf::util::JsonStringToMessage(tree.dump(), message, options);
  if (!status.ok()) throw JsonSchemaError(std::string(status.message()));
}

void parse_strict_file(const std::string& path, google::protobuf::Message* message) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw JsonSchemaError(path + ": cannot read");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  try {
    parse_strict(text, message);
  } catch (const JsonSchemaError& e) {
    throw JsonSchemaError(path + ": " + e.what());
  }
}

}  // namespace aero::report
