#pragma once
// The run digest: what the samples of a run say, independent of the order they arrived in and
// of any wall-clock field. Each sample is (topic, writer, period k, payload bytes); the
// entries are sorted by (topic, writer, k, hash of the payload) and hashed in that order.
// Equal digests mean equal runs. FNV-1a 64 is enough to tell runs apart; it is not meant to
// resist tampering.
#include <cstdint>
#include <string>
#include <vector>

namespace aero {

// FNV-1a, 64 bit.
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

class RunDigest {
 public:
  void add(const std::string& topic, const std::string& writer, std::uint64_t k,
           const std::string& payload);
  std::size_t entries() const { return entries_.size(); }
  // 16 hex digits.
  std::string hex() const;

 private:
  struct Entry {
    std::string topic, writer;
    std::uint64_t k;
    std::uint64_t hash;
  };
  std::vector<Entry> entries_;
};

}  // namespace aero
