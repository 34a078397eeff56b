// aero_export: a run log (DIR/run.log) to CSV, for other tools (sysid, plots, MATLAB).
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <utility>
#include <vector>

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

// The columns of each export: the time in seconds first.
std::vector<std::string> columns_of(const std::string& topic) {
  if (topic == "sensors") {
    return {"t",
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
  }
  if (topic == "state") {
    return {"t",        "k",       "pitch",      "yaw",       "pitch_rate",
            "yaw_rate", "quality", "applied_v0", "applied_v1"};
  }
  if (topic == "applied") return {"t", "k", "v0", "v1", "saturated", "safe"};
  // A command carries no plant time: its period's is k × T.
  if (topic == "command") return {"t", "k", "controller", "v0", "v1", "compute_us"};
  return {"t", "v0", "v1", "pitch", "yaw", "pitch_rate", "yaw_rate"};  // one row per period
}

std::vector<double> row_of(const msg::Sensors& m) {
  return {m.t_ns() * 1e-9,        double(m.k()),      m.pitch_rad(),    m.yaw_rad(),
          m.gyro_x_rad_s(),       m.gyro_y_rad_s(),   m.gyro_z_rad_s(), m.applied_v0_v(),
          m.applied_v1_v(),       m.true_pitch_rad(), m.true_yaw_rad(), m.true_pitch_rate_rad_s(),
          m.true_yaw_rate_rad_s()};
}

std::vector<double> row_of(const msg::State& m) {
  return {m.t_ns() * 1e-9, double(m.k()),        m.pitch_rad(),
          m.yaw_rad(),     m.pitch_rate_rad_s(), m.yaw_rate_rad_s(),
          m.quality(),     m.applied_v0_v(),     m.applied_v1_v()};
}

std::vector<double> row_of(const msg::Applied& m) {
  return {m.t_ns() * 1e-9, double(m.k()),         m.v0_v(),
          m.v1_v(),        double(m.saturated()), double(m.controller_id().size() == 0)};
}

// The periods' rows: the voltages applied over each, its encoder angles and estimated rates.
std::vector<std::vector<double>> period_rows(const std::map<std::uint64_t, Period>& periods) {
  std::vector<std::vector<double>> rows;
  for (const auto& [k, p] : periods) {
    if (!(p.has_sensors && p.has_applied)) continue;
    rows.push_back({p.sensors.t_ns() * 1e-9, p.applied.v0_v(), p.applied.v1_v(),
                    p.sensors.pitch_rad(), p.sensors.yaw_rad(),
                    p.has_state ? p.state.pitch_rate_rad_s() : NAN,
                    p.has_state ? p.state.yaw_rate_rad_s() : NAN});
  }
  return rows;
}

// The log to one CSV: every sample of `topic`, or (empty) one row per period.
int export_csv(const std::string& log_path, const std::string& out_path, const std::string& topic) {
  std::map<std::uint64_t, Period> periods;
  std::vector<std::vector<double>> rows;
  std::map<std::string, int> ids;  // a controller id is not a number: its index by first sample
  const auto result = log::read_run_log(log_path, [&](const log::Sample& s) {
    if (s.topic() == "aero/sensors") {
      auto m = decode<msg::Sensors, msg::SensorsPubSubType>(s.cdr());
      Period& p = periods[m.k()];
      p.sensors = std::move(m);
      p.has_sensors = true;
      if (topic == "sensors") rows.push_back(row_of(p.sensors));
    } else if (s.topic() == "aero/state") {
      auto m = decode<msg::State, msg::StatePubSubType>(s.cdr());
      Period& p = periods[m.k()];
      p.state = std::move(m);
      p.has_state = true;
      if (topic == "state") rows.push_back(row_of(p.state));
    } else if (s.topic() == "aero/applied") {
      auto m = decode<msg::Applied, msg::AppliedPubSubType>(s.cdr());
      Period& p = periods[m.k()];
      p.applied = std::move(m);
      p.has_applied = true;
      if (topic == "applied") rows.push_back(row_of(p.applied));
    } else if (s.topic() == "aero/command" && topic == "command") {
      const auto m = decode<msg::Command, msg::CommandPubSubType>(s.cdr());
      const int id = ids.emplace(m.controller_id().to_string(), ids.size()).first->second;
      rows.push_back({double(m.k()), double(id), m.v0_v(), m.v1_v(), m.compute_ns() * 1e-3});
    }
  });
  if (topic.empty()) rows = period_rows(periods);
  if (topic == "command") {
    for (auto& r : rows) r.insert(r.begin(), r[0] * result.header.period_s());
  }
  write_csv(out_path, columns_of(topic), rows);
  std::fprintf(stderr, "aero_export: %zu rows from %llu samples\n", rows.size(),
               static_cast<unsigned long long>(result.samples));
  if (!result.problem().empty()) {
    std::cerr << "aero_export: " << log_path << ": " << result.problem() << "\n";
  }
  // A damaged record is an error (the rows before it are written); a cut tail is a crash's.
  return result.damaged ? 1 : 0;
}

int export_mcap_file(const std::string& log_path, const std::string& out_path) {
  const McapExport e = export_mcap(log_path, out_path);
  std::fprintf(stderr, "aero_export: %llu messages on %llu channels to %s%s\n",
               static_cast<unsigned long long>(e.messages),
               static_cast<unsigned long long>(e.channels), out_path.c_str(),
               e.truncated ? " (the log ends inside a record: a crash while writing?)" : "");
  return 0;
}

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
  try {
    return format == "mcap" ? export_mcap_file(log_path, out_path)
                            : export_csv(log_path, out_path, topic);
  } catch (const std::exception& e) {
    std::cerr << "aero_export: " << e.what() << "\n";
    return 1;
  }
}
