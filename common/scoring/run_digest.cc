#include "aero/scoring/run_digest.h"

#include <algorithm>
#include <cstdio>
#include <tuple>

namespace aero {

std::string Fnv1a64::hex() const {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(hash_));
  return buf;
}

void RunDigest::add(const std::string& topic, const std::string& writer, std::uint64_t k,
                    const std::string& payload) {
  Fnv1a64 h;
  h.add(payload);
  entries_.push_back({topic, writer, k, h.value()});
}

std::string RunDigest::hex() const {
  auto sorted = entries_;
  std::sort(sorted.begin(), sorted.end(), [](const Entry& a, const Entry& b) {
    return std::tie(a.topic, a.writer, a.k, a.hash) < std::tie(b.topic, b.writer, b.k, b.hash);
  });
  Fnv1a64 digest;
  for (const auto& e : sorted) {
    // Each string with its length: ("aero/commandl", "qr") must not hash as ("aero/command",
    // "lqr").
    digest.add_u64(e.topic.size());
    digest.add(e.topic);
    digest.add_u64(e.writer.size());
    digest.add(e.writer);
    digest.add_u64(e.k);
    digest.add_u64(e.hash);
  }
  return digest.hex();
}

}  // namespace aero
