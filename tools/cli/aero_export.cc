// aero_export: a run log (DIR/run.log) to CSV, for other tools (sysid, plots, MATLAB).
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include "aero/cli/args.h"
#include "aero/log/run_log.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/util/csv.h"
#include "mcap_export.h"

using namespace aero;

namespace {

template <class T, class PST>
T decode(const std::string& cdr) {
  PST type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(cdr.size()));
  std::copy(cdr.begin(), cdr.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(cdr.size());
  T sample;
  if (!type.deserialize(&payload, &sample)) throw std::runtime_error("a sample does not decode");
  return sample;
}

struct Period {
  bool has_sensors = false, has_state = false, has_applied = false;
  msg::Sensors sensors;
  msg::State state;
  msg::Applied applied;
};

}  // namespace

int main(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_export",
      "aero_export --log DIR/run.log --out FILE.csv [--topic NAME]\n"
      "aero_export --log DIR/run.log --out FILE.mcap --format mcap\n\n"
      "--format mcap: every sample of every topic, one channel per topic (per controller for "
      "commands), its CDR bytes with the IDL as schema (omgidl): Foxglove opens it as is. Without "
      "--topic: one row per period, t,v0,v1,pitch,yaw,pitch_rate,yaw_rate (the voltages applied "
      "over the period, the encoder angles and the estimated rates), the CSV that `tools/aero "
      "sysid` reads. With --topic sensors|state|command|applied: every sample of that topic with "
      "all its fields. Every CSV: a header row, the time in seconds first, numbers only "
      "(PlotJuggler and MATLAB open it as is).",
      {
          {"--log", "DIR/run.log", "", "the run log; required"},
          {"--out", "FILE", "", "the CSV or MCAP file to write; required"},
          {"--topic", "NAME", "", "sensors, state, command or applied: every sample of it"},
          {"--format", "csv|mcap", "csv", "what --out is"},
      });
  const std::string& log_path = args.get("--log");
  const std::string& out_path = args.get("--out");
  if (log_path.empty() || out_path.empty()) args.fail("--log and --out are required");
  const std::string& format = args.choice("--format", {"csv", "mcap"});
  const std::string& topic = args.get("--topic");
  if (!topic.empty()) args.choice("--topic", {"sensors", "state", "command", "applied"});
  if (format == "mcap") {
    try {
      const McapExport e = export_mcap(log_path, out_path);
      std::fprintf(stderr, "aero_export: %llu messages on %llu channels to %s%s\n",
                   static_cast<unsigned long long>(e.messages),
                   static_cast<unsigned long long>(e.channels), out_path.c_str(),
                   e.truncated ? " (the log ends inside a record: a crash while writing?)" : "");
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "aero_export: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    std::map<std::uint64_t, Period> periods;
    std::vector<std::vector<double>> rows;
    std::vector<std::string> columns;
    const auto result = log::read_run_log(log_path, [&](const log::Sample& s) {
      if (s.topic() == "aero/sensors") {
        auto m = decode<msg::Sensors, msg::SensorsPubSubType>(s.cdr());
        if (topic == "sensors") {
          rows.push_back({m.t_ns() * 1e-9, double(m.k()), m.pitch_rad(), m.yaw_rad(),
                          m.gyro_x_rad_s(), m.gyro_y_rad_s(), m.gyro_z_rad_s(), m.applied_v0_v(),
                          m.applied_v1_v(), m.true_pitch_rad(), m.true_yaw_rad(),
                          m.true_pitch_rate_rad_s(), m.true_yaw_rate_rad_s()});
        }
        periods[m.k()].sensors = m;
        periods[m.k()].has_sensors = true;
      } else if (s.topic() == "aero/state") {
        auto m = decode<msg::State, msg::StatePubSubType>(s.cdr());
        if (topic == "state") {
          rows.push_back({m.t_ns() * 1e-9, double(m.k()), m.pitch_rad(), m.yaw_rad(),
                          m.pitch_rate_rad_s(), m.yaw_rate_rad_s(), m.quality(), m.applied_v0_v(),
                          m.applied_v1_v()});
        }
        periods[m.k()].state = m;
        periods[m.k()].has_state = true;
      } else if (s.topic() == "aero/applied") {
        auto m = decode<msg::Applied, msg::AppliedPubSubType>(s.cdr());
        if (topic == "applied") {
          rows.push_back({m.t_ns() * 1e-9, double(m.k()), m.v0_v(), m.v1_v(), double(m.saturated()),
                          double(m.controller_id().size() == 0)});
        }
        periods[m.k()].applied = m;
        periods[m.k()].has_applied = true;
      } else if (s.topic() == "aero/command" && topic == "command") {
        auto m = decode<msg::Command, msg::CommandPubSubType>(s.cdr());
        // The controller id is not a number: its index in order of first appearance.
        static std::map<std::string, int> ids;
        const auto id = ids.emplace(m.controller_id().to_string(), ids.size()).first->second;
        rows.push_back({double(m.k()), double(id), m.v0_v(), m.v1_v(), m.compute_ns() * 1e-3});
      }
    });
    if (topic.empty()) {
      columns = {"t", "v0", "v1", "pitch", "yaw", "pitch_rate", "yaw_rate"};
      for (const auto& [k, p] : periods) {
        if (!(p.has_sensors && p.has_applied)) continue;
        rows.push_back({p.sensors.t_ns() * 1e-9, p.applied.v0_v(), p.applied.v1_v(),
                        p.sensors.pitch_rad(), p.sensors.yaw_rad(),
                        p.has_state ? p.state.pitch_rate_rad_s() : NAN,
                        p.has_state ? p.state.yaw_rate_rad_s() : NAN});
      }
    } else if (topic == "sensors") {
      columns = {"t",
                 "k",
                 "pitch",
                 "yaw",
                 "gyro_x",
                 "gyro_y",
                 "gyro_z",
                 "applied_v0",
                 "applied_v1",
                 "true_pitch",
                 "true_yaw",
                 "true_pitch_rate",
                 "true_yaw_rate"};
    } else if (topic == "state") {
      columns = {"t",        "k",       "pitch",      "yaw",       "pitch_rate",
                 "yaw_rate", "quality", "applied_v0", "applied_v1"};
    } else if (topic == "applied") {
      columns = {"t", "k", "v0", "v1", "saturated", "safe"};
    } else if (topic == "command") {
      // Time first, in seconds, as every other export (PlotJuggler takes the first column as
      // time): a command carries no plant time, its period's is k × T.
      columns = {"t", "k", "controller", "v0", "v1", "compute_us"};
      for (auto& r : rows) r.insert(r.begin(), r[0] * result.header.period_s());
    } else {
      std::cerr << "aero_export: unknown topic '" << topic
                << "'; valid: sensors, state, command, applied\n";
      return 2;
    }
    write_csv(out_path, columns, rows);
    std::fprintf(stderr, "aero_export: %zu rows from %llu samples\n", rows.size(),
                 static_cast<unsigned long long>(result.samples));
    if (!result.problem().empty())
      std::cerr << "aero_export: " << log_path << ": " << result.problem() << "\n";
    // A damaged record is an error (the rows before it are written); a cut tail is a crash's.
    return result.damaged ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "aero_export: " << e.what() << "\n";
    return 1;
  }
}
