#pragma once
// The run log: length-delimited aero.log.LogRecord messages (common/config/log_record.proto).
// A crash loses at most the records since the last flush; a truncated tail is detected and
// reported by the reader, everything before it stays readable.
#include <cstdint>
#include <fstream>
#include <functional>
#include <memory>
#include <string>

#include "aero/config/log_record.pb.h"

namespace aero::log {

class RunLogWriter {
 public:
  // Throws std::runtime_error naming the path when it cannot be created.
  RunLogWriter(const std::string& path, const RunHeader& header);
  ~RunLogWriter();
  void write(const Sample& sample);
  void flush();
  std::uint64_t records() const { return records_; }

 private:
  void write_record(const LogRecord& record);
  std::string path_;
  std::ofstream out_;
  std::uint64_t records_ = 0;
};

struct ReadResult {
  RunHeader header;
  std::uint64_t samples = 0;
  bool truncated = false;  // the file ends inside a record (a crash while writing)
};

// Calls on_sample for every sample in order. Throws std::runtime_error on a file that is not
// a run log.
ReadResult read_run_log(const std::string& path,
                        const std::function<void(const Sample&)>& on_sample);

}  // namespace aero::log
