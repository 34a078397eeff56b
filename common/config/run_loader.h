#pragma once
// A run's description (aero.config.RunConfig, common/config/run.proto): a run file and the
// options given on top of it, merged, every field checked against its rule, every config it
// names found, and each controller's id read from its file. What follows from it (processes,
// command lines, the start barrier, the grants) is the planner's (common/plan/run_plan.h).
#include <string>
#include <vector>

#include "aero/config/run.pb.h"

namespace aero::config {

// One controller of the run, its file read.
struct RunControllerFacts {
  std::string config;  // as the run names it (a name or a path)
  std::string path;    // the file
  std::string id;      // the id it is started with: the run's, else the file's, else the name
  bool self_tuning = false;
  std::vector<std::string> wire_ids;  // what it answers under (loop::wire_ids)
};

struct LoadedRun {
  std::string path;  // the run file, "" when there was none
  RunConfig run;     // the file with the options over it
  std::vector<RunControllerFacts> controllers;
  std::vector<std::string> wire_ids() const;      // every controller's, in order
  std::vector<std::string> wire_configs() const;  // the config of each of those
};

// `path`: a run file ("" for none); `options`: the fields given on the command line, each
// over the file's (controllers: the options' list replaces the file's). `config_dir` resolves
// the names of configs. Throws ConfigError "file:line: field 'f' ..." (the options are named
// "the command line").
LoadedRun load_run(const std::string& path, const RunConfig& options,
                   const std::string& config_dir);

// A controller file read for a run: `config` a name in config_dir/controllers or a path, `id`
// the run's ("" for the file's, else the config's name). Throws ConfigError naming the file.
RunControllerFacts controller_facts(const std::string& config, const std::string& id,
                                    const std::string& config_dir);

// The names of the .pbtxt files in config_dir/kind ("scenarios"), sorted, for messages.
std::vector<std::string> config_names(const std::string& config_dir, const std::string& kind);

}  // namespace aero::config
