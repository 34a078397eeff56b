#include "aero/config/run_loader.h"

#include <google/protobuf/text_format.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>

#include "aero/config/aero_config.pb.h"
#include "aero/config/rules.h"
#include "aero/config/sensor_loader.h"
#include "aero/config/text_proto.h"
#include "aero/loop/command_authority.h"

namespace aero::config {
namespace {

namespace fs = std::filesystem;

// The run file and the options, each parsed where its lines can be named.
class Sources {
 public:
  Sources(const std::string& path, const RunConfig& options) {
    if (!path.empty()) {
      file_ = std::make_unique<TextProtoFile>(path, &from_file_);
      check_rules(*file_, from_file_);
    }
    // The options as text, one field a line, so a refusal names the field as a file's would.
    std::string text;
    google::protobuf::TextFormat::PrintToString(options, &text);
    options_ = std::make_unique<TextProtoFile>("the command line", text, &from_options_);
    check_rules(*options_, from_options_);
  }

  RunConfig merged() const {
    RunConfig run = from_file_;
    if (from_options_.controller_size() > 0) run.clear_controller();
    run.MergeFrom(from_options_);
    if (run.controller_size() == 0) run.add_controller()->set_config("cascade");
    return run;
  }

  // Where `field` (a top-level field's name) was said: the options over the file.
  [[noreturn]] void fail(const std::string& field, const std::string& path,
                         const std::string& what) const {
    const auto* d = RunConfig::descriptor()->FindFieldByName(field);
    const auto* r = RunConfig::GetReflection();
    const bool in_options =
        d->is_repeated() ? r->FieldSize(from_options_, d) > 0 : r->HasField(from_options_, d);
    (in_options || !file_ ? *options_ : *file_).fail(path, what);
  }

 private:
  RunConfig from_file_, from_options_;
  std::unique_ptr<TextProtoFile> file_, options_;
};

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : " ") + n;
  return out;
}

void check_named(const Sources& src, const std::string& field, const std::string& value,
                 const std::string& config_dir, const std::string& kind) {
  const std::string path = resolve_config_path(value, config_dir, kind);
  if (fs::is_regular_file(path)) return;
  src.fail(field, field,
           "names no file: unknown " + kind + " '" + value +
               "'; valid: " + joined(config_names(config_dir, kind)));
}

std::string stem(const std::string& config) { return fs::path(config).stem().string(); }

RunControllerFacts read_controller(const Sources& src, const RunController& c, int i,
                                   const std::string& config_dir) {
  const std::string at = "controller[" + std::to_string(i) + "]";
  if (!fs::is_regular_file(resolve_config_path(c.config(), config_dir, "controllers"))) {
    src.fail("controller", at + ".config",
             "names no file: unknown controllers '" + c.config() +
                 "'; valid: " + joined(config_names(config_dir, "controllers")));
  }
  RunControllerFacts out = controller_facts(c.config(), c.id(), config_dir);
  for (const auto& id : out.wire_ids) {
    if (!loop::valid_controller_id(id)) {
      src.fail("controller", at + (c.id().empty() ? ".config" : ".id"),
               "gives the id '" + id + "', which must be 1 to 32 characters of A-Z a-z 0-9 _ -");
    }
  }
  return out;
}

void check_relations(const Sources& src, const LoadedRun& out, const std::string& config_dir) {
  const RunConfig& run = out.run;
  if (run.has_rate_hz() && run.mode() != REALTIME) {
    src.fail("rate_hz", "rate_hz", "is for a real-time run (mode: REALTIME, --realtime)");
  }
  check_named(src, "scenario", run.scenario(), config_dir, "scenarios");
  if (run.plant() == "hil") {
    check_named(src, "hil_config", run.hil_config(), config_dir, "hil");
  } else {
    check_named(src, "plant", run.plant(), config_dir, "plant");
  }
  check_named(src, "estimator", run.estimator(), config_dir, "estimators");
  check_named(src, "sensors", run.sensors(), config_dir, "sensors");
  if (run.has_lab() && !(fs::is_regular_file(run.lab() + "/ca/identity_ca.pem") &&
                         fs::is_regular_file(run.lab() + "/governance.p7s"))) {
    src.fail("lab", "lab", "'" + run.lab() + "' is not a lab (tools/aero secure init --out DIR)");
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < out.controllers.size(); ++i) {
    const auto& c = out.controllers[i];
    const std::string at = "controller[" + std::to_string(i) + "]";
    for (const auto& id : c.wire_ids) {
      if (!seen.insert(id).second) src.fail("controller", at, "gives the id '" + id + "' again");
    }
    if (run.has_lab() && c.self_tuning) {
      src.fail("controller", at + ".config",
               "is a self-tuning controller: two ids from one process, which DDS-Security's "
               "one identity per id cannot secure; run it without a lab (--secure)");
    }
  }
  if (seen.size() > 8) {
    src.fail("controller", "controller",
             "gives " + std::to_string(seen.size()) +
                 " controller ids; at most 8 (a self-tuning controller is two)");
  }
}

}  // namespace

RunControllerFacts controller_facts(const std::string& config, const std::string& id,
                                    const std::string& config_dir) {
  RunControllerFacts out;
  out.config = config;
  out.path = resolve_config_path(config, config_dir, "controllers");
  // Only what the run needs of it, its id and whether it is self-tuning: the rest of the file
  // is the controller process's to check (its --check names it as its own).
  ControllerConfig proto;
  const TextProtoFile file(out.path, &proto);
  out.self_tuning = proto.algorithm() == "self_tuning";
  out.id = !id.empty() ? id : !proto.id().empty() ? proto.id() : stem(config);
  out.wire_ids = loop::wire_ids(out.id, out.self_tuning);
  return out;
}

std::vector<std::string> LoadedRun::wire_ids() const {
  std::vector<std::string> out;
  for (const auto& c : controllers) out.insert(out.end(), c.wire_ids.begin(), c.wire_ids.end());
  return out;
}

std::vector<std::string> LoadedRun::wire_configs() const {
  std::vector<std::string> out;
  for (const auto& c : controllers) out.insert(out.end(), c.wire_ids.size(), c.config);
  return out;
}

std::vector<std::string> config_names(const std::string& config_dir, const std::string& kind) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(config_dir + "/" + kind, ec)) {
    if (e.path().extension() == ".pbtxt") out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

LoadedRun load_run(const std::string& path, const RunConfig& options,
                   const std::string& config_dir) {
  const Sources src(path, options);
  LoadedRun out;
  out.path = path;
  out.run = src.merged();
  for (int i = 0; i < out.run.controller_size(); ++i) {
    out.controllers.push_back(read_controller(src, out.run.controller(i), i, config_dir));
  }
  check_relations(src, out, config_dir);
  return out;
}

}  // namespace aero::config
