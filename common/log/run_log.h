#pragma once
// The run log: one file per run, a magic line then framed aero.log.LogRecord messages
// (common/config/log_record.proto). Each frame is a varint length, the record, and the
// record's CRC-32, so a reader tells a crash's cut tail from a damaged record and names the
// first bad one by index and byte offset instead of reading it as data. A crash loses at most
// the records since the last flush; everything before a bad record stays readable.
#include <cstdint>
#include <fstream>
#include <functional>
#include <memory>
#include <string>

#include "aero/config/log_record.pb.h"

namespace aero::log {

// The file's first bytes; a file without them is read as the unchecked aero-log-1 format.
inline constexpr char kMagic[] = "aero-log-2\n";

// The least one period adds to a run's log: the plant's state, the estimate, the setpoint and
// one controller's command with their frames (Test 1 wrote 613 B a period with one
// controller, 1027 B with four; this is below both). A run of N periods
// needs at least N times this on the disk of its log.
inline constexpr std::uint64_t kMinLogBytesPerPeriod = 512;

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
  std::string buffer_;
  std::uint64_t records_ = 0;
};

struct ReadResult {
  RunHeader header;
  std::uint64_t samples = 0;
  bool checksummed = false;  // aero-log-2; an aero-log-1 file has no checksums to check
  bool truncated = false;    // the file ends inside a record (a crash while writing)
  bool damaged = false;      // a record whose checksum or contents are wrong
  // The first record not read (0 is the header) and where it starts, when truncated or damaged.
  std::uint64_t bad_record = 0;
  std::uint64_t bad_offset_bytes = 0;
  std::uint64_t unread_bytes = 0;  // from bad_offset_bytes to the end of the file

  // "" for a whole log, else one sentence naming the bad record, its offset and what is lost.
  std::string problem() const;
};

// Calls on_sample for every sample in order, up to the first bad record. Throws
// std::runtime_error naming the path on a file that is not a run log or whose header is bad.
ReadResult read_run_log(const std::string& path,
                        const std::function<void(const Sample&)>& on_sample);

}  // namespace aero::log
