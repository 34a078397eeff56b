#include "aero/log/run_log.h"

#include <google/protobuf/io/zero_copy_stream_impl.h>
#include <google/protobuf/util/delimited_message_util.h>

#include <cstdio>
#include <stdexcept>

namespace aero::log {
namespace {
constexpr std::uint64_t kFlushEvery = 256;
}

RunLogWriter::RunLogWriter(const std::string& path, const RunHeader& header)
    : path_(path), out_(path, std::ios::binary | std::ios::trunc) {
  if (!out_) throw std::runtime_error(path + ": cannot create the run log");
  LogRecord record;
  *record.mutable_header() = header;
  record.mutable_header()->set_format("aero-log-1");
  write_record(record);
  flush();
}

RunLogWriter::~RunLogWriter() { flush(); }

void RunLogWriter::write_record(const LogRecord& record) {
  if (!google::protobuf::util::SerializeDelimitedToOstream(record, &out_)) {
    throw std::runtime_error(path_ + ": write failed");
  }
}

void RunLogWriter::write(const Sample& sample) {
  LogRecord record;
  *record.mutable_sample() = sample;
  write_record(record);
  if (++records_ % kFlushEvery == 0) flush();
}

void RunLogWriter::flush() { out_.flush(); }

ReadResult read_run_log(const std::string& path,
                        const std::function<void(const Sample&)>& on_sample) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0);
  google::protobuf::io::IstreamInputStream stream(&in);
  ReadResult result;
  LogRecord record;
  bool clean_eof = false;
  if (!google::protobuf::util::ParseDelimitedFromZeroCopyStream(&record, &stream, &clean_eof) ||
      !record.has_header()) {
    throw std::runtime_error(path + ": not an AERO run log (no header record)");
  }
  result.header = record.header();
  for (;;) {
    record.Clear();
    if (!google::protobuf::util::ParseDelimitedFromZeroCopyStream(&record, &stream, &clean_eof)) {
      result.truncated = !clean_eof || stream.ByteCount() < size;
      break;
    }
    if (record.has_sample()) {
      on_sample(record.sample());
      ++result.samples;
    }
  }
  return result;
}

}  // namespace aero::log
