#include "aero/log/mcap_writer.h"

#include <zlib.h>

#include <algorithm>
#include <stdexcept>

namespace aero::log {
namespace {

const std::string kMagic("\x89MCAP0\r\n", 8);

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian fields, appended to a record's content.
void u8(std::string& b, std::uint8_t v) { b.push_back(static_cast<char>(v)); }
template <class T>
void le(std::string& b, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) b.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void str(std::string& b, const std::string& s) {
  le<std::uint32_t>(b, static_cast<std::uint32_t>(s.size()));
  b += s;
}

// <opcode><uint64 content length><content>
std::string record(Op op, const std::string& content) {
  std::string r;
  u8(r, op);
  le<std::uint64_t>(r, content.size());
  return r + content;
}

std::uint32_t crc32_of(std::uint32_t crc, const std::string& bytes) {
  return static_cast<std::uint32_t>(
      crc32(crc, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

}  // namespace

McapWriter::McapWriter(const std::string& path, const std::string& profile,
                       const std::string& library)
    : out_(path, std::ios::binary | std::ios::trunc), path_(path) {
  if (!out_) throw std::runtime_error("cannot create " + path);
  emit(kMagic);
  std::string header;
  str(header, profile);
  str(header, library);
  emit(record(kHeader, header));
}

McapWriter::~McapWriter() {
  if (!closed_) close();
}

void McapWriter::emit(const std::string& bytes) {
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  data_crc_ = crc32_of(data_crc_, bytes);
  offset_ += bytes.size();
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                     const std::string& data) {
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  std::string c;
  le<std::uint16_t>(c, id);
  str(c, name);
  str(c, encoding);
  str(c, data);  // uint32 length-prefixed bytes
  schemas_.push_back(record(kSchema, c));
  emit(schemas_.back());
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  std::string c;
  le<std::uint16_t>(c, id);
  le<std::uint16_t>(c, schema_id);
  str(c, topic);
  str(c, message_encoding);
  std::string map;
  for (const auto& [k, v] : metadata) {
    str(map, k);
    str(map, v);
  }
  str(c, map);  // Map<string, string>: uint32 byte length, then the pairs
  channels_.push_back(record(kChannel, c));
  emit(channels_.back());
  return id;
}

void McapWriter::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, const std::string& data) {
  std::string c;
  le<std::uint16_t>(c, channel_id);
  le<std::uint32_t>(c, sequence);
  le<std::uint64_t>(c, log_time_ns);
  le<std::uint64_t>(c, publish_time_ns);
  c += data;
  if (chunk_.empty()) chunk_start_ns_ = chunk_end_ns_ = log_time_ns;
  chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  chunk_index_[channel_id].push_back({log_time_ns, chunk_.size()});
  chunk_ += record(kMessage, c);
  start_ns_ = message_count_ == 0 ? log_time_ns : std::min(start_ns_, log_time_ns);
  end_ns_ = std::max(end_ns_, log_time_ns);
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= kChunkBytes) flush_chunk();
}

void McapWriter::flush_chunk() {
  if (chunk_.empty()) return;
  ChunkIndex index{chunk_start_ns_, chunk_end_ns_, offset_, 0, 0, chunk_.size(), {}};
  std::string c;
  le<std::uint64_t>(c, chunk_start_ns_);
  le<std::uint64_t>(c, chunk_end_ns_);
  le<std::uint64_t>(c, chunk_.size());        // uncompressed size
  le<std::uint32_t>(c, crc32_of(0, chunk_));  // uncompressed CRC
  str(c, "");                                 // no compression
  le<std::uint64_t>(c, chunk_.size());        // uint64 length-prefixed records
  c += chunk_;
  const std::string chunk_record = record(kChunk, c);
  index.length = chunk_record.size();
  emit(chunk_record);
  const std::uint64_t indexes_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    std::string m;
    le<std::uint16_t>(m, channel);
    le<std::uint32_t>(m, static_cast<std::uint32_t>(entries.size() * 16));  // Array byte length
    for (const auto& [t, at] : entries) {
      le<std::uint64_t>(m, t);
      le<std::uint64_t>(m, at);
    }
    index.index_offsets[channel] = offset_;
    emit(record(kMessageIndex, m));
  }
  index.index_length = offset_ - indexes_start;
  chunks_.push_back(index);
  chunk_.clear();
  chunk_index_.clear();
}

void McapWriter::close() {
  if (closed_) return;
  closed_ = true;
  flush_chunk();
  std::string data_end;
  le<std::uint32_t>(data_end, data_crc_);  // of every byte before the DataEnd record
  emit(record(kDataEnd, data_end));

  // The summary, grouped by opcode, each group's place in a Summary Offset.
  const std::uint64_t summary_start = offset_;
  std::uint32_t summary_crc = 0;
  struct Group {
    Op op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  const auto put = [&](Op op, const std::vector<std::string>& records) {
    if (records.empty()) return;
    Group g{op, offset_, 0};
    for (const auto& r : records) {
      out_.write(r.data(), static_cast<std::streamsize>(r.size()));
      summary_crc = crc32_of(summary_crc, r);
      offset_ += r.size();
      g.length += r.size();
    }
    groups.push_back(g);
  };
  put(kSchema, schemas_);
  put(kChannel, channels_);
  std::vector<std::string> chunk_indexes;
  for (const auto& ci : chunks_) {
    std::string c;
    le<std::uint64_t>(c, ci.start_ns);
    le<std::uint64_t>(c, ci.end_ns);
    le<std::uint64_t>(c, ci.offset);
    le<std::uint64_t>(c, ci.length);
    std::string map;
    for (const auto& [channel, at] : ci.index_offsets) {
      le<std::uint16_t>(map, channel);
      le<std::uint64_t>(map, at);
    }
    str(c, map);
    le<std::uint64_t>(c, ci.index_length);
    str(c, "");
    le<std::uint64_t>(c, ci.records_size);  // compressed size: none, so the same
    le<std::uint64_t>(c, ci.records_size);
    chunk_indexes.push_back(record(kChunkIndex, c));
  }
  put(kChunkIndex, chunk_indexes);
  std::string stats;
  le<std::uint64_t>(stats, message_count_);
  le<std::uint16_t>(stats, static_cast<std::uint16_t>(schemas_.size()));
  le<std::uint32_t>(stats, static_cast<std::uint32_t>(channels_.size()));
  le<std::uint32_t>(stats, 0);  // attachments
  le<std::uint32_t>(stats, 0);  // metadata
  le<std::uint32_t>(stats, static_cast<std::uint32_t>(chunks_.size()));
  le<std::uint64_t>(stats, message_count_ ? start_ns_ : 0);
  le<std::uint64_t>(stats, message_count_ ? end_ns_ : 0);
  std::string counts;
  for (const auto& [channel, n] : channel_counts_) {
    le<std::uint16_t>(counts, channel);
    le<std::uint64_t>(counts, n);
  }
  str(stats, counts);
  put(kStatistics, {record(kStatistics, stats)});

  const std::uint64_t summary_offset_start = offset_;
  std::vector<std::string> offsets;
  for (const auto& g : groups) {
    std::string c;
    u8(c, g.op);
    le<std::uint64_t>(c, g.start);
    le<std::uint64_t>(c, g.length);
    offsets.push_back(record(kSummaryOffset, c));
  }
  put(kSummaryOffset, offsets);

  // Footer: the CRC runs from the summary's start through summary_offset_start.
  std::string footer;
  u8(footer, kFooter);
  le<std::uint64_t>(footer, 8 + 8 + 4);
  le<std::uint64_t>(footer, summary_start);
  le<std::uint64_t>(footer, summary_offset_start);
  summary_crc = crc32_of(summary_crc, footer);
  le<std::uint32_t>(footer, summary_crc);
  out_.write(footer.data(), static_cast<std::streamsize>(footer.size()));
  out_.write(kMagic.data(), static_cast<std::streamsize>(kMagic.size()));
  out_.close();
  if (!out_) throw std::runtime_error("cannot write " + path_);
}

}  // namespace aero::log
