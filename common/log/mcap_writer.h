#pragma once
// A writer of MCAP files (mcap.dev, specification version 0: "0x89 MCAP0\r\n"), the container
// Foxglove and the field's tools read. Written from the specification; what we use of it:
//
//   <magic> Header  Data section: Schema*, Channel*, then Chunk + Message Index* ...  DataEnd
//   Summary: Schema*, Channel*, Chunk Index*, Statistics   Summary Offset*   Footer <magic>
//
// Messages go into uncompressed chunks of about kChunkBytes, each followed by one Message
// Index per channel in it, so a reader can seek by time and topic (Foxglove's indexed read).
// Every checksum the format has is written: each chunk's CRC-32 of its records, the data
// section's (file start up to DataEnd) and the summary's (summary start through the footer's
// summary_offset_start). Integers little-endian; strings uint32 length + UTF-8.
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace aero::log {

class McapWriter {
 public:
  static constexpr std::size_t kChunkBytes = 1 << 20;

  // Throws std::runtime_error naming the path when it cannot be created.
  McapWriter(const std::string& path, const std::string& profile, const std::string& library);
  ~McapWriter();  // closes, if close() was not called

  // Ids start at 1 (a schema id of 0 means "no schema").
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, const std::string& data);
  // Writes the last chunk, DataEnd, the summary, its offsets, the footer and the magic.
  void close();
  std::uint64_t messages() const { return message_count_; }

 private:
  struct ChunkIndex {
    std::uint64_t start_ns, end_ns, offset, length, index_length, records_size;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
  };
  void emit(const std::string& bytes);  // to the file, counted in the data section's CRC
  void flush_chunk();

  std::ofstream out_;
  std::string path_;
  bool closed_ = false;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  std::vector<std::string> schemas_, channels_;  // their records, again in the summary
  // The chunk being filled: its records, and per channel (log time, offset in the records).
  std::string chunk_;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  std::vector<ChunkIndex> chunks_;
  std::uint64_t message_count_ = 0, start_ns_ = 0, end_ns_ = 0;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
};

}  // namespace aero::log
