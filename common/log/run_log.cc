#include "aero/log/run_log.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <zlib.h>

#include <cstring>
#include <stdexcept>

#include "aero/util/output_file.h"

namespace aero::log {
namespace {

constexpr std::uint64_t kFlushEvery = 256;
constexpr std::size_t kMagicBytes = sizeof(kMagic) - 1;
constexpr std::size_t kCrcBytes = 4;

std::uint32_t crc32_of(const std::string& bytes) {
  return static_cast<std::uint32_t>(
      ::crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

void put_le32(std::uint32_t v, char* out) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<char>((v >> (8 * i)) & 0xff);
}

std::uint32_t get_le32(const unsigned char* in) {
  return std::uint32_t{in[0]} | std::uint32_t{in[1]} << 8 | std::uint32_t{in[2]} << 16 |
         std::uint32_t{in[3]} << 24;
}

// One frame of aero-log-2 at a time, with the byte offset of the frame it is in.
class FrameReader {
 public:
  enum class Next { kRecord, kEnd, kTruncated, kDamaged };

  FrameReader(std::istream& in, std::uint64_t size_bytes)
      : in_(in), size_(size_bytes), offset_(kMagicBytes) {}

  Next next(LogRecord* record) {
    frame_offset_ = offset_;
    if (offset_ == size_) return Next::kEnd;
    std::uint32_t length = 0;
    if (!read_varint(&length)) return Next::kTruncated;
    if (length + kCrcBytes > size_ - offset_) return Next::kTruncated;
    payload_.resize(length);
    unsigned char crc[kCrcBytes];
    if (!in_.read(payload_.data(), length) || !in_.read(reinterpret_cast<char*>(crc), kCrcBytes)) {
      return Next::kTruncated;
    }
    offset_ += length + kCrcBytes;
    if (get_le32(crc) != crc32_of(payload_) || !record->ParseFromString(payload_)) {
      return Next::kDamaged;
    }
    return Next::kRecord;
  }

  std::uint64_t frame_offset() const { return frame_offset_; }

 private:
  bool read_varint(std::uint32_t* value) {
    *value = 0;
    for (int shift = 0; shift < 35; shift += 7) {
      const int c = in_.get();
      if (c == EOF) return false;
      ++offset_;
      *value |= static_cast<std::uint32_t>(c & 0x7f) << shift;
      if ((c & 0x80) == 0) return true;
    }
    return false;  // longer than a 32-bit varint: not a length we wrote
  }

  std::istream& in_;
  std::uint64_t size_;
  std::uint64_t offset_;
  std::uint64_t frame_offset_ = 0;
  std::string payload_;
};

void mark_bad(ReadResult* r, FrameReader::Next why, std::uint64_t record, std::uint64_t offset,
              std::uint64_t size) {
  r->truncated = why == FrameReader::Next::kTruncated;
  r->damaged = why == FrameReader::Next::kDamaged;
  r->bad_record = record;
  r->bad_offset_bytes = offset;
  r->unread_bytes = size - offset;
}

ReadResult read_checksummed(std::ifstream& in, std::uint64_t size, const std::string& path,
                            const std::function<void(const Sample&)>& on_sample) {
  ReadResult result;
  result.checksummed = true;
  FrameReader frames(in, size);
  LogRecord record;
  if (frames.next(&record) != FrameReader::Next::kRecord || !record.has_header()) {
    throw std::runtime_error(path + ": the run log's header (record 0, byte " +
                             std::to_string(kMagicBytes) + ") is damaged or missing");
  }
  result.header = record.header();
  for (std::uint64_t index = 1;; ++index) {
    record.Clear();
    const auto next = frames.next(&record);
    if (next == FrameReader::Next::kEnd) break;
    if (next != FrameReader::Next::kRecord) {
      mark_bad(&result, next, index, frames.frame_offset(), size);
      break;
    }
    if (record.has_sample()) {
      on_sample(record.sample());
      ++result.samples;
    }
  }
  return result;
}

// aero-log-1: length-delimited records without checksums (logs written before aero-log-2).
ReadResult read_unchecked(std::ifstream& in, std::uint64_t size, const std::string& path,
                          const std::function<void(const Sample&)>& on_sample) {
  google::protobuf::io::IstreamInputStream stream(&in);
  ReadResult result;
  LogRecord record;
  bool clean_eof = false;
  if (!google::protobuf::util::ParseDelimitedFromZeroCopyStream(&record, &stream, &clean_eof) ||
      !record.has_header()) {
    throw std::runtime_error(path + ": not an AERO run log (no header record)");
  }
  result.header = record.header();
  for (std::uint64_t index = 1;; ++index) {
    const auto offset = static_cast<std::uint64_t>(stream.ByteCount());
    record.Clear();
    if (!google::protobuf::util::ParseDelimitedFromZeroCopyStream(&record, &stream, &clean_eof)) {
      if (!clean_eof || offset < size) {
        mark_bad(&result, FrameReader::Next::kTruncated, index, offset, size);
      }
      break;
    }
    if (record.has_sample()) {
      on_sample(record.sample());
      ++result.samples;
    }
  }
  return result;
}

}  // namespace

RunLogWriter::RunLogWriter(const std::string& path, const RunHeader& header)
    : path_(path), out_(path, std::ios::binary | std::ios::trunc) {
  if (!out_) throw std::runtime_error(path + ": cannot create the run log");
  out_.write(kMagic, kMagicBytes);
  LogRecord record;
  *record.mutable_header() = header;
  record.mutable_header()->set_format("aero-log-2");
  write_record(record);
  flush();
}

RunLogWriter::~RunLogWriter() { flush(); }

void RunLogWriter::write_record(const LogRecord& record) {
  if (!record.SerializeToString(&buffer_)) throw std::runtime_error(path_ + ": write failed");
  char length[10];
  const auto end = google::protobuf::io::CodedOutputStream::WriteVarint32ToArray(
      static_cast<std::uint32_t>(buffer_.size()), reinterpret_cast<std::uint8_t*>(length));
  char crc[kCrcBytes];
  put_le32(crc32_of(buffer_), crc);
  out_.write(length, reinterpret_cast<char*>(end) - length);
  out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  out_.write(crc, kCrcBytes);
  if (!out_) throw std::runtime_error(path_ + ": write failed");
}

void RunLogWriter::write(const Sample& sample) {
  LogRecord record;
  *record.mutable_sample() = sample;
  write_record(record);
  if (++records_ % kFlushEvery == 0) flush();
}

void RunLogWriter::flush() { out_.flush(); }

std::string ReadResult::problem() const {
  if (!truncated && !damaged) return "";
  const std::string where = "record " + std::to_string(bad_record) + " at byte " +
                            std::to_string(bad_offset_bytes) + " (" + std::to_string(unread_bytes) +
                            " bytes not read)";
  return damaged ? where + " is damaged: its checksum does not match; nothing from it on is read"
                 : "the log ends inside " + where + ": a crash while writing?";
}

ReadResult read_run_log(const std::string& path,
                        const std::function<void(const Sample&)>& on_sample) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  note_input(path);
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);
  char magic[kMagicBytes] = {};
  in.read(magic, kMagicBytes);
  if (in.gcount() == static_cast<std::streamsize>(kMagicBytes) &&
      std::memcmp(magic, kMagic, kMagicBytes) == 0) {
    return read_checksummed(in, size, path, on_sample);
  }
  in.clear();
  in.seekg(0);
  return read_unchecked(in, size, path, on_sample);
}

}  // namespace aero::log
