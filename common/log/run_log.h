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

// FNV-1a, 64 bit: the run digest. Not cryptographic; it only has to tell runs apart.
class Fnv1a64 {
 public:
  void add(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      hash_ ^= p[i];
      hash_ *= 0x100000001b3ULL;
    }
  }
  void add(const std::string& s) { add(s.data(), s.size()); }
  void add_u64(std::uint64_t v) { add(&v, sizeof v); }
  std::uint64_t value() const { return hash_; }
  std::string hex() const;

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace aero::log
