#include "aero/config/rules.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace aero::config {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

std::string number(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.10g", v);
  return s;
}

bool is_floating(const FieldDescriptor& f) {
  return f.cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE ||
         f.cpp_type() == FieldDescriptor::CPPTYPE_FLOAT;
}

double numeric(const Message& m, const FieldDescriptor& f, int index) {
  const Reflection* r = m.GetReflection();
  const bool rep = f.is_repeated();
  switch (f.cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      return rep ? r->GetRepeatedDouble(m, &f, index) : r->GetDouble(m, &f);
    case FieldDescriptor::CPPTYPE_FLOAT:
      return rep ? r->GetRepeatedFloat(m, &f, index) : r->GetFloat(m, &f);
    case FieldDescriptor::CPPTYPE_INT32:
      return rep ? r->GetRepeatedInt32(m, &f, index) : r->GetInt32(m, &f);
    case FieldDescriptor::CPPTYPE_UINT32:
      return rep ? r->GetRepeatedUInt32(m, &f, index) : r->GetUInt32(m, &f);
    case FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(rep ? r->GetRepeatedInt64(m, &f, index) : r->GetInt64(m, &f));
    case FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(rep ? r->GetRepeatedUInt64(m, &f, index) : r->GetUInt64(m, &f));
    default:
      return 0.0;
  }
}

// "in [0, 24]", "> 0", "one of -1, 1": what the rule allows, for the refusal.
std::string allowed_text(const Rule& rule) {
  if (rule.allowed_size() > 0) {
    std::string s = "one of ";
    for (int i = 0; i < rule.allowed_size(); ++i) s += (i ? ", " : "") + number(rule.allowed(i));
    return s;
  }
  if (rule.has_min() && rule.has_max()) {
    return std::string("in ") + (rule.min_open() ? "(" : "[") + number(rule.min()) + ", " +
           number(rule.max()) + (rule.max_open() ? ")" : "]");
  }
  if (rule.has_min()) return (rule.min_open() ? "> " : ">= ") + number(rule.min());
  return (rule.max_open() ? "< " : "<= ") + number(rule.max());
}

std::string because(const Rule& rule) { return rule.why().empty() ? "" : " (" + rule.why() + ")"; }

void check_number(const TextProtoFile& file, const std::string& path, const Rule* rule,
                  bool floating, double v) {
  if (floating && !std::isfinite(v)) file.fail(path, "is not finite");
  if (rule == nullptr) return;
  bool ok = true;
  if (rule->allowed_size() > 0) {
    ok = std::find(rule->allowed().begin(), rule->allowed().end(), v) != rule->allowed().end();
  }
  if (rule->has_min()) ok = ok && (rule->min_open() ? v > rule->min() : v >= rule->min());
  if (rule->has_max()) ok = ok && (rule->max_open() ? v < rule->max() : v <= rule->max());
  if (!ok) file.fail(path, "is " + number(v) + "; must be " + allowed_text(*rule) + because(*rule));
}

void check_string(const TextProtoFile& file, const std::string& path, const Rule* rule,
                  const std::string& s) {
  if (rule == nullptr) return;
  if (rule->non_empty() && s.empty()) file.fail(path, "is empty" + because(*rule));
  if (rule->one_of_size() > 0 &&
      std::find(rule->one_of().begin(), rule->one_of().end(), s) == rule->one_of().end()) {
    std::string list;
    for (const auto& o : rule->one_of()) list += (list.empty() ? "" : ", ") + o;
    file.fail(path, "is '" + s + "'; must be one of: " + list);
  }
  if (rule->has_max_length() && s.size() > rule->max_length()) {
    file.fail(path, "has " + std::to_string(s.size()) + " characters; at most " +
                        std::to_string(rule->max_length()) + because(*rule));
  }
}

bool bounds_number(const Rule* rule) {
  return rule != nullptr && (rule->has_min() || rule->has_max() || rule->allowed_size() > 0);
}

void check_message(const TextProtoFile& file, const Message& m, const std::string& prefix);

// One value of a field (index: of a repeated field; -1 for a singular one).
void check_value(const TextProtoFile& file, const Message& m, const FieldDescriptor& f, int index,
                 const std::string& path, const Rule* rule) {
  const Reflection* r = m.GetReflection();
  switch (f.cpp_type()) {
    case FieldDescriptor::CPPTYPE_MESSAGE: {
      const Message& sub = index >= 0 ? r->GetRepeatedMessage(m, &f, index) : r->GetMessage(m, &f);
      // A Quantity's bounds are its value's.
      const FieldDescriptor* value = sub.GetDescriptor()->FindFieldByName("value");
      if (bounds_number(rule) && value != nullptr && is_floating(*value)) {
        if (!sub.GetReflection()->HasField(sub, value)) {
          file.fail(path + ".value", "is missing");
        }
        check_number(file, path + ".value", rule, true, numeric(sub, *value, -1));
      }
      check_message(file, sub, path + ".");
      return;
    }
    case FieldDescriptor::CPPTYPE_STRING:
      check_string(file, path, rule,
                   index >= 0 ? r->GetRepeatedString(m, &f, index) : r->GetString(m, &f));
      return;
    case FieldDescriptor::CPPTYPE_BOOL:
    case FieldDescriptor::CPPTYPE_ENUM:
      return;
    default:
      check_number(file, path, rule, is_floating(f), numeric(m, f, index));
  }
}

void check_field(const TextProtoFile& file, const Message& m, const FieldDescriptor& f,
                 const std::string& path) {
  const Reflection* r = m.GetReflection();
  const Rule* rule = rule_of(f);
  // A map's entries are checked by what reads them (the model's parts: common/model/parts.h).
  if (f.is_map()) return;
  if (f.is_repeated()) {
    const int n = r->FieldSize(m, &f);
    if (rule != nullptr && rule->required() && n == 0) file.fail(path, "is missing");
    if (rule != nullptr && rule->sizes_size() > 0 &&
        std::find(rule->sizes().begin(), rule->sizes().end(), static_cast<unsigned>(n)) ==
            rule->sizes().end()) {
      std::string list;
      for (const unsigned s : rule->sizes())
        list += (list.empty() ? "" : " or ") + std::to_string(s);
      file.fail(path, "has " + std::to_string(n) + " values; must have " + list + because(*rule));
    }
    for (int i = 0; i < n; ++i)
      check_value(file, m, f, i, path + "[" + std::to_string(i) + "]", rule);
    return;
  }
  if (!r->HasField(m, &f)) {
    if (rule != nullptr && rule->required()) file.fail(path, "is missing");
    return;
  }
  check_value(file, m, f, -1, path, rule);
}

void check_message(const TextProtoFile& file, const Message& m, const std::string& prefix) {
  const auto* d = m.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor& f = *d->field(i);
    check_field(file, m, f, prefix + f.name());
  }
}

}  // namespace

const Rule* rule_of(const FieldDescriptor& field) {
  if (!field.options().HasExtension(rule)) return nullptr;
  return &field.options().GetExtension(rule);
}

bool needs_rule(const FieldDescriptor& field) {
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_BOOL:
    case FieldDescriptor::CPPTYPE_ENUM:
    case FieldDescriptor::CPPTYPE_MESSAGE:
      return false;
    default:
      return true;
  }
}

void check_rules(const TextProtoFile& file, const Message& message) {
  check_message(file, message, "");
}

}  // namespace aero::config
