#pragma once
// The planner: what a run (config::LoadedRun, common/config/run_loader.h) starts and how. The
// processes with their command lines, the start barrier's expectations and the identities of
// its grants follow from the run and the topology (topology.h); the launcher, the plant and
// the lab's permissions take them from here. Pure: no I/O, nothing read but what it is given.
#include <map>
#include <string>
#include <vector>

#include "aero/config/run_loader.h"
#include "aero/plan/topology.h"

namespace aero::plan {

struct Process {
  std::string name;  // "recorder", ..., "controller-<id>", "plant": its log's name
  Role role;
  std::string id;        // a controller's id as started (a self-tuning one: before -a/-b)
  std::string identity;  // its DDS-Security identity: "plant", ..., "controller.<id>"
  std::vector<std::string> argv;
};

// Where the processes are and where the run writes.
struct Places {
  std::string bin_dir;  // the programs' folder; "" leaves their names bare (on the PATH)
  std::string out_dir;  // the run's directory (the recorder's --out)
};

struct RunPlan {
  std::vector<Process>
      processes;  // in start order: recorder, setpoint, estimator, controllers, plant
  std::vector<std::string> wire_ids;       // the failover order, the one in charge first
  std::vector<std::string> wire_configs;   // each of those ids' controller config
  std::string period_s;                    // the estimator's and the controllers' --period
  std::map<std::string, std::string> env;  // what every process's environment must hold
  loop::StartBarrier barrier;
  std::vector<Grant> grants;  // every identity the run needs
};

RunPlan plan_run(const config::LoadedRun& run, const Places& places);

// The same run under systemd (deploy/systemd): the environment file's settings, as
// aero.env's KEY=VALUE (every aero-* unit reads them), and the units to enable, one
// aero-controller@CONFIG.service per controller. Refused (std::invalid_argument) for what the
// units cannot say: a controller whose id is not its config's name (the unit passes no --id),
// a config given as a path, the rate and real-time options the plant's unit does not pass.
struct SystemdPlan {
  std::vector<std::pair<std::string, std::string>> env;
  std::vector<std::string> units;
};
SystemdPlan plan_systemd(const config::LoadedRun& run, const std::string& out_dir);

// A number as a command line says it: the shortest text that reads back the same.
std::string number_text(double value);

}  // namespace aero::plan
