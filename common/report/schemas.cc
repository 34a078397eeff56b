#include "aero/report/schemas.h"

#include "aero/config/bench.pb.h"
#include "aero/config/summary.pb.h"
#include "aero/config/sysid_report.pb.h"
#include "aero/config/table.pb.h"
#include "aero/config/tool_output.pb.h"

namespace aero::report {

const std::vector<OutputSchema>& output_schemas() {
  static const std::vector<OutputSchema> schemas = {
      {"summary", "DIR/summary.json of a run (aero_recorder)", &Summary::default_instance()},
      {"latency", "DIR/latency.json of a run (aero_plant --latency-out)",
       &LoopLatency::default_instance()},
      {"sysid_report", "DIR/report.json of tools/aero sysid", &SysidReport::default_instance()},
      {"table", "DIR/table.json of tools/aero table", &Table::default_instance()},
      {"bench_core", "core.json of tools/aero bench (aero_bench_core --out)",
       &BenchCore::default_instance()},
      {"bare_hop", "aero_pingpong's one DDS hop (bench's bare_hop*.json)",
       &BareHop::default_instance()},
      {"simulate", "tools/aero simulate --json", &SimulateResult::default_instance()},
      {"bound", "tools/aero bound --json", &BoundResult::default_instance()},
      {"design", "tools/aero design NAME --json", &DesignReport::default_instance()},
      {"tune", "tools/aero tune NAME --json", &TuneReport::default_instance()},
      {"ctl_status", "tools/aero ctl status --json", &LoopStatus::default_instance()},
      {"watch_frame", "the live view's frames (aero_watch, web/watch.js)",
       &WatchFrame::default_instance()},
      {"watch_select", "what the live page sends (a select)", &WatchSelect::default_instance()},
      {"watch_select_answer", "aero_watch's answer to a select",
       &WatchSelectAnswer::default_instance()},
      {"plan", "tools/aero plan run (aero_plan run)", &RunPlanOutput::default_instance()},
      {"plan_grant", "aero_plan grant IDENTITY", &PlanGrant::default_instance()},
      {"plan_lab", "aero_plan lab", &LabIdentities::default_instance()},
  };
  return schemas;
}

const OutputSchema* find_output_schema(const std::string& name) {
  for (const OutputSchema& s : output_schemas()) {
    if (s.name == name || s.prototype->GetDescriptor()->full_name() == name) return &s;
  }
  return nullptr;
}

}  // namespace aero::report
