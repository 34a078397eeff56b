// Every field of every config schema against its rule (common/config/rules.proto): each number
// and string has one, every shipped config keeps them, and each rule refuses a value past it
// through the real loader, naming file, line and field.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <regex>

#include "aero/config/aero_config.pb.h"
#include "aero/config/controller_loader.h"
#include "aero/config/estimation.pb.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/hil.pb.h"
#include "aero/config/plant_loader.h"
#include "aero/config/rules.h"
#include "aero/config/run_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/model/rig.h"
#include "aero/model/types.h"
#include "hil_config.h"

namespace aero::config {
namespace {

namespace fs = std::filesystem;
using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

const std::string kConfigDir = AERO_CONFIG_DIR;

struct Schema {
  const Descriptor* type;
  std::string kind;  // the folder of deploy/config
  std::function<void(const std::string&)> load;
};

std::vector<Schema> schemas() {
  return {
      {PlantConfig::descriptor(), "plant", [](const std::string& p) { load_plant(p); }},
      {SensorParams::descriptor(), "sensors", [](const std::string& p) { load_sensors(p); }},
      {ScenarioConfig::descriptor(), "scenarios", [](const std::string& p) { load_scenario(p); }},
      {ControllerConfig::descriptor(), "controllers",
       [](const std::string& p) { make_controller(load_controller_config(p), kConfigDir); }},
      {EstimatorConfig::descriptor(), "estimators",
       [](const std::string& p) { load_estimator_config(p, kConfigDir); }},
      {HilConfig::descriptor(), "hil", [](const std::string& p) { hil::load_hil_config(p); }},
      {RunConfig::descriptor(), "runs", [](const std::string& p) { load_run(p, {}, kConfigDir); }},
  };
}

std::vector<std::string> shipped(const std::string& kind) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(kConfigDir + "/" + kind)) {
    if (e.path().extension() == ".pbtxt") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// A field reached from the schema's root: the fields on the way (repeated ones at entry 0).
struct Leaf {
  std::vector<const FieldDescriptor*> path;
  const FieldDescriptor& field() const { return *path.back(); }
  std::string name() const {
    std::string s;
    for (const FieldDescriptor* f : path) {
      if (!s.empty()) s += ".";
      s += f->name();
      if (f->is_repeated() && f != path.back()) s += "[0]";
    }
    return s;
  }
};

bool is_quantity(const FieldDescriptor& f) { return f.message_type() == Quantity::descriptor(); }

// Every field of the schema, blocks and their fields; a Quantity is one leaf (its rule is
// its value's), a map is read by what it configures (the model's parts).
void walk(const Descriptor* d, std::vector<const FieldDescriptor*> path, std::vector<Leaf>& out) {
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->is_map()) continue;
    auto p = path;
    p.push_back(f);
    out.push_back({p});
    if (f->message_type() != nullptr && !is_quantity(*f)) walk(f->message_type(), p, out);
  }
}

std::vector<Leaf> leaves(const Descriptor* root) {
  std::vector<Leaf> out;
  walk(root, {}, out);
  return out;
}

TEST(ConfigRules, EveryNumberAndStringOfEveryConfigSchemaHasARule) {
  int fields = 0;
  for (const Schema& s : schemas()) {
    for (const Leaf& l : leaves(s.type)) {
      const FieldDescriptor& f = l.field();
      if (!needs_rule(f)) continue;
      ++fields;
      EXPECT_NE(rule_of(f), nullptr)
          << s.type->name() << "." << l.name() << " (" << f.containing_type()->name() << "."
          << f.name() << ") has no (rule)";
    }
  }
  EXPECT_GT(fields, 150);
}

// The rig's own limits are the rules' (common/model/rig.h is where the rest of the code
// takes them from).
TEST(ConfigRules, VoltageAndPitchBoundsAreTheRigs) {
  int voltages = 0, pitches = 0;
  for (const Schema& s : schemas()) {
    for (const Leaf& l : leaves(s.type)) {
      const Rule* r = rule_of(l.field());
      const std::string& n = l.field().name();
      if (r == nullptr) continue;
      const auto ends = [&n](const std::string& tail) {
        return n.size() >= tail.size() && n.compare(n.size() - tail.size(), tail.size(), tail) == 0;
      };
      if (ends("voltage_limit_v")) {
        ++voltages;
        EXPECT_EQ(r->max(), rig::kMotorVoltageLimit_v) << l.name();
      }
      if (ends("pitch_deg")) {
        ++pitches;
        EXPECT_NEAR(r->max(), rad_to_deg(rig::kPitchStop_rad), 1e-9) << l.name();
        // A pitch angle, either side; a bound on |pitch| from 0.
        const double min = n.rfind("max_abs_", 0) == 0 ? 0.0 : -rad_to_deg(rig::kPitchStop_rad);
        EXPECT_NEAR(r->min(), min, 1e-9) << l.name();
      }
    }
  }
  EXPECT_GE(voltages, 5);
  EXPECT_GE(pitches, 2);
}

TEST(ConfigRules, EveryShippedConfigLoads) {
  for (const Schema& s : schemas()) {
    for (const std::string& f : shipped(s.kind)) {
      EXPECT_NO_THROW(s.load(f)) << f;
    }
  }
}

// --- one value past each rule, through the loader -----------------------------------------

bool is_integer(const FieldDescriptor& f) {
  switch (f.cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_UINT32:
    case FieldDescriptor::CPPTYPE_INT64:
    case FieldDescriptor::CPPTYPE_UINT64:
      return true;
    default:
      return false;
  }
}

bool is_unsigned(const FieldDescriptor& f) {
  return f.cpp_type() == FieldDescriptor::CPPTYPE_UINT32 ||
         f.cpp_type() == FieldDescriptor::CPPTYPE_UINT64;
}

double type_max(const FieldDescriptor& f) {
  switch (f.cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
      return std::numeric_limits<std::int32_t>::max();
    case FieldDescriptor::CPPTYPE_UINT32:
      return std::numeric_limits<std::uint32_t>::max();
    default:
      return 1e300;
  }
}

// Sets a number (element 0 of a repeated field, added if none) of message `m`.
void set_number(Message& m, const FieldDescriptor& f, double v) {
  const Reflection* r = m.GetReflection();
  if (f.is_repeated() && r->FieldSize(m, &f) == 0) {
    switch (f.cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE:
        r->AddDouble(&m, &f, 0);
        break;
      case FieldDescriptor::CPPTYPE_FLOAT:
        r->AddFloat(&m, &f, 0);
        break;
      case FieldDescriptor::CPPTYPE_INT32:
        r->AddInt32(&m, &f, 0);
        break;
      case FieldDescriptor::CPPTYPE_UINT32:
        r->AddUInt32(&m, &f, 0);
        break;
      case FieldDescriptor::CPPTYPE_INT64:
        r->AddInt64(&m, &f, 0);
        break;
      case FieldDescriptor::CPPTYPE_UINT64:
        r->AddUInt64(&m, &f, 0);
        break;
      default:
        break;
    }
  }
  // A count its rule takes: the other values as the first.
  const Rule* rule = rule_of(f);
  if (f.is_repeated() && rule != nullptr && rule->sizes_size() > 0) {
    unsigned n = 0;
    for (const unsigned k : rule->sizes()) n = std::max(n, k);
    while (static_cast<unsigned>(r->FieldSize(m, &f)) < n) {
      if (f.cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) r->AddDouble(&m, &f, 0);
      if (f.cpp_type() == FieldDescriptor::CPPTYPE_UINT32) r->AddUInt32(&m, &f, 1);
    }
  }
  const bool rep = f.is_repeated();
  switch (f.cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      rep ? r->SetRepeatedDouble(&m, &f, 0, v) : r->SetDouble(&m, &f, v);
      break;
    case FieldDescriptor::CPPTYPE_FLOAT:
      rep ? r->SetRepeatedFloat(&m, &f, 0, static_cast<float>(v))
          : r->SetFloat(&m, &f, static_cast<float>(v));
      break;
    case FieldDescriptor::CPPTYPE_INT32:
      rep ? r->SetRepeatedInt32(&m, &f, 0, static_cast<std::int32_t>(v))
          : r->SetInt32(&m, &f, static_cast<std::int32_t>(v));
      break;
    case FieldDescriptor::CPPTYPE_UINT32:
      rep ? r->SetRepeatedUInt32(&m, &f, 0, static_cast<std::uint32_t>(v))
          : r->SetUInt32(&m, &f, static_cast<std::uint32_t>(v));
      break;
    case FieldDescriptor::CPPTYPE_INT64:
      rep ? r->SetRepeatedInt64(&m, &f, 0, static_cast<std::int64_t>(v))
          : r->SetInt64(&m, &f, static_cast<std::int64_t>(v));
      break;
    case FieldDescriptor::CPPTYPE_UINT64:
      rep ? r->SetRepeatedUInt64(&m, &f, 0, static_cast<std::uint64_t>(v))
          : r->SetUInt64(&m, &f, static_cast<std::uint64_t>(v));
      break;
    default:
      break;
  }
}

void set_string(Message& m, const FieldDescriptor& f, const std::string& v) {
  const Reflection* r = m.GetReflection();
  if (f.is_repeated()) {
    if (r->FieldSize(m, &f) == 0) r->AddString(&m, &f, v);
    r->SetRepeatedString(&m, &f, 0, v);
  } else {
    r->SetString(&m, &f, v);
  }
}

// A value the rule takes (for blocks a test has to add).
double valid_number(const FieldDescriptor& f, const Rule& r) {
  if (r.allowed_size() > 0) return r.allowed(0);
  if (r.has_min() && r.has_max()) {
    const double mid = 0.5 * (r.min() + r.max());
    return is_integer(f) ? std::ceil(mid) : mid;
  }
  if (r.has_min()) return r.min() + 1.0;
  if (r.has_max()) return r.max() - 1.0;
  return 0.0;
}

void fill_required(Message& m);

// The field `f` of `m` given a value its rule takes.
void set_valid(Message& m, const FieldDescriptor& f) {
  const Rule* r = rule_of(f);
  const Reflection* refl = m.GetReflection();
  if (f.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
    Message* sub = f.is_repeated() ? refl->AddMessage(&m, &f) : refl->MutableMessage(&m, &f);
    if (is_quantity(f)) {
      static_cast<Quantity*>(sub)->set_value(r ? valid_number(f, *r) : 0.0);
    } else {
      fill_required(*sub);
    }
  } else if (f.cpp_type() == FieldDescriptor::CPPTYPE_STRING) {
    set_string(m, f, r && r->one_of_size() > 0 ? r->one_of(0) : "x");
  } else if (needs_rule(f)) {
    set_number(m, f, r ? valid_number(f, *r) : 0.0);
  }
}

void fill_required(Message& m) {
  const Descriptor* d = m.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor& f = *d->field(i);
    const Rule* r = rule_of(f);
    if (r != nullptr && r->required()) set_valid(m, f);
  }
}

// The message that holds the leaf's field in `root`, made where the file has none.
Message& holder(Message& root, const Leaf& leaf) {
  Message* m = &root;
  for (std::size_t i = 0; i + 1 < leaf.path.size(); ++i) {
    const FieldDescriptor* f = leaf.path[i];
    const Reflection* r = m->GetReflection();
    if (f->is_repeated()) {
      if (r->FieldSize(*m, f) == 0) {
        Message* added = r->AddMessage(m, f);
        fill_required(*added);
      }
      m = r->MutableRepeatedMessage(m, f, 0);
    } else {
      if (!r->HasField(*m, f)) fill_required(*r->MutableMessage(m, f));
      m = r->MutableMessage(m, f);
    }
  }
  return *m;
}

bool has_holder(const Message& root, const Leaf& leaf) {
  const Message* m = &root;
  for (std::size_t i = 0; i + 1 < leaf.path.size(); ++i) {
    const FieldDescriptor* f = leaf.path[i];
    const Reflection* r = m->GetReflection();
    if (f->is_repeated() ? r->FieldSize(*m, f) == 0 : !r->HasField(*m, f)) return false;
    m = f->is_repeated() ? &r->GetRepeatedMessage(*m, f, 0) : &r->GetMessage(*m, f);
  }
  return true;
}

// One value past a rule: how to write it into the holder, and the field the refusal names.
struct Breach {
  std::string what;   // for the test's message
  std::string field;  // the path the refusal must name
  std::function<void(Message&)> apply;
};

std::vector<Breach> breaches(const Leaf& leaf) {
  const FieldDescriptor& f = leaf.field();
  const Rule* rule = rule_of(f);
  std::vector<Breach> out;
  const std::string name = leaf.name();
  if (rule == nullptr) return out;
  const FieldDescriptor* fp = &f;
  if (rule->required()) {
    out.push_back({"absent", name, [fp](Message& m) { m.GetReflection()->ClearField(&m, fp); }});
  }
  if (f.cpp_type() == FieldDescriptor::CPPTYPE_STRING) {
    if (rule->non_empty()) {
      out.push_back({"empty", name + (f.is_repeated() ? "[0]" : ""),
                     [fp](Message& m) { set_string(m, *fp, ""); }});
    }
    if (rule->one_of_size() > 0) {
      out.push_back({"not one of", name, [fp](Message& m) { set_string(m, *fp, "nope"); }});
    }
    if (rule->has_max_length()) {
      const std::string s(rule->max_length() + 1, 'x');
      out.push_back({"too long", name + (f.is_repeated() ? "[0]" : ""),
                     [fp, s](Message& m) { set_string(m, *fp, s); }});
    }
    return out;
  }
  if (f.is_repeated() && rule->sizes_size() > 0) {
    unsigned n = 0;
    while (std::find(rule->sizes().begin(), rule->sizes().end(), n) != rule->sizes().end()) ++n;
    const double v = valid_number(f, *rule);
    out.push_back({"wrong count", name, [fp, n, v](Message& m) {
                     const Reflection* r = m.GetReflection();
                     r->ClearField(&m, fp);
                     for (unsigned i = 0; i < n; ++i) {
                       if (fp->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) {
                         r->AddDouble(&m, fp, v);
                       } else {
                         r->AddUInt32(&m, fp, static_cast<std::uint32_t>(v));
                       }
                     }
                   }});
  }
  if (!needs_rule(f) && !is_quantity(f)) return out;  // a block: only its presence
  // A number: a Quantity's is its value; a repeated field's, element 0.
  const std::string at = is_quantity(f) ? name + ".value" : name + (f.is_repeated() ? "[0]" : "");
  const auto number = [fp](double v) -> std::function<void(Message&)> {
    if (is_quantity(*fp)) {
      return [fp, v](Message& m) {
        static_cast<Quantity*>(m.GetReflection()->MutableMessage(&m, fp))->set_value(v);
      };
    }
    return [fp, v](Message& m) { set_number(m, *fp, v); };
  };
  const bool integer = !is_quantity(f) && is_integer(f);
  if (!integer) out.push_back({"not finite", at, number(std::nan(""))});
  if (rule->has_min()) {
    const double below =
        rule->min_open() ? rule->min() : rule->min() - std::max(1.0, std::abs(rule->min()));
    if (!(integer && is_unsigned(f) && below < 0)) {
      out.push_back({"below min", at, number(integer ? std::floor(below) : below)});
    }
  }
  if (rule->has_max()) {
    const double above =
        rule->max_open() ? rule->max() : rule->max() + std::max(1.0, std::abs(rule->max()));
    if (!(integer && above > type_max(f))) {
      out.push_back({"above max", at, number(integer ? std::ceil(above) : above)});
    }
  }
  if (rule->allowed_size() > 0) {
    double v = 0;
    while (std::find(rule->allowed().begin(), rule->allowed().end(), v) != rule->allowed().end())
      v += 2;
    out.push_back({"not allowed", at, number(v)});
  }
  return out;
}

std::string regex_escape(const std::string& s) {
  return std::regex_replace(s, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)");
}

TEST(ConfigRules, EachRuleOfEachSchemaRefusesAValuePastItNamingFileLineAndField) {
  const fs::path dir =
      fs::temp_directory_path() / ("config_rules_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  int checked = 0;
  for (const Schema& s : schemas()) {
    const Message* prototype =
        google::protobuf::MessageFactory::generated_factory()->GetPrototype(s.type);
    std::vector<std::unique_ptr<Message>> bases;
    std::vector<std::string> files = shipped(s.kind);
    for (const std::string& file : files) {
      bases.emplace_back(prototype->New());
      ASSERT_TRUE(
          google::protobuf::TextFormat::ParseFromString(read_file(file), bases.back().get()))
          << file;
    }
    for (const Leaf& leaf : leaves(s.type)) {
      for (const Breach& b : breaches(leaf)) {
        // A shipped config that has the field's block; else the first, with the block added.
        std::size_t k = 0;
        while (k < bases.size() && !has_holder(*bases[k], leaf)) ++k;
        std::unique_ptr<Message> m(bases[k < bases.size() ? k : 0]->New());
        m->CopyFrom(*bases[k < bases.size() ? k : 0]);
        b.apply(holder(*m, leaf));
        std::string text;
        google::protobuf::TextFormat::PrintToString(*m, &text);
        const std::string path =
            (dir / (s.kind + "_" + std::to_string(checked) + ".pbtxt")).string();
        std::ofstream(path) << text;
        const std::string label = s.type->name() + "." + leaf.name() + " " + b.what;
        ++checked;
        try {
          s.load(path);
          ADD_FAILURE() << label << ": loaded\n" << text;
        } catch (const ConfigError& e) {
          // Absent: the closest enclosing line, or only the file when nothing encloses it.
          const std::regex want("^" + regex_escape(path) + "(:[0-9]+)" +
                                (b.what == "absent" ? "?" : "") + ": field '" +
                                regex_escape(b.field) + "' ");
          EXPECT_TRUE(std::regex_search(e.what(), want)) << label << ": " << e.what();
        } catch (const std::exception& e) {
          ADD_FAILURE() << label << ": not a ConfigError: " << e.what();
        }
      }
    }
  }
  fs::remove_all(dir);
  std::printf("%d values past their rules, each refused\n", checked);
  EXPECT_GT(checked, 300);
}

}  // namespace
}  // namespace aero::config
